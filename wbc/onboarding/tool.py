"""The ``--tool`` option: ``flat:SXxSYxT`` or ``ball:R``, sizes in metres, parsed strictly."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from wbc.core.errors import OptionError

MAX_SIZE = 0.5
"""Largest tool size accepted [m]: a tool bigger than half a metre is a typo (mm for m)."""

_NUMBER = r"(\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_FLAT = re.compile(rf"flat:({_NUMBER})x({_NUMBER})x({_NUMBER})")
_BALL = re.compile(rf"ball:({_NUMBER})")


class ToolOptionError(OptionError):
    """A ``--tool`` value that is not ``flat:SXxSYxT`` or ``ball:R`` with sizes in metres."""

    option = "--tool"


@dataclass(frozen=True)
class ToolChoice:
    """A parsed ``--tool``.

    Attributes:
        shape: the tool shape mapping (:class:`wbc.model.tool_shape.ToolShapeSpec`).
        offset: distance from the sensor's face to the tool frame, along Z [m]: a flat tool's
            thickness (its frame is at the face centre), a ball's diameter (its frame is at the
            tip, the centre one radius behind).
        text: the option as given.
    """

    shape: dict[str, Any]
    offset: float
    text: str

    def describe(self) -> str:
        """``flat tool 43 x 43 x 10 mm`` or ``ball tool of radius 5 mm``."""
        s = self.shape
        if s["kind"] == "flat":
            mm = [1000 * s[k] for k in ("size_x", "size_y", "thickness")]
            return "flat tool {:g} x {:g} x {:g} mm".format(*mm)
        return f"ball tool of radius {1000 * s['radius']:g} mm"


def _size(number: str, what: str, given: str) -> float:
    value = float(number)
    if not (math.isfinite(value) and 0.0 < value <= MAX_SIZE):
        raise ToolOptionError(
            given, f"the {what} must be above 0 and at most {MAX_SIZE:g} m, got {number}"
        )
    return value


def parse_tool(text: str) -> ToolChoice:
    """Parse ``flat:0.043x0.043x0.010`` (face X, face Y, thickness) or ``ball:0.005`` (radius).

    Raises:
        ToolOptionError: anything else, a size that is not a positive number of metres up to
            :data:`MAX_SIZE`.
    """
    flat = _FLAT.fullmatch(text)
    if flat is not None:
        sx, sy, t = (
            _size(flat.group(i), what, text)
            for i, what in ((1, "face size X"), (3, "face size Y"), (5, "thickness"))
        )
        shape = {"kind": "flat", "size_x": sx, "size_y": sy, "thickness": t}
        return ToolChoice(shape, t, text)
    ball = _BALL.fullmatch(text)
    if ball is not None:
        r = _size(ball.group(1), "radius", text)
        return ToolChoice({"kind": "ball", "radius": r}, 2.0 * r, text)
    kind = text.split(":", 1)[0]
    if kind in ("flat", "ball"):
        form = "flat:SIZE_XxSIZE_YxTHICKNESS" if kind == "flat" else "ball:RADIUS"
        example = "flat:0.043x0.043x0.010" if kind == "flat" else "ball:0.005"
        raise ToolOptionError(text, f"expected {form}, sizes in metres, e.g. {example}")
    raise ToolOptionError(
        text, "expected flat:SIZE_XxSIZE_YxTHICKNESS or ball:RADIUS, sizes in metres"
    )
