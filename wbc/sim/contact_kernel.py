r"""The per-point contact law, compiled: one call per plant step, writing into given buffers.

This module is the Python face of the penalty contact of :mod:`wbc.sim.contact` (its module
docstring states the law, the frames and the sign conventions); the law itself is C++
(``src/contact_law.cpp``, in the extension ``wbc._core`` built when the package is installed),
bound here under the same names. :class:`~wbc.sim.contact.ContactModel` keeps only what is
per-step cheap and schedule-driven (the surface pose and twist, the base stiffness, the
obstacles' centres and presence at ``t``) and calls :func:`contact_step` once. The surface's defect
heights and stiffness regions are evaluated by the same compiled code, for the contact and for
:meth:`~wbc.sim.surface.Surface.height_and_gradient` / :meth:`~wbc.sim.surface.Surface.
stiffness_at_points`: one implementation of each law, no second copy.

The compiled functions take their arrays as views (C-contiguous float64, ``touched`` bool), never
copies: the outputs are written in place, an array of another dtype or layout is refused with a
``TypeError`` and one of the wrong shape with a ``ValueError`` naming the argument. The same
inputs give the same bits (built without ``-ffast-math`` and without FMA contraction; every
expression keeps the operation order of the numba kernel this replaced, and gives its bits).

Tables (float rows; the packers below build the static ones, the column indices are the ``_D_``,
``_R_`` and ``_O_`` constants, the same as the C++ enums of ``src/contact_law.hpp``):

* defects ``(n_defects, 9)``: tilt flag (1 for a tilted patch, 0 for a depression or bump), centre
  ``x, y`` [m], ``cos, sin`` of the direction, half length, half width, flank [m], amplitude [m]
  (signed height of a depression or bump) or slope [m/m] (a tilt);
* regions ``(n_regions, 5)``: ``x_min, x_max, y_min, y_max`` [m], stiffness [N/m];
* obstacles ``(n_obstacles, 13)``: present flag, centre ``x, y`` [m] and its rate [m/s] at ``t``
  (the per-step columns, filled by the caller), ``cos, sin`` of the yaw, half sizes [m], height [m],
  stiffness [N/m], damping [N s/m], footprint bounding radius [m].

A defect's height is :math:`h = A\, s_L(u)\, s_W(w)` (depression, bump) or
:math:`h = g\, u\, s_L(u)\, s_W(w)` (tilt), with the raised-cosine windows
:math:`s = \tfrac12 (1 + \cos\phi)`, :math:`\phi = \operatorname{clip}(\pi (|x| - (L/2 - f)) / f,
0, \pi)` and ``(u, w)`` the point's coordinates along and across the defect's direction, measured
from its centre (:class:`~wbc.sim.surface.DefectSpec`); defects add up.

Functions (compiled; their docstrings give the arguments and units):

* :func:`contact_step`: the forces on the tool's face and side points and their wrench;
* :func:`defects_height_and_gradient`: the defect height and its gradient at points;
* :func:`regions_stiffness`: the stiffness at points;
* the sheet's deflection, :func:`wbc.sim.sheet.sheet_deflection`, runs inside
  :func:`contact_step`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from wbc._core import contact_step, defects_height_and_gradient, regions_stiffness

__all__ = [
    "contact_step",
    "defects_height_and_gradient",
    "pack_defects",
    "pack_obstacles",
    "pack_regions",
    "regions_stiffness",
]

# defect table columns
_D_TILT, _D_CX, _D_CY, _D_COS, _D_SIN, _D_HALF_L, _D_HALF_W, _D_FLANK, _D_AMP = range(9)
# region table columns
_R_X0, _R_X1, _R_Y0, _R_Y1, _R_K = range(5)
# obstacle table columns: the per-step ones first
_O_ON, _O_CX, _O_CY, _O_VX, _O_VY = range(5)
_O_COS, _O_SIN, _O_HALF_U, _O_HALF_W, _O_HEIGHT, _O_K, _O_D, _O_RADIUS = range(5, 13)
OBSTACLE_COLUMNS = 13
"""Columns of the obstacle table."""


# --------------------------------------------------------------------------------------------------
# Static tables (plain Python, once per model)
# --------------------------------------------------------------------------------------------------


def pack_defects(defects: Sequence[Any]) -> np.ndarray:
    """The defect table ``(n, 9)`` of :class:`~wbc.sim.surface.DefectSpec` objects (see above)."""
    table = np.zeros((len(defects), 9))
    for i, df in enumerate(defects):
        tilt = df.kind == "tilt"
        table[i] = (
            1.0 if tilt else 0.0,
            df.center[0],
            df.center[1],
            math.cos(df.direction),
            math.sin(df.direction),
            0.5 * df.length,
            0.5 * df.width,
            df.flank,
            df.slope if tilt else df.amplitude,
        )
    table.setflags(write=False)
    return table


def pack_regions(regions: Sequence[Any]) -> np.ndarray:
    """The region table ``(n, 5)`` of :class:`~wbc.sim.surface.StiffnessRegionSpec` objects."""
    rows = [(*r.x_range, *r.y_range, r.stiffness) for r in regions]
    table = np.array(rows, dtype=float).reshape(-1, 5)
    table.setflags(write=False)
    return table


def pack_obstacles(obstacles: Sequence[Any]) -> np.ndarray:
    """The obstacle table ``(n, 13)`` of :class:`~wbc.sim.obstacle.Obstacle` objects.

    The static columns are filled; the per-step ones hold the values at ``t = 0`` (a fresh,
    writable array: the caller updates the rows of scheduled or timed obstacles every step).
    """
    table = np.zeros((len(obstacles), OBSTACLE_COLUMNS))
    for j, obs in enumerate(obstacles):
        table[j, _O_ON] = 1.0 if obs.active(0.0) else 0.0
        table[j, _O_CX : _O_VY + 1] = (*obs.center_xy(0.0), *obs.center_rate(0.0))
        table[j, _O_COS:] = (
            obs.cos_yaw,
            obs.sin_yaw,
            *obs.half_size,
            obs.height,
            obs.stiffness,
            obs.damping,
            obs.bounding_radius,
        )
    return table
