"""The success criterion of a study: ``--success 'contact_loss_s==0 and limit_excess_max<1'``.

A small expression language over a run's row, evaluated without ``eval``: names are metrics
or varied/sampled values (dotted paths with indices allowed, ``plant.surface.stiffness``),
numbers, strings, ``True``/``False``/``None``, comparisons (``== != < <= > >=``, chained),
``and``/``or``/``not``, ``+ - * /``, and ``abs(x)``. A comparison with a missing value (a
metric the run does not have) is false. A run that ends in a safety stop or raises never
succeeds, whatever the criterion.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Iterable, Mapping
from typing import Any

from wbc.core.errors import UnknownName, WbcError

_COMPARE = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_ARITH = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


class CriterionError(WbcError):
    """A ``--success`` expression that cannot be read.

    Args:
        text: the expression.
        cause: what is wrong.
    """

    def __init__(self, text: str, cause: str):
        self.text, self.cause = text, cause
        super().__init__(f"--success {text!r}: {cause}")


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _dotted(node: ast.AST, text: str) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value, text)}.{node.attr}"
    if isinstance(node, ast.Subscript):
        index = node.slice
        if isinstance(index, ast.Constant) and isinstance(index.value, int):
            return f"{_dotted(node.value, text)}[{index.value}]"
        if (
            isinstance(index, ast.UnaryOp)
            and isinstance(index.op, ast.USub)
            and isinstance(index.operand, ast.Constant)
            and isinstance(index.operand.value, int)
        ):
            return f"{_dotted(node.value, text)}[-{index.operand.value}]"
    raise CriterionError(text, f"cannot read {ast.unparse(node)!r} as a name")


class Criterion:
    """A parsed success criterion.

    Args:
        text: the expression (see the module docstring).

    Attributes:
        text: the expression.
        names: the metric and value names it reads.

    Raises:
        CriterionError: a syntax error or a construct outside the language.
    """

    def __init__(self, text: str):
        self.text = text.strip()
        if not self.text:
            raise CriterionError(text, "empty expression")
        try:
            tree = ast.parse(self.text, mode="eval")
        except SyntaxError as exc:
            raise CriterionError(text, f"syntax error ({exc.msg})") from exc
        self._tree = tree.body
        self.names: set[str] = set()
        self._check(self._tree)

    def _check(self, node: ast.AST) -> None:
        if isinstance(node, ast.Name | ast.Attribute | ast.Subscript):
            self.names.add(_dotted(node, self.text))
        elif isinstance(node, ast.Constant):
            if not isinstance(node.value, int | float | str | bool | type(None)):
                raise CriterionError(self.text, f"unsupported constant {node.value!r}")
        elif isinstance(node, ast.BoolOp):
            for v in node.values:
                self._check(v)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not | ast.USub):
            self._check(node.operand)
        elif isinstance(node, ast.BinOp) and type(node.op) in _ARITH:
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.Compare) and all(type(o) in _COMPARE for o in node.ops):
            for v in (node.left, *node.comparators):
                self._check(v)
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "abs"
            and len(node.args) == 1
            and not node.keywords
        ):
            self._check(node.args[0])
        else:
            raise CriterionError(self.text, f"{ast.unparse(node)!r} is not supported")

    def check_names(self, known: Iterable[str]) -> None:
        """Refuse a name that is neither a metric nor a value of the study.

        Raises:
            UnknownName: the first unknown name, with "did you mean".
        """
        known = set(known)
        for name in sorted(self.names - known):
            raise UnknownName("name in --success", name, known)

    def __call__(self, row: Mapping[str, Any]) -> bool:
        """Whether a run succeeds: it completed and the expression holds on its row."""
        if row.get("status") != "completed":
            return False
        return bool(self._eval(self._tree, row))

    def _eval(self, node: ast.AST, row: Mapping[str, Any]) -> Any:
        if isinstance(node, ast.Name | ast.Attribute | ast.Subscript):
            value = row.get(_dotted(node, self.text))
            return None if _missing(value) else value
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.BoolOp):
            values = (bool(self._eval(v, row)) for v in node.values)
            return all(values) if isinstance(node.op, ast.And) else any(values)
        if isinstance(node, ast.UnaryOp):
            value = self._eval(node.operand, row)
            if isinstance(node.op, ast.Not):
                return not value
            return None if value is None else -value
        if isinstance(node, ast.BinOp):
            a, b = self._eval(node.left, row), self._eval(node.right, row)
            if a is None or b is None:
                return None
            try:
                return _ARITH[type(node.op)](a, b)
            except (TypeError, ZeroDivisionError):
                return None
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, row)
            for op, right_node in zip(node.ops, node.comparators, strict=True):
                right = self._eval(right_node, row)
                if left is None or right is None:
                    return False
                try:
                    if not _COMPARE[type(op)](left, right):
                        return False
                except TypeError:
                    return False
                left = right
            return True
        assert isinstance(node, ast.Call)  # abs(x), the only call the parser admits
        value = self._eval(node.args[0], row)
        try:
            return None if value is None else abs(value)
        except TypeError:
            return None

    def __str__(self) -> str:
        return self.text
