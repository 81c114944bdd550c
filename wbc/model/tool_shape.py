r"""Contact geometry of the tool: its shape spec (ball or flat face) and its contact points.

Tool frame: origin at the centre of the tool face (flat tool) or at the tip of the ball (ball
tool); Z points **out of** the tool face, i.e. towards the surface when pressing. The tool body
lies at ``z < 0`` in its own frame. All points are in the tool frame [m]; their weights [-] are
those of :class:`ToolGeometry`.
"""

from __future__ import annotations

import math
from typing import ClassVar, NamedTuple

import numpy as np
from pydantic import Field, field_validator, model_validator

from wbc.core.declaration import Declaration
from wbc.core.errors import UnknownName
from wbc.core.registry import Registry

__all__ = ["TOOL_SHAPES", "BallShape", "FlatShape", "ToolGeometry", "ToolShape", "ToolShapeSpec"]

TOOL_SHAPES: Registry[type[ToolShape]] = Registry("tool shape")
"""The ``kind`` of a tool shape -> its :class:`ToolShape`."""


class ToolShapeSpec(Declaration):
    """Contact geometry of the tool: its ``kind`` (a registered :class:`ToolShape`) and sizes.

    Solanes' tool is a 43 x 43 x 10 mm block: ``{kind: flat, size_x: 0.043, size_y: 0.043}``.
    """

    kind: str = Field(description="a registered tool shape: ball or flat.")
    radius: float | None = Field(None, gt=0, description="Ball radius [m] (ball only).")
    size_x: float | None = Field(None, gt=0, description="Face extent along tool X [m] (flat).")
    size_y: float | None = Field(None, gt=0, description="Face extent along tool Y [m] (flat).")
    thickness: float = Field(
        0.01, gt=0, description="Tool thickness behind the face [m] (flat; side points at half)."
    )
    grid: int = Field(4, ge=2, le=12, description="Gauss-Legendre face points per side [-] (flat).")
    side_points_per_edge: int = Field(
        5, ge=2, le=50, description="Side points per face edge incl. both corners [-] (flat)."
    )
    ring_points: int = Field(
        16, ge=3, le=200, description="Side points on the ball's equator [-] (ball)."
    )

    @field_validator("kind")
    @classmethod
    def _registered(cls, kind: str) -> str:
        if kind not in TOOL_SHAPES:
            raise ValueError(str(UnknownName("tool shape", kind, TOOL_SHAPES.names())))
        return kind

    @model_validator(mode="after")
    def _check(self) -> ToolShapeSpec:
        TOOL_SHAPES.get(self.kind).check(self)
        return self


class ToolPoints(NamedTuple):
    """The contact points of a tool shape, in the tool frame.

    Attributes:
        face: face points (N, 3) [m]; face_weights: their weights (N,) [-], summing to 1.
        side: side (obstacle) points (M, 3) [m]; side_weights: their weights (M,) [-].
        bounding_radius: radius of the face about the tool origin [m].
        radius: ball radius [m] (None for a face).
        ball_center: ball centre in the tool frame [m] (None for a face).
    """

    face: np.ndarray
    face_weights: np.ndarray
    side: np.ndarray
    side_weights: np.ndarray
    bounding_radius: float
    radius: float | None = None
    ball_center: np.ndarray | None = None


class ToolShape:
    """One kind of tool: how its spec is checked and where its contact points are."""

    kind: ClassVar[str] = ""
    face_follows_normal: ClassVar[bool] = False
    """True when the face point moves with the orientation (a ball's lowest point)."""

    @staticmethod
    def check(spec: ToolShapeSpec) -> None:
        """Raise ValueError if ``spec`` lacks a size this shape needs or has another's."""

    @staticmethod
    def points(spec: ToolShapeSpec) -> ToolPoints:
        """The contact points of a checked ``spec``."""
        raise NotImplementedError


@TOOL_SHAPES.register("flat")
class FlatShape(ToolShape):
    r"""A flat rectangular face ``size_x x size_y`` in the tool's ``z = 0`` plane.

    Face: an ``n x n`` tensor Gauss-Legendre grid, points :math:`(\tfrac a2 \xi_i, \tfrac b2
    \xi_j, 0)` with weights :math:`w_{ij} = W_i W_j / 4` (:math:`\sum w_{ij} = 1`). Side points:
    ``side_points_per_edge`` per edge of the perimeter, corners shared, at mid-thickness, trapezoid
    weights normalised to 1 per edge.
    """

    kind = "flat"

    @staticmethod
    def check(spec: ToolShapeSpec) -> None:
        """``size_x`` and ``size_y``, no ``radius``."""
        if spec.size_x is None or spec.size_y is None:
            raise ValueError("a flat tool needs `size_x` and `size_y` [m]")
        if spec.radius is not None:
            raise ValueError("`radius` is for a ball tool; a flat tool has size_x / size_y")

    @staticmethod
    def points(spec: ToolShapeSpec) -> ToolPoints:
        """Gauss-Legendre face points and perimeter side points."""
        a, b = float(spec.size_x), float(spec.size_y)  # type: ignore[arg-type]
        xi, wi = np.polynomial.legendre.leggauss(spec.grid)
        gx, gy = np.meshgrid(0.5 * a * xi, 0.5 * b * xi, indexing="ij")
        gw = np.outer(wi, wi) / 4.0
        face = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
        m = spec.side_points_per_edge
        s = np.linspace(-1.0, 1.0, m)[:-1]  # each edge without its end corner
        corners = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
        pts, wts = [], []
        for k in range(4):
            c0, c1 = corners[k], corners[(k + 1) % 4]
            for j, sj in enumerate(s):
                pts.append(c0 + 0.5 * (sj + 1.0) * (c1 - c0))
                wts.append(0.5 / (m - 1) if j == 0 else 1.0 / (m - 1))
        side = np.array(pts) * [0.5 * a, 0.5 * b]
        side = np.column_stack([side, np.full(len(side), -0.5 * spec.thickness)])
        return ToolPoints(face, gw.ravel(), side, np.array(wts), 0.5 * math.hypot(a, b))


