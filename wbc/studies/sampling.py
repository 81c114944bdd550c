"""Sampled values of a Monte-Carlo study: ``--sample PATH=DIST`` and reproducible draws.

Distributions (``DIST``):

- ``uniform(a,b)``: a float in ``[a, b)``;
- ``normal(mu,sigma)``: a float, mean ``mu``, standard deviation ``sigma`` > 0;
- ``loguniform(a,b)``: a float whose logarithm is uniform, ``0 < a < b``;
- ``int(a,b)``: an integer from ``a`` to ``b``, both included;
- ``choice(v1,v2,...)``: one of the values (each read as YAML, like ``--set``), equally likely;
- ``seed``: a fresh integer in ``[0, 2**31)`` (e.g. ``plant.model_error.jacobian_sign_seed``).

Every value is drawn from its own stream, seeded by the study's ``--seed``, the run's index
and the path: the same ``--seed`` gives the same draws, run ``i``'s draws do not depend on the
number of runs, and adding a ``--sample`` does not change the others' draws.
"""

from __future__ import annotations

import contextlib
import math
import re
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wbc.core.errors import OptionError, ScenarioError, WbcError
from wbc.core.safe_yaml import excerpt, parse_yaml

SEED_RANGE = 2**31
"""``seed`` draws integers in ``[0, SEED_RANGE)``."""

KINDS = ("uniform", "normal", "loguniform", "int", "choice", "seed")
"""The distributions."""

_CALL = re.compile(r"^\s*([A-Za-z_]+)\s*(?:\((.*)\))?\s*$", re.DOTALL)


class SampleError(OptionError):
    """A bad ``--sample`` specification."""

    option = "--sample"


@dataclass(frozen=True)
class Distribution:
    """A distribution of one sampled value.

    Attributes:
        kind: one of :data:`KINDS`.
        params: its parameters (numbers; the values of a ``choice``).
    """

    kind: str
    params: tuple[Any, ...] = ()

    def draw(self, rng: np.random.Generator) -> Any:
        """One value (a Python float, int or the chosen value)."""
        k, p = self.kind, self.params
        if k == "uniform":
            return float(rng.uniform(p[0], p[1]))
        if k == "normal":
            return float(rng.normal(p[0], p[1]))
        if k == "loguniform":
            return float(math.exp(rng.uniform(math.log(p[0]), math.log(p[1]))))
        if k == "int":
            return int(rng.integers(p[0], p[1], endpoint=True))
        if k == "choice":
            return p[int(rng.integers(len(p)))]
        return int(rng.integers(SEED_RANGE))

    @property
    def bounds(self) -> tuple[float, float] | None:
        """``(low, high)`` of a bounded numeric distribution, else None."""
        if self.kind in ("uniform", "loguniform", "int"):
            return float(self.params[0]), float(self.params[1])
        return None

    def __str__(self) -> str:
        if self.kind == "seed":
            return "seed"
        return f"{self.kind}({', '.join(str(p) for p in self.params)})"


@dataclass(frozen=True)
class Sample:
    """A sampled dotted path of the scenario and its distribution."""

    path: str
    dist: Distribution


def _number(text: str, spec: str) -> float:
    try:
        value = parse_yaml(text, "<sample>")
    except ScenarioError as exc:
        raise SampleError(spec, f"{excerpt(text)} is not valid YAML: {exc.cause}") from exc
    if isinstance(value, str):  # YAML 1.1 reads 1e4 as a string
        with contextlib.suppress(ValueError):
            value = float(value)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SampleError(spec, f"{text.strip()!r} is not a finite number")
    return value


