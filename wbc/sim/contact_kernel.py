r"""The compiled per-point contact law: one numba kernel per plant step, writing into given buffers.

This module is the implementation of the penalty contact of :mod:`wbc.sim.contact` (its module
docstring states the law, the frames and the sign conventions); :class:`~wbc.sim.contact.
ContactModel` keeps only what is per-step cheap and schedule-driven (the surface pose and twist, the
base stiffness, the obstacles' centres and presence at ``t``) and calls :func:`contact_step` once.
The surface's defect heights and stiffness regions are evaluated here too, for the contact and for
:meth:`~wbc.sim.surface.Surface.height_and_gradient` / :meth:`~wbc.sim.surface.Surface.
stiffness_at_points`: one implementation of each law, no second copy.

Importing this module imports numba (hundreds of milliseconds); the modules that use it import it
inside the functions that need it, so ``import wbc.cli`` does not. Compiled code is cached
(``cache=True``: ``__pycache__`` next to this file, or numba's user cache directory when that is not
writable). The first contact run after an install (or after this file changed) compiles the law,
seconds to a minute: importing the module then says so on stderr, once per process
(:func:`announce_compile`). No ``fastmath`` and no ``parallel``: the same inputs give the same
bits.

Tables (float rows; the packers below build the static ones, the column indices are the ``_D_``,
``_R_`` and ``_O_`` constants):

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
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from wbc.sim.sheet import sheet_deflection

_sheet_deflection = njit(cache=True)(sheet_deflection)
"""The sheet's deflection (:func:`wbc.sim.sheet.sheet_deflection`), compiled for the kernel."""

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


# --------------------------------------------------------------------------------------------------
# Surface shape and stiffness at one point
# --------------------------------------------------------------------------------------------------


@njit(cache=True)
def _window(x: float, half: float, flank: float) -> tuple[float, float]:
    """Raised-cosine window ``s(x)`` [-] and its derivative ``s'(x)`` [1/m]."""
    scale = math.pi / flank
    phi = min(max((abs(x) - (half - flank)) * scale, 0.0), math.pi)
    return 0.5 * (1.0 + math.cos(phi)), -0.5 * scale * math.copysign(math.sin(phi), x)


@njit(cache=True)
def _height_and_gradient(x: float, y: float, defects: np.ndarray) -> tuple[float, float, float]:
    """Defect height ``h`` [m] and gradient ``(dh/dx, dh/dy)`` [-] at ``(x, y)`` (surface frame)."""
    h = 0.0
    gx = 0.0
    gy = 0.0
    for d in range(defects.shape[0]):
        row = defects[d]
        c = row[_D_COS]
        s = row[_D_SIN]
        dx = x - row[_D_CX]
        dy = y - row[_D_CY]
        u = dx * c + dy * s  # along the direction [m]
        w = dy * c - dx * s  # across it [m]
        s_u, ds_u = _window(u, row[_D_HALF_L], row[_D_FLANK])
        s_w, ds_w = _window(w, row[_D_HALF_W], row[_D_FLANK])
        a = row[_D_AMP]
        if row[_D_TILT] != 0.0:  # g u s(u) s(w)
            h += a * u * s_u * s_w
            gu = a * (s_u + u * ds_u) * s_w
            gw = a * u * s_u * ds_w
        else:  # A s(u) s(w)
            h += a * s_u * s_w
            gu = a * ds_u * s_w
            gw = a * s_u * ds_w
        gx += c * gu - s * gw  # (u, w) gradient back into the surface axes
        gy += s * gu + c * gw
    return h, gx, gy


@njit(cache=True)
def _stiffness(x: float, y: float, k_base: float, regions: np.ndarray) -> float:
    """Stiffness [N/m] at ``(x, y)``: the last region holding the point, else ``k_base``."""
    k = k_base
    for r in range(regions.shape[0]):
        row = regions[r]
        if row[_R_X0] <= x < row[_R_X1] and row[_R_Y0] <= y < row[_R_Y1]:
            k = row[_R_K]
    return k


@njit(cache=True)
def defects_height_and_gradient(
    xy: np.ndarray, defects: np.ndarray, h: np.ndarray, grad: np.ndarray
) -> None:
    """Fill ``h`` (N,) [m] and ``grad`` (N, 2) [-] at the points ``xy`` (N, 2) [m]."""
    for i in range(xy.shape[0]):
        h[i], grad[i, 0], grad[i, 1] = _height_and_gradient(xy[i, 0], xy[i, 1], defects)


@njit(cache=True)
def regions_stiffness(xy: np.ndarray, k_base: float, regions: np.ndarray, k: np.ndarray) -> None:
    """Fill ``k`` (N,) [N/m] with the stiffness at the points ``xy`` (N, 2) [m]."""
    for i in range(xy.shape[0]):
        k[i] = _stiffness(xy[i, 0], xy[i, 1], k_base, regions)


