"""Reading YAML that may hold anything: the result is a value or a short ScenarioError.

Declarations and ``--set`` values are read by PyYAML's safe loader (the libyaml one when PyYAML
has it) with a composer of its own, which checks the document while it is built from the
parser's events, before anything is constructed:

- nesting at most :data:`MAX_DEPTH` lists and mappings deep;
- at most :data:`MAX_ITEMS` elements in one list or entries in one mapping;
- at most :data:`MAX_VALUES` values in the whole document *with every alias expanded*, counted
  as the aliases are met, so that an "alias bomb" is refused without being expanded; an alias
  inside the value it names (a recursive document) is refused too;
- no duplicate keys in a mapping (keys equal as Python values, ``1`` and ``1.0`` included);
  mapping keys are scalars;
- explicit tags only among the core ones (``!!str``, ``!!int``, ``!!float``, ``!!bool``,
  ``!!null``, ``!!seq``, ``!!map``): no ``!!binary``, ``!!python/...`` or custom ``!tag``;
- integers in ``[-2**63, 2**63)``.

Files are read as at most :data:`MAX_BYTES` bytes of UTF-8. Every error names the file and,
where there is one, the line; its cause is at most :data:`MAX_CAUSE` characters. With libyaml
the largest documents allowed take well under a second and about 60 MB to read.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from yaml.composer import ComposerError
from yaml.constructor import ConstructorError
from yaml.events import (
    AliasEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
    SequenceStartEvent,
    StreamEndEvent,
)
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from wbc.core.errors import ScenarioError

MAX_BYTES = 1_000_000
"""Largest file (and ``--set`` value) read [bytes]."""
MAX_DEPTH = 50
"""Deepest nesting of lists and mappings."""
MAX_ITEMS = 100_000
"""Most elements of one list, or entries of one mapping."""
MAX_VALUES = 120_000
"""Most values (scalars, lists and mappings) of a document with its aliases expanded."""
INT_LIMIT = 2**63
"""Integers must lie in ``[-INT_LIMIT, INT_LIMIT)``."""
MAX_CAUSE = 200
"""Longest cause of an error [characters]."""

_CORE = "tag:yaml.org,2002:"
CORE_TAGS = frozenset(_CORE + t for t in ("null", "bool", "int", "float", "str", "seq", "map"))
"""The explicit tags allowed."""
_INT_TAG = _CORE + "int"
_STR_TAG = _CORE + "str"
_MERGE_TAG = _CORE + "merge"
_VALUE_TAG = _CORE + "value"
_MERGE_KEY = object()
_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE


def excerpt(text: Any, limit: int = 40, quote: bool = True) -> str:
    """A value for a message: its ``repr`` (or ``str``), cut to ``limit`` characters."""
    shown = repr(text) if quote else str(text)
    return shown if len(shown) <= limit else shown[: limit - 3] + "..."


def _tag_name(tag: str) -> str:
    return excerpt("!!" + tag[len(_CORE) :] if tag.startswith(_CORE) else tag, 40, quote=False)


def _short(cause: str) -> str:
    cause = " ".join(cause.split())
    return cause if len(cause) <= MAX_CAUSE else cause[: MAX_CAUSE - 3] + "..."


class _Refused(yaml.YAMLError):
    """A limit or rule of this loader broken at ``mark``."""

    def __init__(self, cause: str, mark: Any):
        super().__init__(cause)
        self.cause = cause
        self.mark = mark


if TYPE_CHECKING:  # the parser, resolver and constructor it is mixed with, as a type checker sees
    from yaml import SafeLoader as _Loader
else:
    _Loader = object


class _CheckingComposer(_Loader):
    """Composer (as ``yaml.composer.Composer``) that checks the limits while composing.

    Mixed in before the parser, it replaces the composer of PyYAML's loaders, the libyaml one
    included (whose own composer cannot be watched), and reads the parser's events.
    """

    def _init_checks(self) -> None:
        self.anchors: dict[str, Any] = {}
        self._anchor_sizes: dict[str, int] = {}
        self._anchor_heights: dict[str, int] = {}
        self._values = 0
        self._depth = 0
        self._deepest = 0

    # --- counting -------------------------------------------------------------------------

    def _count(self, n: int, mark: Any, alias: str | None = None) -> None:
        self._values += n
        if self._values > MAX_VALUES:
            if alias is None:
                cause = f"the document holds more than {MAX_VALUES} values"
            else:
                cause = (
                    f"the alias *{excerpt(alias, 30, quote=False)} expands the document to more "
                    f"than {MAX_VALUES} values"
                )
            raise _Refused(cause, mark)

    def _reach(self, depth: int, mark: Any) -> None:
        if depth > MAX_DEPTH:
            raise _Refused(f"lists and mappings nested deeper than {MAX_DEPTH} levels", mark)
        self._deepest = max(self._deepest, depth)

    def _enter(self, mark: Any) -> None:
        self._depth += 1
        self._reach(self._depth, mark)

    # --- composing ------------------------------------------------------------------------

    def get_single_node(self) -> Any:
        """The root node of the only document of the stream (None if the stream is empty)."""
        self.get_event()  # stream start
        document = None
        if not self.check_event(StreamEndEvent):
            self.get_event()  # document start
            document = self.compose_node(None, None)
            self.get_event()  # document end
        if not self.check_event(StreamEndEvent):
            event = self.get_event()
            raise ComposerError(
                "expected a single document in the stream",
                document.start_mark if document is not None else None,
                "but found another document",
                event.start_mark,
            )
        self.get_event()  # stream end
        return document

    def compose_node(self, parent: Any, index: Any) -> Any:
        """One node: an alias, a scalar, a list or a mapping."""
        event = self.peek_event()
        if isinstance(event, AliasEvent):
            self.get_event()
            return self._compose_alias(event)
        anchor, tag = event.anchor, event.tag
        if tag is not None and tag != "!" and tag not in CORE_TAGS:
            raise _Refused(
                f"the tag {_tag_name(tag)} is not allowed (only !!str, !!int, !!float, !!bool, "
                "!!null, !!seq, !!map)",
                event.start_mark,
            )
        if anchor is None:
            return self._compose_value(event, parent, index, None)
        if anchor in self.anchors:
            raise ComposerError(
                f"found duplicate anchor {excerpt(anchor)}; first occurrence",
                self.anchors[anchor].start_mark,
                "second occurrence",
                event.start_mark,
            )
        values_before, deepest_before = self._values, self._deepest
        self._deepest = self._depth
        node = self._compose_value(event, parent, index, anchor)
        # what an alias of it adds: its values, and the nesting below it
        self._anchor_sizes[anchor] = self._values - values_before
        self._anchor_heights[anchor] = self._deepest - self._depth
        self._deepest = max(self._deepest, deepest_before)
        return node

    def _compose_alias(self, event: Any) -> Any:
        anchor = event.anchor
        if anchor not in self.anchors:
            raise ComposerError(
                None, None, f"found undefined alias {excerpt(anchor)}", event.start_mark
            )
        size = self._anchor_sizes.get(anchor)
        if size is None:
            raise _Refused(
                f"the alias *{excerpt(anchor, 30, quote=False)} is inside the value it names "
                "(a recursive document)",
                event.start_mark,
            )
        self._count(size, event.start_mark, anchor)
        self._reach(self._depth + self._anchor_heights[anchor], event.start_mark)
        return self.anchors[anchor]

    def _compose_value(self, event: Any, parent: Any, index: Any, anchor: str | None) -> Any:
        paths = bool(self.yaml_path_resolvers)
        if paths:
            self.descend_resolver(parent, index)
        if isinstance(event, ScalarEvent):
            node = self.compose_scalar_node(anchor)
        elif isinstance(event, SequenceStartEvent):
            node = self.compose_sequence_node(anchor)
        elif isinstance(event, MappingStartEvent):
            node = self.compose_mapping_node(anchor)
        else:  # the parsers never get here
            raise ComposerError(None, None, "expected a value", event.start_mark)
        if paths:
            self.ascend_resolver()
        return node

    def compose_scalar_node(self, anchor: str | None) -> ScalarNode:
        """A scalar; integers are checked against :data:`INT_LIMIT`."""
        event = self.get_event()
        tag, value = event.tag, event.value
        if tag is None or tag == "!":
            tag = self.resolve(ScalarNode, value, event.implicit)
        node = ScalarNode(tag, value, event.start_mark, event.end_mark, style=event.style)
        if anchor is not None:
            self.anchors[anchor] = node
        self._count(1, event.start_mark)
        if tag == _INT_TAG and len(value) > 17:  # 17 characters or fewer: inside the range
            self._check_int(node)
        return node

    def compose_sequence_node(self, anchor: str | None) -> SequenceNode:
        """A list of at most :data:`MAX_ITEMS` elements."""
        start = self.get_event()
        tag = start.tag
        if tag is None or tag == "!":
            tag = self.resolve(SequenceNode, None, start.implicit)
        node = SequenceNode(tag, [], start.start_mark, None, flow_style=start.flow_style)
        if anchor is not None:
            self.anchors[anchor] = node
        self._count(1, start.start_mark)
        self._enter(start.start_mark)
        index = 0
        while not self.check_event(SequenceEndEvent):
            if index == MAX_ITEMS:
                raise _Refused(f"a list of more than {MAX_ITEMS} elements", start.start_mark)
            node.value.append(self.compose_node(node, index))
            index += 1
        node.end_mark = self.get_event().end_mark
        self._depth -= 1
        return node

    def compose_mapping_node(self, anchor: str | None) -> MappingNode:
        """A mapping of at most :data:`MAX_ITEMS` entries, scalar keys, no key twice."""
        start = self.get_event()
        tag = start.tag
        if tag is None or tag == "!":
            tag = self.resolve(MappingNode, None, start.implicit)
        node = MappingNode(tag, [], start.start_mark, None, flow_style=start.flow_style)
        if anchor is not None:
            self.anchors[anchor] = node
        self._count(1, start.start_mark)
        self._enter(start.start_mark)
        first_line: dict[Any, int] = {}
        while not self.check_event(MappingEndEvent):
            if len(node.value) == MAX_ITEMS:
                raise _Refused(f"a mapping of more than {MAX_ITEMS} entries", start.start_mark)
            key = self.compose_node(node, None)
            if not isinstance(key, ScalarNode):
                raise _Refused(
                    "a mapping key must be a plain value, not a list or mapping", key.start_mark
                )
            identity = self._key_identity(key)
            if identity in first_line:
                raise _Refused(
                    f"duplicate key {excerpt(key.value)} (first given on line "
                    f"{first_line[identity] + 1})",
                    key.start_mark,
                )
            first_line[identity] = key.start_mark.line
            value = self.compose_node(node, key)
            node.value.append((key, value))
        node.end_mark = self.get_event().end_mark
        self._depth -= 1
        return node

    # --- scalars checked while composing ---------------------------------------------------

    def _key_identity(self, key: ScalarNode) -> Any:
        """What the key becomes in the Python mapping (``1`` and ``1.0`` are the same key)."""
        if key.tag == _STR_TAG:
            return key.value
        if key.tag == _MERGE_TAG:
            return _MERGE_KEY
        if key.tag == _VALUE_TAG:  # the constructor makes "=" keys strings
            return "="
        value = self.construct_object(key)
        try:
            hash(value)
        except TypeError:
            return id(key)
        return value

    def _check_int(self, node: ScalarNode) -> None:
        if len(node.value) > 100:
            raise _Refused(f"integer {excerpt(node.value)} has too many digits", node.start_mark)
        value = self.construct_object(node)
        if not -INT_LIMIT <= value < INT_LIMIT:
            raise _Refused(
                f"integer {excerpt(node.value)} is out of range (-2**63 to 2**63 - 1)",
                node.start_mark,
            )

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        """The constructor's ``construct_object``; a failure becomes a YAML error at the node."""
        try:
            return super().construct_object(node, deep)
        except yaml.YAMLError:
            raise
        except Exception as exc:  # timestamps out of range, !!bool maybe, !!int x, ...
            shown = excerpt(node.value) if isinstance(node, ScalarNode) else "value"
            raise ConstructorError(
                None, None, f"cannot read {shown}: {excerpt(exc, 80, quote=False)}", node.start_mark
            ) from exc


