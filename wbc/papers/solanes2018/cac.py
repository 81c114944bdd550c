r"""A one-axis discrete model of the admittance (CAC) loop of Solanes et al. (2018), Section 5.

One row of eq. (44) along a tool axis, closed through the simulated world the way the bundled
scenarios close it: the controller computes a command every control period ``T_s`` and holds it;
the plant steps at ``dt`` (semi-implicit Euler, as :mod:`wbc.sim.plant`); the arm's servo turns
the held command into the tool's acceleration (:mod:`wbc.model.servos`); a penalty contact
pushes back; the sensor low-passes the contact force at the plant rate and is sampled at the
controller rate (:mod:`wbc.sim.sensor`). Linearised in contact, the loop is a linear map from
the state at one tick to the state at the next; its spectral radius says whether the force
oscillation of the row grows (> 1) or decays, and how fast.

The row
-------
With ``x`` [m] the tool's displacement along the row's axis (for the z row: into the surface),
the target a spring ``K_e`` [N/m] with damping ``D_e`` [N s/m] (``F = -K_e x - D_e x'`` on the
tool while in contact), and the row's own position spring ``K_d`` (eq. 40; zero on z), the
admittance (39) with ``Delta F = F - F_ref`` (eq. 43) asks for

.. math::  M_d \ddot x_c = F_{meas} - F_{ref} - K_d x - C_d \dot x_{meas}

(the reference's rates vanish for a point reference and for z, eq. 41-42). A controller whose
Jacobian is off by a factor ``1 + g`` along the row (Solanes 7.4, reduced to one axis) measures
``x'_meas = (1 + g) x'`` and, solving ``M_d (1 + g) a = b``, commands ``a = b / (M_d (1 + g))``.

The world
---------
Per plant step (the order of :meth:`wbc.sim.plant.Plant.advance` and
:meth:`wbc.sim.simulator.Simulator.step`): the servo's acceleration from the state at the start
of the step and the command applied this step (delayed by ``command_delay_steps``), then
``v += a dt``, ``x += v dt``, then the contact force at the new state enters the sensor's
first-order filter ``y += alpha (F - y)``, ``alpha = 1 - exp(-2 pi f_c dt)``. Every
``T_s / dt`` steps the filter output is sampled and delayed by ``sensor_delay_samples``. The
servos:

- ``ideal``: ``a = a_c`` (Solanes eq. 5 with ``d_c = 0``);
- ``pd`` (:mod:`wbc.model.servos.pd`): ``a = a_c + k_d (v_r - v) + k_p (x_r - x) + F / m``, the
  reference integrated from the command, the contact force ``F`` resisted by the PD alone (``m``
  [kg] the arm's effective mass along the row, :func:`effective_mass`): the tool is a spring
  ``k_p m`` in series with the target;
- ``computed_torque``: the same without ``F / m`` (the load fed forward);
- ``velocity`` (:mod:`wbc.model.servos.velocity`): ``a = g_b (v_c - v)``, ``v_c`` integrated from
  the command, ``g_b = (1 - exp(-2 pi f_b dt)) / dt``, the load rejected.

Only the deviation from the equilibrium matters for stability: the constant ``F_ref`` is left
out of the map.

The Jacobian error of 7.4 on the z row
--------------------------------------
With the elementwise error ``J_e = J o (1 + j_e S)`` (a sign pattern ``S``), the controller's
command for its z row, ``q'' = J_e^+ e_z a``, moves the tool by ``J J_e^+ e_z a``, and what it
measures of that motion is ``J_e q' = e_z`` times the integral: the controller sees its own row
exactly, the world sees it scaled by ``G = [J J_e^+]_zz``. The target then acts as a spring
``G K_e`` in the controller's coordinates (:func:`jacobian_stiffness_factor`): a pattern with
``G > 1`` stiffens the loop, one with ``G < 1`` softens it. In the model's terms
``jacobian_gain = 1 / G - 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = [
    "PAPER_Z_ROW",
    "CacRow",
    "LoopPlant",
    "cac_z_row",
    "effective_mass",
    "fastest_stable_scale",
    "jacobian_stiffness_factor",
    "loop_matrix",
    "loop_plant",
    "max_stable_stiffness",
    "scale_for_stiffness_margin",
    "settling_time",
    "sign_pattern",
    "spectral_radius",
    "tipping_error",
]


@dataclass(frozen=True)
class CacRow:
    """One row of the admittance (39)-(44).

    Attributes:
        mass: M_d [kg].
        damping: C_d [N s/m].
        stiffness: K_d [N/m] (eq. 40: zero on z).
    """

    mass: float
    damping: float
    stiffness: float = 0.0

    def scaled(self, scale: float) -> CacRow:
        """``M_d`` and ``C_d`` times ``scale`` (their ratio, the row's bandwidth, kept)."""
        return replace(self, mass=self.mass * scale, damping=self.damping * scale)


PAPER_Z_ROW = CacRow(mass=48.0, damping=240.0)
"""The z row of Solanes 7.1: ``M_d = 48 kg``, ``C_d = 240 N s/m``, ``K_d = 0``."""


@dataclass(frozen=True)
class LoopPlant:
    """The world one row is closed through.

    Attributes:
        target_stiffness: K_e [N/m] along the row (0: no contact along it).
        target_damping: D_e [N s/m].
        servo: ``ideal``, ``pd``, ``computed_torque`` or ``velocity``.
        kp: position gain of ``pd`` / ``computed_torque`` [1/s^2].
        kd: velocity gain of ``pd`` / ``computed_torque`` [1/s].
        bandwidth_hz: of the ``velocity`` servo [Hz].
        effective_mass: the arm's mass along the row [kg] (``pd`` only).
        command_delay_steps: plant steps between the controller's command and the servo.
        sensor_cutoff_hz: the sensor's first-order low-pass [Hz] (None: no filter).
        sensor_delay_samples: whole controller samples of sensor delay.
        jacobian_gain: ``g``, the controller's Jacobian along the row is ``(1 + g) J`` [-].
        control_period: T_s [s].
        dt: plant step [s].
    """

    target_stiffness: float = 20000.0
    target_damping: float = 20.0
    servo: str = "ideal"
    kp: float = 400.0
    kd: float = 40.0
    bandwidth_hz: float = 25.0
    effective_mass: float = 4.25
    command_delay_steps: int = 0
    sensor_cutoff_hz: float | None = 73.0
    sensor_delay_samples: int = 0
    jacobian_gain: float = 0.0
    control_period: float = 0.02
    dt: float = 0.001

    @property
    def steps_per_period(self) -> int:
        """Plant steps per control period [-]."""
        n = round(self.control_period / self.dt)
        if n < 1 or abs(n * self.dt - self.control_period) > 1e-9:
            raise ValueError(
                f"the control period {self.control_period:g} s must be a whole number of plant "
                f"steps of {self.dt:g} s"
            )
        return n


_SERVOS = ("ideal", "pd", "computed_torque", "velocity")


def loop_matrix(row: CacRow, plant: LoopPlant) -> np.ndarray:
    """The linear map of the loop's state from one controller tick to the next.

    The state is ``[x, v, r1, r2, y, s_1..s_S, c_1..c_D]``: position [m] and velocity [m/s]
    along the row, the servo's two reference states (``x_r, v_r`` for ``pd`` /
    ``computed_torque``, ``v_c`` and an unused zero for ``velocity``), the filter output [N],
    the ``S`` delayed sensor samples [N] and the ``D`` delayed plant-step commands [m/s^2]. The
    map computes the command from the tick's measurements, then runs the period's plant steps.

    Args:
        row: the admittance row.
        plant: the world.

    Returns:
        The ``(5 + S + D) x (5 + S + D)`` matrix.

    Raises:
        ValueError: an unknown servo, or a period that is not a whole number of steps.
    """
    if plant.servo not in _SERVOS:
        raise ValueError(f"unknown servo {plant.servo!r}; known: {', '.join(_SERVOS)}")
    n_steps = plant.steps_per_period
    S, D = plant.sensor_delay_samples, plant.command_delay_steps
    n = 5 + S + D
    dt = plant.dt
    alpha = (
        1.0
        if plant.sensor_cutoff_hz is None
        else 1.0 - math.exp(-2.0 * math.pi * plant.sensor_cutoff_hz * dt)
    )
    g_vel = (1.0 - math.exp(-2.0 * math.pi * plant.bandwidth_hz * dt)) / dt
    k_e, d_e = plant.target_stiffness, plant.target_damping
    gain = 1.0 + plant.jacobian_gain

    def tick(s: np.ndarray) -> np.ndarray:
        s = s.copy()
        x, v = s[0], s[1]
        f_meas = s[5] if S else s[4]  # the oldest sample when delayed, else the filter output
        b = f_meas - row.stiffness * x - row.damping * gain * v
        a_c = b / (row.mass * gain)
        if S:  # the sensor's line moves by one sample: the filter output enters at the end
            s[5 : 5 + S - 1] = s[6 : 5 + S]
            s[5 + S - 1] = s[4]
        for _ in range(n_steps):
            if D:
                applied = s[5 + S]
                s[5 + S : n - 1] = s[6 + S : n]
                s[n - 1] = a_c
            else:
                applied = a_c
            x, v, r1, r2 = s[0], s[1], s[2], s[3]
            force = -k_e * x - d_e * v
            if plant.servo == "ideal":
                a = applied
            elif plant.servo == "velocity":
                a = g_vel * (r1 - v)
                r1 = r1 + applied * dt
            else:
                a = applied + plant.kd * (r2 - v) + plant.kp * (r1 - x)
                if plant.servo == "pd":
                    a += force / plant.effective_mass
                r2 = r2 + applied * dt
                r1 = r1 + r2 * dt
            v = v + a * dt
            x = x + v * dt
            force = -k_e * x - d_e * v
            s[0], s[1], s[2], s[3] = x, v, r1, r2
            s[4] = s[4] + alpha * (force - s[4])
        return s

    return np.column_stack([tick(e) for e in np.eye(n)])


def spectral_radius(row: CacRow, plant: LoopPlant) -> float:
    """Largest eigenvalue modulus [-] of :func:`loop_matrix`: below 1, the row is stable.

    The servo states a model does not use (both for ``ideal``, the second for ``velocity``)
    are identity columns that nothing reads: they are dropped before the eigenvalues.
    """
    A = loop_matrix(row, plant)
    unused = {"ideal": [2, 3], "velocity": [3]}.get(plant.servo, [])
    keep = [i for i in range(A.shape[0]) if i not in unused]
    eig = np.linalg.eigvals(A[np.ix_(keep, keep)])
    return float(np.max(np.abs(eig)))


def settling_time(rho: float, control_period: float = 0.02, fraction: float = 0.02) -> float:
    """Time [s] for the slowest mode of radius ``rho`` to decay to ``fraction`` (inf if >= 1)."""
    if rho >= 1.0:
        return math.inf
    return control_period * math.log(fraction) / math.log(rho)


def _bisect(fun, lo: float, hi: float, iterations: int = 40) -> float:
    """The boundary between ``fun(lo)`` true and ``fun(hi)`` false (a monotone predicate)."""
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if fun(mid):
            lo = mid
        else:
            hi = mid
    return lo


def max_stable_stiffness(
    row: CacRow, plant: LoopPlant, k_max: float = 1.0e6, radius: float = 1.0
) -> float:
    """Largest target stiffness K_e [N/m] for which the row's radius stays below ``radius``.

    Assumes the loop loses stability once as K_e grows (checked by the tests on the servos of
    the scenarios); ``k_max`` if it never does below it.
    """

    def stable(k: float) -> bool:
        return spectral_radius(row, replace(plant, target_stiffness=k)) < radius

    if stable(k_max):
        return k_max
    return _bisect(stable, 0.0, k_max)


def fastest_stable_scale(
    row: CacRow, plant: LoopPlant, radius: float, lo: float = 0.01, hi: float = 100.0
) -> float:
    """Smallest scale of ``M_d`` and ``C_d`` (their ratio kept) whose radius is below ``radius``.

    The smaller the scale, the larger the admittance's gain ``1 / M_d`` and the faster its
    response, until the sampled loop loses stability: the tuning of Solanes 7.1 ("the fastest
    response, i.e. lowest settling time and highest gain, without compromising the system
    stability") along the line of the paper's own ratio ``C_d / M_d``.

    Raises:
        ValueError: even ``hi`` is not below ``radius``.
    """

    def too_fast(log_scale: float) -> bool:
        return not spectral_radius(row.scaled(math.exp(log_scale)), plant) < radius

    if too_fast(math.log(hi)):
        raise ValueError(f"no scale up to {hi:g} brings the radius below {radius:g}")
    if not too_fast(math.log(lo)):
        return lo
    return math.exp(_bisect(too_fast, math.log(lo), math.log(hi)))


def scale_for_stiffness_margin(
    row: CacRow, plant: LoopPlant, ratio: float, lo: float = 0.01, hi: float = 100.0
) -> float:
    """Scale of ``M_d``, ``C_d`` (ratio kept) whose largest stable stiffness is ``ratio K_e``.

    The heavier the row, the stiffer the target it stays stable against: a row tuned this way
    loses stability exactly when a Jacobian error makes the target look ``ratio`` times stiffer
    (a pattern's ``G``, :func:`jacobian_stiffness_factor`, reaches ``ratio``).

    Raises:
        ValueError: ``ratio`` is not reached between the scales ``lo`` and ``hi``.
    """
    k_e = plant.target_stiffness

    def short(log_scale: float) -> bool:
        return max_stable_stiffness(row.scaled(math.exp(log_scale)), plant) < ratio * k_e

    if short(math.log(hi)) or not short(math.log(lo)):
        raise ValueError(
            f"the largest stable stiffness ratio {ratio:g} is not reached between the scales "
            f"{lo:g} and {hi:g}"
        )
    return math.exp(_bisect(short, math.log(lo), math.log(hi)))


def sign_pattern(seed: int, nv: int) -> np.ndarray:
    """The sign pattern ``S`` (6, nv) of ``plant.model_error.jacobian_sign_seed``.

    Drawn as :class:`wbc.runs.session.Session` draws it.
    """
    return np.random.default_rng(seed).choice([-1.0, 1.0], (6, nv))


def jacobian_stiffness_factor(jacobian: np.ndarray, error: np.ndarray, axis: int = 2) -> float:
    """``G = [J (J o (1 + error))^+]_ii`` [-]: how much stiffer the target looks to row ``i``.

    Args:
        jacobian: the true tool Jacobian ``J_n`` (6, nv).
        error: the elementwise relative error ``j_e S`` (6, nv).
        axis: the row (2: z).
    """
    perturbed = jacobian * (1.0 + error)
    return float((jacobian @ np.linalg.pinv(perturbed))[axis, axis])


def tipping_error(
    jacobian: np.ndarray, signs: np.ndarray, stiffness_ratio: float, largest: float = 0.3
) -> float:
    """Smallest ``j_e`` [-] (to 0.1 %) at which a pattern's ``G`` reaches ``stiffness_ratio``.

    Args:
        jacobian: the true ``J_n`` (6, nv).
        signs: the sign pattern ``S`` (6, nv).
        stiffness_ratio: the row's largest stable target stiffness over the target's [-].
        largest: the largest error searched [-].

    Returns:
        The error, or ``inf`` if ``G`` stays below the ratio up to ``largest``.
    """
    for j_e in np.arange(1, round(largest * 1000) + 1) / 1000.0:
        if jacobian_stiffness_factor(jacobian, j_e * signs) >= stiffness_ratio:
            return float(j_e)
    return math.inf


def cac_z_row(stack) -> CacRow:
    """The z row of the ``admittance`` task of a loaded stack (its first level's first task)."""
    task = stack.levels[0].tasks[0]
    return CacRow(float(task["mass"][2]), float(task["damping"][2]), float(task["stiffness"][2]))


def loop_plant(scenario, jacobian_gain: float = 0.0) -> LoopPlant:
    """The :class:`LoopPlant` of a loaded scenario's world along tool z at the home pose.

    Reads the target's stiffness and damping, the servo (the scenario's ``plant.servo`` or the
    robot's ``joint_controller``), the command delay, the sensor's cut-off and delay, the
    control period and the plant step; the arm's effective mass from the robot.
    """
    from wbc.model.robot import load_robot

    spec = scenario.spec
    robot = load_robot(spec.robot)
    servo = spec.plant.servo if spec.plant.servo is not None else robot.spec.joint_controller
    steps = spec.plant_steps_per_tick
    kp, kd = servo.kp, servo.kd
    if servo.type == "computed_torque" and servo.bandwidth_hz is not None:
        omega = 2.0 * math.pi * servo.bandwidth_hz
        kp, kd = omega * omega, 2.0 * omega
    return LoopPlant(
        target_stiffness=spec.plant.surface.stiffness,
        target_damping=spec.plant.surface.damping,
        servo=servo.type,
        kp=kp,
        kd=kd,
        bandwidth_hz=servo.bandwidth_hz or 0.0,
        effective_mass=effective_mass(robot, robot.q_home),
        command_delay_steps=spec.plant.command_delay.plant_steps(steps),
        sensor_cutoff_hz=spec.plant.sensor.cutoff_hz,
        sensor_delay_samples=spec.plant.sensor.delay_samples,
        jacobian_gain=jacobian_gain,
        control_period=spec.controller.period_s,
        dt=spec.plant.dt,
    )


def effective_mass(robot, q: np.ndarray, axis: int = 2) -> float:
    r"""The arm's effective mass [kg] along a tool axis: ``1 / (J M^{-1} J^T)_{ii}``.

    Args:
        robot: a :class:`wbc.model.robot.RobotModel`.
        q: configuration [rad].
        axis: 0, 1, 2 for the tool's x, y, z.
    """
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, robot.tool_frame_id, pin.ReferenceFrame.LOCAL)
    inv = J[:3] @ np.linalg.solve(M, J[:3].T)
    return float(1.0 / inv[axis, axis])