# --------------------------------------------------------------------------------------------------
# The contact step
# --------------------------------------------------------------------------------------------------


@njit(cache=True)
def contact_step(
    R_tw: np.ndarray,
    p_tw: np.ndarray,
    v_tw: np.ndarray,
    w_tw: np.ndarray,
    R_sw: np.ndarray,
    p_sw: np.ndarray,
    v_sw: np.ndarray,
    w_sw: np.ndarray,
    points: np.ndarray,
    weights: np.ndarray,
    n_face: int,
    ball_center: np.ndarray,
    ball_radius: float,
    k_base: float,
    k_sheet: float,
    damping: float,
    mu: float,
    v_eps: float,
    defects: np.ndarray,
    regions: np.ndarray,
    obstacles: np.ndarray,
    side_reach: float,
    X: np.ndarray,
    F: np.ndarray,
    pen: np.ndarray,
    coef: np.ndarray,
    wrench_tool: np.ndarray,
    wrench_world: np.ndarray,
    touched: np.ndarray,
) -> tuple[float, float, int]:
    r"""Contact forces on the tool's ``N`` face and ``M`` side points, and their wrench.

    Args:
        R_tw: Tool orientation in world (3, 3).
        p_tw: Tool origin in world (3,) [m].
        v_tw: Linear velocity of the tool origin, world (3,) [m/s].
        w_tw: Angular velocity of the tool, world axes (3,) [rad/s].
        R_sw: Surface orientation in world (3, 3).
        p_sw: Surface origin in world (3,) [m].
        v_sw: Linear velocity of the surface origin, world (3,) [m/s].
        w_sw: Angular velocity of the surface, world axes (3,) [rad/s].
        points: Tool points ``(N + M, 3)`` in the tool frame, face rows first [m].
        weights: Their weights ``(N + M,)`` [-].
        n_face: ``N``.
        ball_center: Ball centre in the tool frame (3,) [m] (ball tool).
        ball_radius: Ball radius [m]; > 0 makes face point 0 the ball's lowest point along the
            surface normal, 0 keeps ``points[0]`` (flat tool).
        k_base: Surface stiffness outside the regions at this step [N/m]; on a sheet, the local
            layer's ``k_l``.
        k_sheet: The sheet's spring ``K_s`` [N/m] (:mod:`wbc.sim.sheet`); 0: no sheet.
        damping: Surface damping ``D_e`` [N s/m].
        mu: Coulomb friction coefficient [-].
        v_eps: Friction regularisation velocity [m/s].
        defects: Defect table (see the module docstring).
        regions: Stiffness region table.
        obstacles: Obstacle table, its per-step columns at this step.
        side_reach: Largest distance of a side point from the tool origin [m].
        X: Output ``(N + M, 6)``: the points ``[x, y, z, xdot, ydot, zdot]`` in the surface frame,
            the velocity relative to the surface material [m], [m/s].
        F: Output ``(N + M, 3)``: force on the tool at each point, surface axes [N].
        pen: Output ``(N,)``: signed penetration of the face points [m] (on a sheet, below the
            deflected sheet).
        coef: Output ``(N,)``: friction coefficient ``-mu f_n / sqrt(|v_t|^2 + v_eps^2)``
            [N s/m] (the friction force is ``coef * v_t``).
        wrench_tool: Output (6,): ``[F; tau]`` about the tool origin, tool axes [N], [N m].
        wrench_world: Output (6,): the same in world axes.
        touched: Output ``(n_obstacles,)``: whether each obstacle pushes a side point.

    Returns:
        ``(elastic energy [J], total normal force [N], number of obstacles touched)``.
    """
    n_all = points.shape[0]

    # ---- tool state in the surface frame: origin o, relative velocity a and angular rate wr,
    # rotation tool -> surface R_ts (R_ws = R_sw^T; the surface point under the tool origin moves
    # with v_sw + w_sw x dp)
    dp = p_tw - p_sw
    vr = v_tw - v_sw
    vr[0] -= w_sw[1] * dp[2] - w_sw[2] * dp[1]
    vr[1] -= w_sw[2] * dp[0] - w_sw[0] * dp[2]
    vr[2] -= w_sw[0] * dp[1] - w_sw[1] * dp[0]
    wd = w_tw - w_sw
    o = np.empty(3)
    a = np.empty(3)
    wr = np.empty(3)
    R_ts = np.empty((3, 3))
    for i in range(3):
        o[i] = R_sw[0, i] * dp[0] + R_sw[1, i] * dp[1] + R_sw[2, i] * dp[2]
        a[i] = R_sw[0, i] * vr[0] + R_sw[1, i] * vr[1] + R_sw[2, i] * vr[2]
        wr[i] = R_sw[0, i] * wd[0] + R_sw[1, i] * wd[1] + R_sw[2, i] * wd[2]
        for j in range(3):
            R_ts[i, j] = R_sw[0, i] * R_tw[0, j] + R_sw[1, i] * R_tw[1, j] + R_sw[2, i] * R_tw[2, j]

    # ---- the points: x = o + R_ts P, xdot = a + wr x (R_ts P); the face's penetrations
    P = np.empty((n_all, 3))
    grad = np.empty((n_face, 2))
    for i in range(n_all):
        if i == 0 and ball_radius > 0.0:  # the ball's lowest point along the surface normal
            for k in range(3):
                P[0, k] = ball_center[k] - ball_radius * R_ts[2, k]
        else:
            P[i, 0], P[i, 1], P[i, 2] = points[i, 0], points[i, 1], points[i, 2]
        q0 = R_ts[0, 0] * P[i, 0] + R_ts[0, 1] * P[i, 1] + R_ts[0, 2] * P[i, 2]  # R_ts P
        q1 = R_ts[1, 0] * P[i, 0] + R_ts[1, 1] * P[i, 1] + R_ts[1, 2] * P[i, 2]
        q2 = R_ts[2, 0] * P[i, 0] + R_ts[2, 1] * P[i, 1] + R_ts[2, 2] * P[i, 2]
        X[i, 0] = o[0] + q0
        X[i, 1] = o[1] + q1
        X[i, 2] = o[2] + q2
        X[i, 3] = a[0] + (wr[1] * q2 - wr[2] * q1)
        X[i, 4] = a[1] + (wr[2] * q0 - wr[0] * q2)
        X[i, 5] = a[2] + (wr[0] * q1 - wr[1] * q0)
        F[i, 0] = F[i, 1] = F[i, 2] = 0.0
        if i < n_face:
            if defects.shape[0] > 0:
                h, grad[i, 0], grad[i, 1] = _height_and_gradient(X[i, 0], X[i, 1], defects)
            else:
                h, grad[i, 0], grad[i, 1] = 0.0, 0.0, 0.0
            pen[i] = h - X[i, 2]  # the penetration delta_i [m]
    energy = 0.0
    if k_sheet > 0.0:  # on a sheet: the layer's penetration, below the deflected sheet
        s_sheet = _sheet_deflection(pen, weights[:n_face], k_base, k_sheet)
        for i in range(n_face):
            pen[i] -= s_sheet
        energy += k_sheet * s_sheet * s_sheet  # times 1/2 below

    # ---- face points: normal force along (-h_x, -h_y, 1), regularised Coulomb friction;
    # S = sum P F^T
    S = np.zeros((3, 3))
    f_sum = np.zeros(3)
    force_normal = 0.0
    for i in range(n_face):
        x, y = X[i, 0], X[i, 1]
        xd, yd, zd = X[i, 3], X[i, 4], X[i, 5]
        gx, gy = grad[i, 0], grad[i, 1]
        delta = pen[i]
        kw = _stiffness(x, y, k_base, regions) * weights[i]
        k_pen = kw * max(delta, 0.0)
        energy += k_pen * max(delta, 0.0)  # times 1/2 below
        fn = 0.0
        if delta > 0.0:  # damping with delta_dot = grad h . xdot_xy - zdot, never pulling
            fn = max(damping * weights[i] * ((gx * xd + gy * yd) - zd) + k_pen, 0.0)
        force_normal += fn
        c = fn * -mu / math.sqrt(xd * xd + yd * yd + v_eps * v_eps)
        coef[i] = c
        F[i, 0] = c * xd - fn * gx
        F[i, 1] = c * yd - fn * gy
        F[i, 2] = fn
        for k in range(3):
            for j in range(3):
                S[k, j] += P[i, k] * F[i, j]
    energy *= 0.5

    # ---- obstacles: side points inside a box (below its top) pushed out of its nearest side face
    n_touched = 0
    ox, oy, oz = o[0], o[1], o[2]
    for j in range(obstacles.shape[0]):
        ob = obstacles[j]
        touched[j] = False
        if ob[_O_ON] == 0.0 or oz - side_reach >= ob[_O_HEIGHT]:
            continue
        cx, cy, c, s = ob[_O_CX], ob[_O_CY], ob[_O_COS], ob[_O_SIN]
        if math.hypot(ox - cx, oy - cy) >= ob[_O_RADIUS] + side_reach:
            continue  # no side point can reach the box
        e_obs = 0.0  # elastic energy: depth e_i behind the nearest face, times k_o w_i
        for i in range(n_face, n_all):
            e = _box_depth(X[i], cx, cy, c, s, ob[_O_HALF_U], ob[_O_HALF_W], ob[_O_HEIGHT])
            e_obs += e * (ob[_O_K] * weights[i]) * e
        if e_obs == 0.0:
            continue
        touched[j] = True
        n_touched += 1
        energy += 0.5 * e_obs
        for i in range(n_face, n_all):
            xi = X[i]
            e = _box_depth(xi, cx, cy, c, s, ob[_O_HALF_U], ob[_O_HALF_W], ob[_O_HEIGHT])
            if e <= 0.0:
                continue
            # outward normal of the nearest face, box axes (+-1, 0) or (0, +-1); (0, 0) on a
            # diagonal, where two faces are equally near
            dx = xi[0] - cx
            dy = xi[1] - cy
            u = dx * c + dy * s
            w = dy * c - dx * s
            d_u = ob[_O_HALF_U] - abs(u)
            d_w = ob[_O_HALF_W] - abs(w)
            n_u = math.copysign(1.0 if d_u < d_w else 0.0, u)
            n_w = math.copysign(1.0 if d_w < d_u else 0.0, w)
            nx = c * n_u - s * n_w  # surface axes
            ny = s * n_u + c * n_w
            e_rate = -(nx * (xi[3] - ob[_O_VX]) + ny * (xi[4] - ob[_O_VY]))
            f = max(e * (ob[_O_K] * weights[i]) + e_rate * (ob[_O_D] * weights[i]), 0.0)
            F[i, 0] += nx * f
            F[i, 1] += ny * f
    for i in range(n_face, n_all):  # the side points' share of S (their forces are in-plane)
        for k in range(3):
            S[k, 0] += P[i, k] * F[i, 0]
            S[k, 1] += P[i, k] * F[i, 1]

    # ---- wrench about the tool origin: forces into tool axes (R_ts^T), tau = sum P x F_tool
    for i in range(n_all):
        for k in range(3):
            f_sum[k] += F[i, k]
    T = np.empty((3, 3))  # S R_ts: sum P F_tool^T
    for k in range(3):
        for j in range(3):
            T[k, j] = S[k, 0] * R_ts[0, j] + S[k, 1] * R_ts[1, j] + S[k, 2] * R_ts[2, j]
        wrench_tool[k] = f_sum[0] * R_ts[0, k] + f_sum[1] * R_ts[1, k] + f_sum[2] * R_ts[2, k]
    wrench_tool[3] = T[1, 2] - T[2, 1]
    wrench_tool[4] = T[2, 0] - T[0, 2]
    wrench_tool[5] = T[0, 1] - T[1, 0]
    for k in range(3):
        for b in (0, 3):
            wrench_world[b + k] = (
                R_tw[k, 0] * wrench_tool[b]
                + R_tw[k, 1] * wrench_tool[b + 1]
                + R_tw[k, 2] * wrench_tool[b + 2]
            )
    return energy, force_normal, n_touched