class PureLoader(_CheckingComposer, yaml.SafeLoader):
    """The checking loader on PyYAML's pure-Python parser."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._init_checks()


if getattr(yaml, "__with_libyaml__", False):

    class FastLoader(_CheckingComposer, yaml.CSafeLoader):
        """The checking loader on libyaml's parser."""

        def __init__(self, stream: str):
            super().__init__(stream)
            self._init_checks()

    Loader: type = FastLoader
    """The loader used: libyaml's parser if PyYAML has it, else the pure-Python one."""
else:  # pragma: no cover - PyYAML built without libyaml
    Loader = PureLoader


def is_file(path: Path) -> bool:
    """``path.is_file()``, False also for a path the system refuses (a name too long...)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def _cause_of(exc: yaml.YAMLError) -> tuple[str, str]:
    """``(where, cause)`` of a YAML error."""
    if isinstance(exc, _Refused):
        return f"line {exc.mark.line + 1}, column {exc.mark.column + 1}", exc.cause
    if isinstance(exc, yaml.reader.ReaderError):  # not met after the check of the characters
        return f"offset {exc.position}", f"invalid YAML: {exc.reason} (#x{exc.character:x})"
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    return where, "invalid YAML: " + (f"{context}, {problem}" if context else problem)


def parse_yaml(text: str, file: str | Path = "<string>", loader: type | None = None) -> Any:
    """The value of a YAML document (None if empty), checked as the module says.

    Args:
        text: the YAML text.
        file: what it is, for the messages (a path, or ``<override>``).
        loader: :class:`PureLoader` or the default :data:`Loader`.

    Raises:
        ScenarioError: the text is too long, is not YAML, or breaks a limit.
    """
    if len(text) > MAX_BYTES:
        raise ScenarioError(str(file), "", f"too long: more than {MAX_BYTES} characters")
    bad = _NON_PRINTABLE.search(text)
    if bad is not None:  # as both readers refuse them, but named by line for both
        line = text.count("\n", 0, bad.start()) + 1
        column = bad.start() - (text.rfind("\n", 0, bad.start()) + 1) + 1
        raise ScenarioError(
            str(file),
            f"line {line}, column {column}",
            f"invalid YAML: the character #x{ord(bad.group()):x} is not allowed",
        )
    instance = None
    try:
        instance = (loader or Loader)(text)  # the pure-Python reader checks the text here
        return instance.get_single_data()
    except yaml.YAMLError as exc:
        where, cause = _cause_of(exc)
        raise ScenarioError(str(file), where, _short(cause)) from exc
    except (RecursionError, MemoryError):
        raise ScenarioError(str(file), "", "the document is too complex to read") from None
    finally:
        if instance is not None:
            instance.dispose()


def read_yaml_file(path: str | Path, loader: type | None = None) -> Any:
    """The value of a YAML file of at most :data:`MAX_BYTES` bytes of UTF-8.

    Args:
        path: the file.
        loader: as in :func:`parse_yaml`.

    Raises:
        ScenarioError: the file is missing, unreadable, too large, not UTF-8, or its YAML is
            invalid or breaks a limit.
    """
    path = Path(path)
    file = str(path)
    if not is_file(path):
        raise ScenarioError(file, "", "file not found")
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise ScenarioError(file, "", f"file too large: {size} bytes (limit {MAX_BYTES})")
        with path.open("rb") as stream:
            data = stream.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(file, "", _short(f"cannot read: {exc.strerror or exc}")) from exc
    if len(data) > MAX_BYTES:
        raise ScenarioError(file, "", f"file too large: more than {MAX_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(
            file,
            f"line {line}",
            f"not UTF-8 text: byte 0x{data[exc.start]:02x} at byte offset {exc.start}",
        ) from exc
    return parse_yaml(text, file, loader)


__all__ = [
    "CORE_TAGS",
    "INT_LIMIT",
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_ITEMS",
    "MAX_VALUES",
    "Loader",
    "PureLoader",
    "excerpt",
    "is_file",
    "parse_yaml",
    "read_yaml_file",
]
