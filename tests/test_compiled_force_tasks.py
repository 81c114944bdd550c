r"""The compiled rows of ``force_equality`` and ``force_limit`` against their laws.

``src/force_tasks.cpp`` computes, per tick, :math:`\sigma`, :math:`\phi = \sigma + K\dot\sigma`
(eq. 18-19, the rate a backward difference of the measured wrench) and the rows of Solanes
et al. 2018 (eq. 27-35) or of the ``qp`` barrier. Two checks:

- the law written here in NumPy, with its own memory, over seeded sequences of states and
  wrenches that reach every branch (axes beyond and within ``F_max``, a zero force, a wrench
  that does not change, gains and references changed in place between ticks as the updaters
  and the tuning panel do): the same operations, equal to round-off;
- the rows against finite differences of the error in an elastic contact: with the wrench
  :math:`F = F_0 + s K_s e(q)`, :math:`e` the tool's displacement from its pose at ``q`` in
  that tool frame, along :math:`q(t) = q \oplus (v t + \tfrac12 a t^2)`, the second derivative
  of :math:`\sigma` is :math:`\ddot\sigma = s K_s \partial\sigma/\partial F\,(J_n a + \dot J_n
  v)`; each row times :math:`a` is the part of :math:`K\ddot\sigma/(sK_s)` that :math:`a` makes
  (the ``qp`` row, written divided by :math:`K_{in} K_s`, with its drift term:
  :math:`\ddot\sigma / K_s`). Central differences with step ``H`` are exact to
  :math:`O(H^2)` and round-off :math:`\epsilon/H^2`: about ``1e-7`` of rows of order one.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_configurations

from wbc.control.formulation import build_formulation
from wbc.control.stack import StackSpec, build_stack
from wbc.control.tasks import TaskContext
from wbc.control.tasks.force_equality import WRENCH_AXES

DT = 0.02  # [s] control period
KS = 3000.0  # [N/m] (and [N m/rad]) stiffness of the elastic contact of the finite differences
H = 1e-4  # [s] step of the finite differences
FD_TOL = 1e-6  # of rows of order one: O(H^2) and eps / H^2 (module docstring)


def force_tasks(robot, mode="smc", **limit):
    """The stack's force_equality and force_limit (bound to the stack's buffers)."""
    ctx = TaskContext(robot, build_formulation("acceleration", robot.nv), DT, {})
    spec = StackSpec.model_validate(
        {
            "formulation": "acceleration",
            "levels": [
                {
                    "tasks": [
                        {"type": "force_equality", "targets": {"z": -15.0, "beta": 0.2}},
                        {"type": "force_limit", "mode": mode, **limit},
                    ]
                },
                {"tasks": [{"type": "posture"}]},
            ],
        }
    )
    stack = build_stack(spec, ctx, "<test>")
    return stack.tasks[0], stack.tasks[1]


class ReferenceLaw:
    """The sliding-mode memory of one task, and its rows, in NumPy (the modules' docstrings)."""

    def __init__(self, task):
        self.task = task
        self.rows = np.array([WRENCH_AXES[a] for a in task.params.axes])
        self.f_prev = None
        self.phi = np.zeros(len(self.rows))

    def sigma_and_rate(self, wrench):
        f = wrench[self.rows]
        rate = np.zeros_like(f) if self.f_prev is None else (f - self.f_prev) / DT
        self.f_prev = f.copy()
        if self.task.params.type == "force_equality":
            return f, f - self.task.reference, rate
        return f, np.abs(f) - self.task.params.f_max, np.sign(f) * rate

    def step(self, snap):
        """phi(k-1), phi(k), sigma and the rows (A over qdd, b or upper) after this tick."""
        p = self.task.params
        f, sigma, sigma_rate = self.sigma_and_rate(snap.wrench_in_tool)
        phi_prev, self.phi = self.phi, sigma + p.k * sigma_rate
        J = snap.jacobian_tool_local[self.rows]
        if p.type == "force_equality":
            b = p.stiffness_sign * -self.task.gains * np.sign(self.phi) * p.switching_gain
            return phi_prev, sigma, p.k * J, b
        s = np.sign(f)
        if p.mode == "smc":
            on = self.phi > 0.0
            A = np.where(on[:, None], p.k * s[:, None] * J, 0.0)
            b = np.where(on, -p.stiffness_sign * self.task.gains * p.switching_gain, 0.0)
            return phi_prev, sigma, A, b
        gamma = np.where(self.phi > 0.0, p.recovery_rate, p.barrier_rate)
        drift = snap.drift_tool_local[self.rows]
        upper = (-gamma * self.phi - sigma_rate) / (p.k * p.stiffness_estimate) + s * drift
        return phi_prev, sigma, -s[:, None] * J, upper


def wrenches(rng, n):
    """Lateral forces within and beyond 20 N, a pressing normal force, small torques [N, N m];
    every fifth wrench repeats the last (a zero rate), every seventh has a zero lateral force."""
    last = None
    for k in range(n):
        if last is not None and k % 5 == 0:
            yield last
            continue
        w = np.concatenate(
            [rng.uniform(-30, 30, 2), rng.uniform(-25, -5, 1), rng.normal(0, 0.3, 3)]
        )
        if k % 7 == 0:
            w[rng.integers(2)] = 0.0
        last = w
        yield w


@pytest.mark.parametrize("mode", ["smc", "qp"])
@pytest.mark.parametrize("seed", range(2))
def test_force_rows_are_the_law(panda, mode, seed):
    equality, limit = force_tasks(panda, mode)
    laws = [ReferenceLaw(equality), ReferenceLaw(limit)]
    rng = np.random.default_rng(seed)
    qs = random_configurations(panda, 60, seed=seed)
    active = inactive = 0
    for k, (q, w) in enumerate(zip(qs, wrenches(rng, len(qs)), strict=True)):
        snap = panda.snapshot(q, rng.uniform(-0.5, 0.5, panda.nv), k * DT, w)
        for task in (equality, limit):  # as an updater would, and the tuning panel
            task.gains[:] = np.abs(task.gains + rng.normal(0.0, 0.05, task.gains.size))
        if k == 30:
            equality.reference[0] = -22.0
        for task, law in zip((equality, limit), laws, strict=True):
            phi_before = task.phi.copy()
            task.compute(snap)
            phi_prev, sigma, A, rhs = law.step(snap)
            np.testing.assert_array_equal(task.phi_prev, phi_before)
            np.testing.assert_allclose(task.phi_prev, phi_prev, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(task.phi, law.phi, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(task.error, sigma, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(task.A[:, : panda.nv], A, rtol=1e-14, atol=1e-14)
            out = task.upper if task.kind == "inequality" else task.b
            np.testing.assert_allclose(out, rhs, rtol=1e-14, atol=1e-14)
        np.testing.assert_array_equal(limit.active, laws[1].phi > 0.0)
        active += int(limit.active.sum())
        inactive += int((~limit.active).sum())
    assert active > 0 and inactive > 0  # both branches of the limit were reached


def test_reset_clears_the_memory_and_restores_the_gains(panda):
    equality, limit = force_tasks(panda)
    q = panda.q_home
    for w in ([25.0, -3.0, -10.0, 0.1, 0.0, 0.0], [27.0, -4.0, -12.0, 0.2, 0.1, 0.0]):
        snap = panda.snapshot(q, np.zeros(panda.nv), 0.0, np.array(w))
        for task in (equality, limit):
            task.gains[:] = 5.0
            task.compute(snap)
    assert limit.active[0] and np.all(limit.phi != 0.0)
    for task in (equality, limit):
        task.reset()
        np.testing.assert_array_equal(task.gains, task.initial_gains)
        assert not task.phi.any() and not task.phi_prev.any()
    assert not limit.active.any()
    # no rate on the first tick after a reset: phi is sigma
    w = np.array([30.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    limit.compute(panda.snapshot(q, np.zeros(panda.nv), 0.0, w))
    np.testing.assert_array_equal(limit.phi, limit.error)
    np.testing.assert_array_equal(limit.error, [10.0, -20.0])


def displacement_in_tool(robot, q0, q):
    """The tool's displacement from its pose at q0, in the tool frame at q0 [m, rad] (6,)."""
    T0 = pin.SE3(robot.snapshot(q0, np.zeros(robot.nv)).transform_tool_to_world)
    T = pin.SE3(robot.snapshot(q, np.zeros(robot.nv)).transform_tool_to_world)
    p = T0.rotation.T @ (T.translation - T0.translation)
    return np.concatenate([p, pin.log3(T0.rotation.T @ T.rotation)])


def sigma_second_derivative(robot, law, q, v, a, f0, stiffness_sign):
    """d2 sigma / dt2 at t = 0 along q (+) (v t + a t^2 / 2) in the elastic contact (central)."""

    def sigma(t):
        qt = pin.integrate(robot.model, q, v * t + 0.5 * a * t * t)
        wrench = f0 + stiffness_sign * KS * displacement_in_tool(robot, q, qt)
        law.f_prev = None
        return law.sigma_and_rate(wrench)[1]

    return (sigma(H) - 2.0 * sigma(0.0) + sigma(-H)) / H**2


@pytest.mark.parametrize("mode", ["smc", "qp"])
@pytest.mark.parametrize("k", range(4))
def test_rows_are_finite_differences_of_the_error(panda, mode, k):
    equality, limit = force_tasks(panda, mode, axes=["x", "y", "alpha"], stiffness_estimate=KS)
    rng = np.random.default_rng(10 + k)
    q = random_configurations(panda, 4, seed=3)[k]
    v, a = rng.uniform(-1.0, 1.0, panda.nv), rng.uniform(-2.0, 2.0, panda.nv)
    f0 = np.array([26.0, -12.0, -15.0, -0.4, 0.3, 0.0])  # x beyond F_max = 20 N, y and alpha not
    snap = panda.snapshot(q, v, 0.0, f0)
    zero = np.zeros(panda.nv)
    for task in (equality, limit):
        task.compute(snap)
        s, p = task.params.stiffness_sign, task.params
        law = ReferenceLaw(task)
        d2 = sigma_second_derivative(panda, law, q, v, a, f0, s)
        rows = task.A[:, : panda.nv] @ a
        if task.kind == "equality":  # K sigma'' / (s K_s), its part made by a
            d2_free = sigma_second_derivative(panda, law, q, v, zero, f0, s)
            expected = p.k * (d2 - d2_free) / (s * KS)
            if p.type == "force_limit":
                expected = np.where(task.active, expected, 0.0)
            np.testing.assert_allclose(rows, expected, atol=FD_TOL * max(1.0, abs(rows).max()))
        else:  # -sign(F) (J_n a + dJ_n v) = sigma'' / K_s: the row and its drift term
            gamma = np.where(task.phi > 0.0, p.recovery_rate, p.barrier_rate)
            sigma_rate = (task.phi - task.error) / p.k
            drift_term = task.upper - (-gamma * task.phi - sigma_rate) / (p.k * KS)
            np.testing.assert_allclose(rows - drift_term, d2 / KS, atol=FD_TOL)
    assert limit.active.tolist() == [True, False, False]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        ("wrench", r"ForceEqualityCore.compute: wrench must have 6 values, got 5"),
        ("jacobian", r"ForceEqualityCore.compute: jacobian must have shape \(6, 7\), got \(6, 6\)"),
        ("A", r"ForceEqualityCore.compute: A must have shape \(3, 7\), got \(2, 7\)"),
    ],
)
def test_wrong_shapes_are_refused_naming_the_argument(panda, call, match):
    equality, _ = force_tasks(panda)
    snap = panda.snapshot(panda.q_home, np.zeros(panda.nv))
    args = {
        "wrench": snap.wrench_in_tool,
        "jacobian": snap.jacobian_tool_local,
        "A": equality.A[:, : panda.nv],
    }
    bad = {"wrench": np.zeros(5), "jacobian": np.zeros((6, 6)), "A": np.zeros((2, 7))}
    args[call] = bad[call]
    with pytest.raises(ValueError, match=match):
        equality._core.compute(
            args["wrench"], args["jacobian"], args["A"], equality.b, 0.15, 0.06, -1
        )