def parse_distribution(text: str, spec: str | None = None) -> Distribution:
    """Parse ``uniform(0,0.15)``, ``int(1,5)``, ``choice(hqp,nullspace)``, ``seed``, ...

    Args:
        text: the distribution.
        spec: the whole option, for the message (default ``text``).

    Raises:
        SampleError: an unknown distribution, a wrong number of parameters, or parameters out
            of their domain.
    """
    spec = text if spec is None else spec
    m = _CALL.match(text)
    if not m:
        raise SampleError(spec, f"expected one of {', '.join(KINDS)}, e.g. uniform(0,0.15)")
    kind, args_text = m.group(1), m.group(2)
    if kind not in KINDS:
        from wbc.core.errors import closest

        hint = closest(kind, KINDS)
        did = f" (did you mean {hint!r}?)" if hint else ""
        raise SampleError(spec, f"unknown distribution {kind!r}{did}; known: {', '.join(KINDS)}")
    if kind == "seed":
        if args_text is not None and args_text.strip():
            raise SampleError(spec, "seed takes no parameters")
        return Distribution("seed")
    if args_text is None or not args_text.strip():
        raise SampleError(spec, f"{kind} needs parameters, e.g. {kind}(a,b)")
    raw = [a.strip() for a in args_text.split(",")]
    if any(not a for a in raw):
        raise SampleError(spec, "an empty parameter between commas")
    if kind == "choice":
        values = []
        for a in raw:
            try:
                v = parse_yaml(a, "<sample>")
            except ScenarioError as exc:
                raise SampleError(spec, f"{excerpt(a)} is not valid YAML: {exc.cause}") from exc
            if isinstance(v, dict | list):
                raise SampleError(spec, f"choice value {a!r} is not a scalar")
            if isinstance(v, str):
                with contextlib.suppress(ValueError):
                    v = float(v)
            values.append(v)
        if len(set(map(repr, values))) != len(values):
            raise SampleError(spec, f"choice values repeated: {raw}")
        return Distribution("choice", tuple(values))
    if len(raw) != 2:
        raise SampleError(spec, f"{kind} takes two parameters, got {len(raw)}")
    a, b = (_number(x, spec) for x in raw)
    if kind == "uniform" and not a < b:
        raise SampleError(spec, f"uniform(a,b) needs a < b, got {a:g}, {b:g}")
    if kind == "normal" and not b > 0:
        raise SampleError(spec, f"normal(mu,sigma) needs sigma > 0, got {b:g}")
    if kind == "loguniform" and not 0 < a < b:
        raise SampleError(spec, f"loguniform(a,b) needs 0 < a < b, got {a:g}, {b:g}")
    if kind == "int":
        if not (float(a).is_integer() and float(b).is_integer()):
            raise SampleError(spec, f"int(a,b) needs integers, got {a:g}, {b:g}")
        a, b = int(a), int(b)
        if a > b:
            raise SampleError(spec, f"int(a,b) needs a <= b, got {a}, {b}")
    return Distribution(kind, (a, b))


def parse_sample(text: str) -> Sample:
    """Parse ``dotted.path=DIST`` (see the module docstring).

    Raises:
        SampleError: no ``=``, an empty path, or a bad distribution.
    """
    if "=" not in text:
        raise SampleError(text, "expected dotted.path=DIST, e.g. plant.dt=uniform(0.001,0.002)")
    path, _, dist = text.partition("=")
    path = path.strip()
    if not path:
        raise SampleError(text, "the path before '=' is empty")
    return Sample(path, parse_distribution(dist, text))


def check_samples(samples: Sequence[Sample]) -> None:
    """Refuse no sample at all or a path sampled twice.

    Raises:
        SampleError: the problem.
    """
    if not samples:
        raise SampleError("", "give at least one --sample PATH=DIST")
    paths = [s.path for s in samples]
    twice = sorted({p for p in paths if paths.count(p) > 1})
    if twice:
        raise SampleError(", ".join(twice), "a path is sampled twice")


def rng_for(seed: int, index: int, path: str) -> np.random.Generator:
    """The random stream of one value: the study's seed, the run's index, the path."""
    return np.random.default_rng([seed, index, zlib.crc32(path.encode("utf-8"))])


def draw_run(samples: Sequence[Sample], seed: int, index: int) -> dict[str, Any]:
    """The sampled values of run ``index``, by path, in the order of ``samples``.

    Raises:
        WbcError: a negative seed.
    """
    if seed < 0:
        raise WbcError(f"--seed must be >= 0, got {seed}")
    return {s.path: s.dist.draw(rng_for(seed, index, s.path)) for s in samples}


def override(path: str, value: Any) -> str:
    """The ``--set`` assignment of a value (YAML; floats written to round-trip exactly)."""
    import yaml

    text = yaml.safe_dump(value, default_flow_style=True).strip()
    return f"{path}={text.removesuffix(chr(10) + '...').strip()}"
