r"""An uncontrolled tool dropped on the surface loses energy at every bounce.

The arm is the torque-actuated plant holding zero torque (no servo, no gravity compensation), its
joint friction off: nothing but gravity and the contact acts on it, and the mechanical energy

.. math::  E = T(q, \dot q) + V_g(q) + E_{el}

(:meth:`wbc.sim.plant.Plant.energy`) changes only through the contact's damping and through the
step scheme's error. It starts at ``q_home`` with the tool face 2 mm above the surface, falls,
and bounces. A bounce ends at a separation: the first step after a contact with no elastic
energy left (every point out of contact), where ``E = T + V_g``.

Three contacts: the ``surface`` (a 10 mm ball: one point), the ``winkler`` face (the Panda's
43 mm face, every point on its own spring ``K_e w_i``) and the ``sheet`` (the same face on a
sheet under a 270 kN/m layer, :mod:`wbc.sim.sheet`). Coulomb friction is off (``mu = 0``), so
what dissipates is the contact's damping ``D_e`` alone.

The margin is the step scheme's: without damping the contact is conservative
(``tests/test_sheet.py``, ``tests/test_contact_physics.py``), so the energy change between
separations of the undamped drop is the integrator's error over one bounce. Semi-implicit Euler
on an arm whose inertia depends on ``q`` is not exactly symplectic and its error is first order
in the step (checked here: halving the step halves it). A damped bounce must lose more than
twice the largest undamped error of the same window (twice: the damped trajectory is another
one, its error of the same order).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from wbc.model.robot import load_robot
from wbc.model.tool_shape import ToolShapeSpec
from wbc.sim.contact import ContactModel
from wbc.sim.plant import Plant

GAP = 0.002  # [m] the tool face above the surface at the release
K_E = 1.0e4  # [N/m] surface stiffness (Gierlak Table A1)
K_LOCAL = 2.7e5  # [N/m] the sheet's layer (solanes2018_profile's)
DT = 2.5e-5  # [s] plant step of the claim (twice its error per bounce: 6-8 mJ)
WINDOW = 0.6  # [s] the drop; the arm's wrist spins up as the arm folds, the error with it
BOUNCES = 3  # bounces checked per contact
# [N s/m] contact damping of the damped drops: each bounce loses 19-360 mJ (the sheet's stiff
# layer makes shorter contacts, which need more damping for a loss well above the margin)
DAMPING = {"surface": 10.0, "winkler": 10.0, "sheet": 30.0}


@cache
def _robot():
    return load_robot("panda")


def _plant(kind: str, damping: float, dt: float) -> Plant:
    """The arm at ``q_home``, zero torque, no joint friction, the tool ``GAP`` above ``kind``."""
    robot = _robot()
    z_tool = robot.tool_pose(robot.q_home)[2]
    surface = {"position": [0.0, 0.0, z_tool - GAP], "stiffness": K_E, "damping": damping}
    surface["mu"] = 0.0
    if kind == "sheet":
        surface["local_stiffness"] = K_LOCAL
    shape = {"kind": "ball", "radius": 0.01} if kind == "surface" else robot.spec.tool.shape
    contact = ContactModel(surface, ToolShapeSpec.model_validate(shape))
    plant = Plant(robot, dt=dt, actuation="torque", contact=contact, friction=False)
    plant.reset(robot.q_home)
    return plant


@cache
def separation_energies(kind: str, damping: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The energy at the release and at each separation [J], and the separation times [s]."""
    plant = _plant(kind, damping, dt)
    zero = np.zeros(plant.model.nv)
    energies, times = [sum(plant.energy())], [0.0]
    touching = False
    for _ in range(round(WINDOW / dt)):
        plant.step(zero)
        now = plant.state.contact.elastic_energy > 0.0
        if touching and not now:
            energies.append(sum(plant.energy()))
            times.append(plant.state.t)
        touching = now
    return np.array(energies), np.array(times)


def integrator_error(kind: str, dt: float) -> float:
    """The largest energy change over one undamped bounce of the first ``BOUNCES`` [J]."""
    energies, _ = separation_energies(kind, 0.0, dt)
    assert len(energies) > BOUNCES, f"only {len(energies) - 1} bounces in {WINDOW} s"
    return float(np.abs(np.diff(energies[: BOUNCES + 1])).max())


@pytest.mark.parametrize("kind", ["surface", "winkler", "sheet"])
def test_undamped_bounces_keep_the_energy_to_first_order_in_the_step(kind):
    """Without damping a bounce changes the energy by the step scheme's error, O(dt)."""
    coarse, fine = integrator_error(kind, 2 * DT), integrator_error(kind, DT)
    assert coarse / fine == pytest.approx(2.0, rel=0.2)
    # the same bounces at both steps: their separations agree to a few steps
    t_coarse = separation_energies(kind, 0.0, 2 * DT)[1][: BOUNCES + 1]
    t_fine = separation_energies(kind, 0.0, DT)[1][: BOUNCES + 1]
    np.testing.assert_allclose(t_coarse, t_fine, atol=20 * DT)
    energy_at_release = separation_energies(kind, 0.0, DT)[0][0]
    assert fine < 1e-4 * abs(energy_at_release)


@pytest.mark.parametrize("kind", ["surface", "winkler", "sheet"])
def test_a_damped_contact_loses_energy_at_every_bounce(kind):
    """Each of the first bounces loses more than twice the undamped bounce's error."""
    margin = 2.0 * integrator_error(kind, DT)
    energies, _ = separation_energies(kind, DAMPING[kind], DT)
    assert len(energies) > BOUNCES, f"only {len(energies) - 1} bounces in {WINDOW} s"
    change = np.diff(energies[: BOUNCES + 1])
    assert np.all(change < -margin), (change, margin)
