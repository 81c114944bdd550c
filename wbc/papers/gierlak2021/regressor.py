r"""Regressor of the compensated term ``f = A E v' + H E v + B`` of Gierlak (2021), (15), (21)-(27).

The task space is ``c = (x_D, y_D, z_D)`` of (A14): two tangential directions ``tau1 = x``,
``tau2 = y`` and one normal direction ``n = z`` (m = 3, r = 1), so ``E = diag(1, 1, P_e)`` (4) with
the environment compliance ``P_e = 1 / K_e`` [m/N]. With ``A, H, B`` from (A1) and (A4)-(A10),
``f`` is linear in the products of the unknowns ``p1..p13`` and ``P_e``:

.. math::

    f_\tau = D_\tau f = Y_\tau(q, \dot q, v, \dot v)\, p_\tau \in R^2, \qquad
    f_n = D_n f = Y_n(q, \dot q, v, \dot v)\, p_n \in R^1,

- ``Y_tau`` is 2 x 19: row 0 is the x direction (``tau1``), row 1 the y direction (``tau2``);
  columns follow ``p_tau`` of (A28), :data:`TAU_PARAMETER_NAMES`.
- ``Y_n`` is 1 x 13: the single row is the z direction (normal); columns follow ``p_n`` of (A29),
  :data:`N_PARAMETER_NAMES`. With r = 1 there is one block ``Y_n1 = Y_n`` in (24).

Neither regressor depends on ``P_e`` or on ``p``: the compliance is part of the unknown parameters
(entries ``p_i P_e``), which is what lets (38)-(39) adapt without knowing ``K_e``.

Why 19 and 13 (checked by the tests): f has at most 20 distinct coefficients (``p1..p7``,
``p1 P_e..p7 P_e``, ``p8..p13``). ``p5`` only enters ``M11`` and the first row of ``J^-1`` has
no z entry (``q1`` does not move D vertically), so ``p5 P_e`` never appears: 19 for ``f_tau``.
The z row of ``J^-T`` has no ``q1`` entry, so ``f_n`` only sees rows 2-3 of the joint-space
model: no ``p5``, ``p8``, ``p11``, and ``p1, p3, p4`` only through ``C21, C31`` (which multiply
``qd1``), never with ``P_e``: 13 for ``f_n``.

Inputs are in paper coordinates (q3 absolute, see :mod:`wbc.papers.gierlak2021.model`); ``v`` is the
auxiliary variable of (14), ``[m/s, m/s, N/s]``, and ``v'`` its derivative
``[m/s^2, m/s^2, N/s^2]``; f is in [N].

The symbolic model (CasADi SX) is built and compiled once, on first use.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from wbc.papers.gierlak2021.model import TABLE_A1, GierlakParameters, task_space_dynamics

if TYPE_CHECKING:  # casadi (0.15 s to import) is loaded when the regressor is first built
    import casadi as ca

TAU_PARAMETER_NAMES = (
    "p1",
    "p1*Pe",
    "p2",
    "p2*Pe",
    "p3",
    "p3*Pe",
    "p4",
    "p4*Pe",
    "p5",
    "p6",
    "p6*Pe",
    "p7",
    "p7*Pe",
    "p8",
    "p9",
    "p10",
    "p11",
    "p12",
    "p13",
)
"""Entries of ``p_tau`` (A28), in order; ``Pe`` is the compliance [m/N]."""

N_PARAMETER_NAMES = (
    "p1",
    "p2",
    "p2*Pe",
    "p3",
    "p4",
    "p6",
    "p6*Pe",
    "p7",
    "p7*Pe",
    "p9",
    "p10",
    "p12",
    "p13",
)
"""Entries of ``p_n`` (A29), in order."""


def _parameter_values(names: tuple[str, ...], params: GierlakParameters) -> np.ndarray:
    base = params.base_parameters
    values = []
    for name in names:
        index, _, pe = name.partition("*")
        value = base[int(index[1:]) - 1]
        values.append(value * params.compliance if pe else value)
    return np.array(values)


def parameters_tau(params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """The true ``p_tau`` of (A28) for a parameter set (units of each ``p_i``, times [m/N]).

    Args:
        params: base parameters and ``K_e`` (``P_e = 1 / K_e``).

    Returns:
        Vector of 19 entries, ordered as :data:`TAU_PARAMETER_NAMES`.
    """
    return _parameter_values(TAU_PARAMETER_NAMES, params)


def parameters_n(params: GierlakParameters = TABLE_A1) -> np.ndarray:
    """The true ``p_n`` of (A29) for a parameter set.

    Args:
        params: base parameters and ``K_e``.

    Returns:
        Vector of 13 entries, ordered as :data:`N_PARAMETER_NAMES`.
    """
    return _parameter_values(N_PARAMETER_NAMES, params)


class SymbolicRegressor(NamedTuple):
    """The CasADi SX graph behind the regressors (for inspection and tests).

    Attributes:
        q, qd, v, vd: the state inputs (3 each), paper coordinates.
        geometry: ``(l1, l2, l3, g)`` [m, m, m, m/s^2].
        smoothing: Coulomb smoothing velocity ``v_s`` [rad/s]: ``tanh(qd / v_s)`` replaces
            ``sign(qd)`` in (A9) when > 0.
        p: the base parameters ``p1..p13``.
        compliance: ``P_e`` [m/N].
        f: ``A E v' + H E v + B`` (3) [N], a function of all of the above.
        y_plain: coefficients of ``p1..p13`` in f (3 x 13), i.e. ``df/dp`` at ``P_e = 0``.
        y_compliance: coefficients of ``p1 P_e..p13 P_e`` in f (3 x 13), ``d2f/(dp dP_e)``.
        y_tau: the regressor of (23) (2 x 19).
        y_n: the regressor of (24) (1 x 13).
    """

    q: ca.SX
    qd: ca.SX
    v: ca.SX
    vd: ca.SX
    geometry: ca.SX
    smoothing: ca.SX
    p: ca.SX
    compliance: ca.SX
    f: ca.SX
    y_plain: ca.SX
    y_compliance: ca.SX
    y_tau: ca.SX
    y_n: ca.SX


def _columns(names: tuple[str, ...], y_plain: ca.SX, y_compliance: ca.SX) -> ca.SX:
    import casadi as ca

    columns = []
    for name in names:
        index, _, pe = name.partition("*")
        source = y_compliance if pe else y_plain
        columns.append(source[:, int(index[1:]) - 1])
    return ca.horzcat(*columns)


def build_symbolic_regressor() -> SymbolicRegressor:
    """Build f of (15) symbolically from (A1)-(A10) and differentiate it w.r.t. the parameters.

    ``f`` is affine in ``P_e`` and linear in ``p``, so ``df/dp = Y_plain + P_e Y_compliance`` with
    neither factor depending on ``p`` or ``P_e``; the columns of ``p_tau`` and ``p_n`` are picked
    from these two.

    Returns:
        The graph; compile it with :class:`casadi.Function` (see :func:`regressors`).
    """
    import casadi as ca

    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    v, vd = ca.SX.sym("v", 3), ca.SX.sym("vd", 3)
    geometry = ca.SX.sym("geometry", 4)
    smoothing = ca.SX.sym("smoothing")
    p = ca.SX.sym("p", 13)
    pe = ca.SX.sym("P_e")
    l1, l2, l3, g = (geometry[i] for i in range(4))
    q1, q2, q3 = q[0], q[1], q[2]

    # Joint space, (A4)-(A10); p[k] is p_{k+1}.
    m11 = (
        2 * p[0] * l1 * ca.cos(q2)
        + 2 * p[1] * (l1 + l2 * ca.cos(q2)) * ca.cos(q3)
        + 0.5 * p[2] * ca.cos(2 * q2)
        + 0.5 * p[3] * ca.cos(2 * q3)
        + p[4]
    )
    m23 = p[1] * l2 * ca.cos(q3 - q2)
    M = ca.blockcat([[m11, 0, 0], [0, p[5], m23], [0, m23, p[6]]])
    b = p[0] * l1 * ca.sin(q2) + p[1] * l2 * ca.sin(q2) * ca.cos(q3) + 0.5 * p[2] * ca.sin(2 * q2)
    c = p[1] * (l1 + l2 * ca.cos(q2)) * ca.sin(q3) + 0.5 * p[3] * ca.sin(2 * q3)
    k = p[1] * l2 * ca.sin(q3 - q2)
    C = ca.blockcat(
        [
            [-b * qd[1] - c * qd[2], -b * qd[0], -c * qd[0]],
            [b * qd[0], 0, -k * qd[2]],
            [c * qd[0], k * qd[1], 0],
        ]
    )
    switch = ca.if_else(
        smoothing > 0, ca.tanh(qd / ca.fmax(smoothing, 1e-300)), ca.sign(qd)
    )  # Remark 1: a smooth signum for practical use
    F = ca.vertcat(*(p[7 + i] * qd[i] + p[10 + i] * switch[i] for i in range(3)))  # (A9)
    G = ca.vertcat(0, p[0] * g * ca.cos(q2), p[1] * g * ca.cos(q3))

    # Point D, (A2)-(A3), and the task-space matrices of (A1).
    reach = l1 + l2 * ca.cos(q2) + l3 * ca.cos(q3)
    c_tip = ca.vertcat(
        reach * ca.cos(q1), reach * ca.sin(q1), l2 * ca.sin(q2) + l3 * ca.sin(q3)
    )  # z up to the constant d1 - d5, which J does not see
    J = ca.jacobian(c_tip, q)
    J_dot = ca.reshape(ca.jtimes(ca.vec(J), q, qd), 3, 3)
    J_inv = ca.inv(J)
    A = J_inv.T @ M @ J_inv
    H = J_inv.T @ C @ J_inv - A @ J_dot @ J_inv
    B = J_inv.T @ (F + G)
    E = ca.diag(ca.vertcat(1, 1, pe))
    f = A @ E @ vd + H @ E @ v + B

    df_dp = ca.jacobian(f, p)
    y_plain = ca.substitute(df_dp, pe, 0)
    y_compliance = ca.reshape(ca.jacobian(ca.vec(df_dp), pe), 3, 13)
    y_tau = _columns(TAU_PARAMETER_NAMES, y_plain, y_compliance)[0:2, :]
    y_n = _columns(N_PARAMETER_NAMES, y_plain, y_compliance)[2, :]
    return SymbolicRegressor(
        q, qd, v, vd, geometry, smoothing, p, pe, f, y_plain, y_compliance, y_tau, y_n
    )


@functools.cache
def _regressor_function() -> ca.Function:
    """The compiled ``(q, qd, v, vd, geometry, smoothing) -> (Y_tau, Y_n)``, built on first use.

    The outputs are dense (structural zeros stored), so that :class:`RegressorEvaluator` can read
    them as plain column-major arrays.
    """
    import casadi as ca

    s = build_symbolic_regressor()
    return ca.Function(
        "gierlak2021_regressor",
        [s.q, s.qd, s.v, s.vd, s.geometry, s.smoothing],
        [ca.densify(s.y_tau), ca.densify(s.y_n)],
        ["q", "qd", "v", "vd", "geometry", "smoothing"],
        ["y_tau", "y_n"],
    )


def _geometry(params: GierlakParameters) -> np.ndarray:
    return np.array([params.l1, params.l2, params.l3, params.gravity])


class RegressorEvaluator:
    """Evaluates both regressors with little overhead (CasADi's buffer interface).

    Converting numpy arrays to CasADi matrices costs tens of microseconds per argument; the
    evaluator instead keeps input and output arrays that CasADi reads and writes in place, which
    matters at a 1 kHz control rate.

    Args:
        params: known geometry ``l1, l2, l3`` [m] and gravity [m/s^2].
        smoothing: Coulomb smoothing velocity [rad/s] (0: ``sign``).
    """

    def __init__(self, params: GierlakParameters = TABLE_A1, smoothing: float = 0.0):
        self._buffer, self._trigger = _regressor_function().buffer()
        self._args = [np.zeros(3) for _ in range(4)]
        self._args += [_geometry(params), np.array([float(smoothing)])]
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(arg))  # type: ignore[call-arg, arg-type]  # casadi stubs lack the 2-argument form
        self._y_tau = np.zeros(2 * len(TAU_PARAMETER_NAMES))
        self._y_n = np.zeros(len(N_PARAMETER_NAMES))
        # casadi's stubs lack the 2-argument form of set_res (a buffer over the whole array)
        self._buffer.set_res(0, memoryview(self._y_tau))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(1, memoryview(self._y_n))  # type: ignore[call-arg, arg-type]

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, v: np.ndarray, vd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(Y_tau (2, 19), Y_n (1, 13))`` at one state; arguments as :func:`regressors`."""
        for arg, value in zip(self._args, (q, qd, v, vd), strict=False):
            arg[:] = value
        self._trigger()
        y_tau = self._y_tau.reshape(len(TAU_PARAMETER_NAMES), 2).T.copy()  # column-major
        return y_tau, self._y_n.reshape(1, -1).copy()


@functools.lru_cache(maxsize=8)
def _evaluator(params: GierlakParameters, smoothing: float) -> RegressorEvaluator:
    return RegressorEvaluator(params, smoothing)


def regressors(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Both regressors of (23)-(24) in one evaluation.

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        v: auxiliary variable (14) [m/s, m/s, N/s].
        vd: its time derivative [m/s^2, m/s^2, N/s^2].
        params: only the known geometry ``l1, l2, l3`` [m] and gravity [m/s^2] are used.
        smoothing: Coulomb smoothing velocity [rad/s]; 0 keeps the paper's ``sign(qd)``.

    Returns:
        ``(Y_tau, Y_n)``, 2 x 19 and 1 x 13, such that ``Y_tau p_tau`` and ``Y_n p_n`` are [N].
    """
    return _evaluator(params, float(smoothing))(q, qd, v, vd)


def regressor_tau(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> np.ndarray:
    """``Y_tau`` of (23), 2 x 19: rows x and y of the base frame, columns ``p_tau`` (A28).

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        v: auxiliary variable (14) [m/s, m/s, N/s].
        vd: its time derivative [m/s^2, m/s^2, N/s^2].
        params: known geometry and gravity.
        smoothing: Coulomb smoothing velocity [rad/s] (0: ``sign``).

    Returns:
        The regressor; ``Y_tau @ parameters_tau(params) == f_tau(...)`` [N].
    """
    return regressors(q, qd, v, vd, params, smoothing)[0]


def regressor_n(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> np.ndarray:
    """``Y_n`` of (24), 1 x 13: the z (normal) row, columns ``p_n`` (A29).

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        v: auxiliary variable (14) [m/s, m/s, N/s].
        vd: its time derivative [m/s^2, m/s^2, N/s^2].
        params: known geometry and gravity.
        smoothing: Coulomb smoothing velocity [rad/s] (0: ``sign``).

    Returns:
        The regressor; ``Y_n @ parameters_n(params) == f_n(...)`` [N].
    """
    return regressors(q, qd, v, vd, params, smoothing)[1]


def compensation_term(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> np.ndarray:
    """``f = A E v' + H E v + B`` of (15) from the numeric model (A1)-(A10).

    Args:
        q: paper coordinates [rad].
        qd: paper joint velocities [rad/s].
        v: auxiliary variable (14) [m/s, m/s, N/s].
        vd: its time derivative [m/s^2, m/s^2, N/s^2].
        params: robot parameters and ``K_e`` (``E = diag(1, 1, 1 / K_e)``).
        smoothing: Coulomb smoothing velocity [rad/s] (0: ``sign``).

    Returns:
        f [N], rows x, y, z.
    """
    A, H, B = task_space_dynamics(q, qd, params, smoothing)
    E = np.diag([1.0, 1.0, params.compliance])
    return A @ E @ np.asarray(vd, dtype=float) + H @ E @ np.asarray(v, dtype=float) + B


def f_tau(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> np.ndarray:
    """Tangential part ``D_tau f`` of (22) [N], shape (2,); see :func:`compensation_term`."""
    return compensation_term(q, qd, v, vd, params, smoothing)[0:2]


def f_n(
    q: np.ndarray,
    qd: np.ndarray,
    v: np.ndarray,
    vd: np.ndarray,
    params: GierlakParameters = TABLE_A1,
    smoothing: float = 0.0,
) -> np.ndarray:
    """Normal part ``D_n f`` of (22) [N], shape (1,); see :func:`compensation_term`."""
    return compensation_term(q, qd, v, vd, params, smoothing)[2:3]