@njit(cache=True)
def _box_depth(
    xi: np.ndarray, cx: float, cy: float, c: float, s: float, hu: float, hw: float, height: float
) -> float:
    """Depth [m] of a point ``[x, y, z, ...]`` behind a box's nearest side face (0 if outside)."""
    if not xi[2] < height:
        return 0.0
    dx = xi[0] - cx
    dy = xi[1] - cy
    e = min(hu - abs(dx * c + dy * s), hw - abs(dy * c - dx * s))
    return e if e > 0.0 else 0.0


# --------------------------------------------------------------------------------------------------
# The first compile says so
# --------------------------------------------------------------------------------------------------

COMPILE_NOTE = "wbc: compiling the contact law once (up to a minute; cached afterwards)..."
"""The line on stderr before the first compile of :func:`contact_step`."""


def kernel_cached() -> bool | None:
    """Whether numba's cache holds :func:`contact_step` compiled from this very source.

    Reads the cache's index (a small file, no compilation): numba keeps an index per function
    with the source file's stamp, and an index of another stamp or numba version counts as
    none, as numba itself treats it.

    Returns:
        True or False; None when it cannot tell (caching off, the JIT disabled, or numba's cache
        laid out otherwise than in the numba this was written for).
    """
    try:
        index = contact_step._cache._cache_file._load_index()
    except Exception:  # not a caching dispatcher, or numba's internals moved: cannot tell
        return None
    return bool(index)


def announce_compile(stream=None) -> bool:
    """Print :data:`COMPILE_NOTE` to ``stream`` (stderr) when the kernel is not cached yet.

    Called once, when this module is imported: by the contact model right before its first
    step (:meth:`wbc.sim.contact.ContactModel._load_kernel`), so the line comes just before the
    compile. A study's workers each say it once.

    Returns:
        Whether the line was printed.
    """
    if kernel_cached() is not False:
        return False
    print(COMPILE_NOTE, file=sys.stderr if stream is None else stream, flush=True)
    return True


announce_compile()