@TOOL_SHAPES.register("ball")
class BallShape(ToolShape):
    """A ball of ``radius``: the tool origin is its tip, its centre at ``(0, 0, -r)``.

    The single face point is the lowest point along the surface normal (it follows the
    orientation); side points: ``ring_points`` on the equator, weight 1 each.
    """

    kind = "ball"
    face_follows_normal = True

    @staticmethod
    def check(spec: ToolShapeSpec) -> None:
        """``radius``, no face sizes."""
        if spec.radius is None:
            raise ValueError("a ball tool needs `radius` [m]")
        if spec.size_x is not None or spec.size_y is not None:
            raise ValueError("size_x / size_y are for a flat tool; a ball tool has `radius`")

    @staticmethod
    def points(spec: ToolShapeSpec) -> ToolPoints:
        """The tip and the equator."""
        r = float(spec.radius)  # type: ignore[arg-type]
        ang = np.linspace(0.0, 2.0 * np.pi, spec.ring_points, endpoint=False)
        side = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(ang.size, -r)])
        return ToolPoints(
            np.zeros((1, 3)), np.ones(1), side, np.ones(ang.size), r, r, np.array([0.0, 0.0, -r])
        )


class ToolGeometry:
    r"""Contact points of the tool, in the TOOL frame, from its registered shape.

    For the flat tool, Gauss-Legendre of order ``n >= 2`` integrates polynomials up to degree
    ``2n - 1`` exactly, so the discrete zeroth, first and second moments equal those of the
    continuous face: :math:`\sum w x^2 = a^2/12`, :math:`\sum w y^2 = b^2/12`,
    :math:`\sum w x y = 0`. With the whole face in contact a flat press gives exactly
    ``K_e * delta`` and a tilted press gives exactly the continuous face's force and torque (the
    pressure is linear in position). Gauss points lie inside the face, so partial contact near an
    edge is resolved only to about ``a / n``. A full edge flush against an obstacle face at depth
    ``e`` gets exactly ``stiffness * e`` (side weights sum to 1 per edge).
    """

    def __init__(self, spec: ToolShapeSpec | dict) -> None:
        if not isinstance(spec, ToolShapeSpec):
            spec = ToolShapeSpec.model_validate(spec)
        self.spec = spec
        self.kind = spec.kind
        self.shape = TOOL_SHAPES.get(spec.kind)
        pts = self.shape.points(spec)
        self.face_points_in_tool = pts.face
        self.face_weights = pts.face_weights
        self.side_points_in_tool = pts.side
        self.side_weights = pts.side_weights
        self.bounding_radius = pts.bounding_radius
        self.radius = pts.radius
        self.ball_center_in_tool = pts.ball_center
        for arr in (
            self.face_points_in_tool,
            self.face_weights,
            self.side_points_in_tool,
            self.side_weights,
        ):
            arr.setflags(write=False)

    @property
    def n_face(self) -> int:
        """Number of face contact points."""
        return self.face_points_in_tool.shape[0]

    @property
    def n_side(self) -> int:
        """Number of side (obstacle) points."""
        return self.side_points_in_tool.shape[0]

    def face_points_for(self, R_tool_to_surface: np.ndarray) -> np.ndarray:
        """Face contact points ``(N, 3)`` in the tool frame [m] for a tool orientation.

        Fixed for the flat tool; for the ball the lowest point along the surface normal.
        """
        if not self.shape.face_follows_normal:
            return self.face_points_in_tool.copy()
        normal_in_tool = np.asarray(R_tool_to_surface)[2, :]
        return (self.ball_center_in_tool - self.radius * normal_in_tool)[None, :]

    def face_second_moments(self) -> tuple[float, float, float]:
        """Weighted discrete moments ``(sum w x^2, sum w y^2, sum w x y)`` of the face [m^2]."""
        x, y = self.face_points_in_tool[:, 0], self.face_points_in_tool[:, 1]
        w = self.face_weights
        return float(w @ (x * x)), float(w @ (y * y)), float(w @ (x * y))
