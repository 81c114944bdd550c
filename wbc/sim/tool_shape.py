r"""Contact geometry of the tool: its shape spec (ball or flat face) and its contact points.

Tool frame: origin at the centre of the tool face (flat tool) or at the tip of the ball (ball
tool); Z points **out of** the tool face, i.e. towards the surface when pressing. The tool body
lies at ``z < 0`` in its own frame. All points are in the tool frame [m]; their weights [-] are
those of :class:`ToolGeometry`.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["ToolGeometry", "ToolShapeSpec"]


class ToolShapeSpec(BaseModel):
    """Contact geometry of the tool: a ball or a flat rectangular face.

    Solanes' tool is a 43 x 43 x 10 mm block: ``{kind: flat, size_x: 0.043, size_y: 0.043}``.
    """

    model_config = ConfigDict(extra="forbid")

    kind: Literal["ball", "flat"] = Field(description="ball or flat.")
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

    @model_validator(mode="after")
    def _check(self) -> ToolShapeSpec:
        if self.kind == "ball":
            if self.radius is None:
                raise ValueError("a ball tool needs `radius` [m]")
            if self.size_x is not None or self.size_y is not None:
                raise ValueError("size_x / size_y are for a flat tool; a ball tool has `radius`")
        else:
            if self.size_x is None or self.size_y is None:
                raise ValueError("a flat tool needs `size_x` and `size_y` [m]")
            if self.radius is not None:
                raise ValueError("`radius` is for a ball tool; a flat tool has size_x / size_y")
        return self


class ToolGeometry:
    r"""Contact points of the tool, in the TOOL frame.

    Flat tool (face ``a x b`` = ``size_x x size_y`` in the tool's ``z = 0`` plane): an ``n x n``
    tensor Gauss-Legendre grid, points :math:`(\tfrac a2 \xi_i, \tfrac b2 \xi_j, 0)` with weights
    :math:`w_{ij} = W_i W_j / 4` (:math:`\sum w_{ij} = 1`). Gauss-Legendre of order ``n >= 2``
    integrates polynomials up to degree ``2n - 1`` exactly, so the discrete zeroth, first and second
    moments equal those of the continuous face: :math:`\sum w x^2 = a^2/12`,
    :math:`\sum w y^2 = b^2/12`, :math:`\sum w x y = 0`. With the whole face in contact a flat
    press gives exactly ``K_e * delta`` and a tilted press gives exactly the continuous face's force
    and torque (the pressure is linear in position). Gauss points lie inside the face, so partial
    contact near an edge is resolved only to about ``a / n``.

    Side points (obstacle contact): ``side_points_per_edge`` points along each edge of the face
    perimeter, corners shared, at mid-thickness ``z = -thickness / 2``. Trapezoid weights per edge,
    normalised so the points of one edge sum to 1 (corners ``1 / (2 (m - 1))``, others
    ``1 / (m - 1)``): a full edge flush against an obstacle face at depth ``e`` gets exactly
    ``stiffness * e``.

    Ball tool (radius ``r``): the tool origin is the tip, the centre is at ``(0, 0, -r)``; the
    single face point is the sphere's lowest point along the surface normal, ``c - r n`` (it
    depends on the orientation, see :meth:`face_points_for`), weight 1. Side points:
    ``ring_points`` points on the equator (``z = -r``), weight 1 each.
    """

    def __init__(self, spec: ToolShapeSpec | dict) -> None:
        if not isinstance(spec, ToolShapeSpec):
            spec = ToolShapeSpec.model_validate(spec)
        self.spec = spec
        self.kind = spec.kind
        if spec.kind == "flat":
            a, b = float(spec.size_x), float(spec.size_y)  # type: ignore[arg-type]
            xi, wi = np.polynomial.legendre.leggauss(spec.grid)
            gx, gy = np.meshgrid(0.5 * a * xi, 0.5 * b * xi, indexing="ij")
            gw = np.outer(wi, wi) / 4.0
            self.face_points_in_tool = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
            self.face_weights = gw.ravel()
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
            self.side_points_in_tool = np.column_stack(
                [side, np.full(len(side), -0.5 * spec.thickness)]
            )
            self.side_weights = np.array(wts)
            self.radius = None
            self.ball_center_in_tool = None
            self.bounding_radius = 0.5 * math.hypot(a, b)
        else:
            r = float(spec.radius)  # type: ignore[arg-type]
            self.radius = r
            self.ball_center_in_tool = np.array([0.0, 0.0, -r])
            self.face_points_in_tool = np.zeros((1, 3))
            self.face_weights = np.ones(1)
            ang = np.linspace(0.0, 2.0 * np.pi, spec.ring_points, endpoint=False)
            self.side_points_in_tool = np.column_stack(
                [r * np.cos(ang), r * np.sin(ang), np.full(ang.size, -r)]
            )
            self.side_weights = np.ones(ang.size)
            self.bounding_radius = r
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
        if self.kind == "flat":
            return self.face_points_in_tool.copy()
        normal_in_tool = np.asarray(R_tool_to_surface)[2, :]
        return (self.ball_center_in_tool - self.radius * normal_in_tool)[None, :]

    def face_second_moments(self) -> tuple[float, float, float]:
        """Weighted discrete moments ``(sum w x^2, sum w y^2, sum w x y)`` of the face [m^2]."""
        x, y = self.face_points_in_tool[:, 0], self.face_points_in_tool[:, 1]
        w = self.face_weights
        return float(w @ (x * x)), float(w @ (y * y)), float(w @ (x * y))
