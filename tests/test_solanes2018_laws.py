"""Unit checks of the Solanes 2018 pieces: the adaptive laws, the metrics, scenario inheritance."""

import numpy as np
import pytest

from wbc.control.updaters.switching_gain import InequalitySwitchingGain, SwitchingGain
from wbc.core.errors import ScenarioError
from wbc.runs.metrics import chattering, contact_metrics, contact_start
from wbc.runs.scenario import load_scenario

DT = 0.02  # T_s [s]


class FakeTask:
    """Just what the updaters read and write: phi, phi_prev, gains and the parameters."""

    def __init__(self, n, gain, mode="smc"):
        self.name = "fake"
        self.phi = np.zeros(n)
        self.phi_prev = np.zeros(n)
        self.gains = np.full(n, gain)
        self.rows = np.arange(n)
        self.params = type("P", (), {"switching_gain": 0.06, "mode": mode})()

    def push(self, phi):
        self.phi_prev[:] = self.phi
        self.phi[:] = phi


def _drive(updater, task, phis):
    gains = []
    for phi in phis:
        updater.update(None, None)  # reads phi(k-1), phi(k-2), as in the loop
        task.push(phi)
        gains.append(task.gains.copy() * task.params.switching_gain)
    return np.array(gains)


def test_eq21_grows_while_phi_keeps_its_sign_and_shrinks_while_it_alternates():
    task = FakeTask(1, 0.33)
    up = SwitchingGain(SwitchingGain.Params(type="switching_gain", task="fake", mu=0.02), task, DT)
    u0 = 0.33 * 0.06
    same = _drive(up, task, [1.0] * 12)[:, 0]
    step = DT * 0.02  # T_s mu_eq [m/s^2 per tick], eq. 21 on u+
    assert np.diff(same)[-5:] == pytest.approx(np.full(5, step), rel=1e-12)
    assert same[-1] > u0
    task2 = FakeTask(1, 0.33)
    up2 = SwitchingGain(SwitchingGain.Params(type="switching_gain", task="fake"), task2, DT)
    alternating = _drive(up2, task2, [1.0, -1.0] * 6)[:, 0]
    assert np.diff(alternating)[-5:] == pytest.approx(np.full(5, -step), rel=1e-12)


def test_eq22_f_asg_and_relaxation():
    params = InequalitySwitchingGain.Params
    task = FakeTask(1, 2.3)
    up = InequalitySwitchingGain(params(type="x", task="fake", mu=0.02), task, DT)
    step = DT * 0.02
    # fulfilled -> no change; violated twice in a row -> +step; violated then fulfilled -> -step
    g = _drive(up, task, [-1, -1, -1, 1, 1, -1, -1, -1])[:, 0]
    d = np.diff(g)
    assert d[:3] == pytest.approx([0.0, 0.0, 0.0], abs=1e-15)
    # updates lag one tick: the pair (phi=1, phi=1) acts at the next update, then (1, -1)
    assert d[4] == pytest.approx(step, rel=1e-12)
    assert d[5] == pytest.approx(-step, rel=1e-12)
    assert d[6] == pytest.approx(0.0, abs=1e-15)
    # relaxation 3: two violated ticks in a row are not yet an increase
    task = FakeTask(1, 2.3)
    up = InequalitySwitchingGain(params(type="x", task="fake", relaxation=3), task, DT)
    g = _drive(up, task, [-1, 1, 1, -1, -1, 1, 1, 1, 1, 1, 1])[:, 0]
    # a violated pair counts from the 3rd violated tick on; the last pair acts one tick later
    assert np.count_nonzero(np.diff(g) > 0) == 2
    with pytest.raises(ValueError, match="smc"):
        InequalitySwitchingGain(params(type="x", task="fake"), FakeTask(1, 1.0, "qp"), DT)


def _columns(t, fn, fref, fx, fy):
    return {"t": t, "force_n": fn, "force_n_ref": fref, "true_fx": fx, "true_fy": fy}


def test_contact_metrics_on_a_known_signal():
    t = np.arange(0, 10, DT)
    fref = np.full(t.size, 15.0)
    fn = np.where(t < 2.0, 7.5 * t, 15.0 + 2.0 * np.sin(2 * np.pi * t))
    fn[(t >= 6.0) & (t < 6.5)] = 0.0  # 0.5 s of lost contact
    fx = np.where((t > 4) & (t < 5), 23.0, 1.0)
    cols = _columns(t, fn, fref, fx, -fx)
    t0 = contact_start(cols, None)
    assert t0 == pytest.approx(1.8, abs=DT)  # 7.5 t >= 0.9 * 15
    m = contact_metrics(cols, 2.0, 20.0, DT)
    sel = t >= 2.0
    assert m["force_rms"] == pytest.approx(np.sqrt(np.mean((fn[sel] - 15.0) ** 2)))
    assert m["contact_loss_s"] == pytest.approx(0.5, abs=DT)
    assert m["force_peak"] == pytest.approx(17.0, abs=0.01)
    assert m["limit_excess_max"] == pytest.approx(3.0)
    assert m["time_over_limit_s"] == pytest.approx(1.0, abs=1.5 * DT)


def test_chattering_index_is_total_variation_per_second():
    t = np.arange(0, 2, DT)
    square = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)  # switches every tick by 2
    cols = {"t": t, "cmd1": square, "cmd2": np.zeros(t.size)}
    assert chattering(cols, DT) == pytest.approx(2.0 * (t.size - 1) / (t.size * DT))
    cols["cmd1"] = np.linspace(0, 1, t.size)  # smooth ramp: total variation 1 over 2 s
    assert chattering(cols, DT) == pytest.approx(1.0 / (t.size * DT))


def test_scenarios_extend_others_and_override_inside_lists():
    base = load_scenario("solanes2018_obstacle_midpoint")
    child = load_scenario("solanes2018_initial_gain_0225")
    assert child.spec.plant.surface == base.spec.plant.surface
    assert child.spec.duration == 75.0
    assert child.stack.levels[0].tasks[1]["gains"] == [3.75, 3.75]
    assert child.spec.controller.updaters == base.spec.controller.updaters
    assert "extends" not in child.to_yaml()
    cac = load_scenario("solanes2018_cac_target_motion")
    assert cac.stack.levels[0].tasks[0]["use_lateral_forces"] is False
    assert cac.spec.controller.updaters == []


def test_extends_errors_name_the_file(tmp_path):
    a = tmp_path / "a.yaml"
    b = tmp_path / "b.yaml"
    a.write_text("extends: b.yaml\nname: a\n")
    b.write_text("extends: a.yaml\nname: b\n")
    with pytest.raises(ScenarioError, match="circular"):
        load_scenario(a)
    a.write_text("extends: solanes2018_obstacle_midpint\nname: a\n")
    with pytest.raises(ScenarioError, match=r"did you mean.*solanes2018_obstacle_midpoint"):
        load_scenario(a)
    a.write_text("extends: solanes2018_obstacle_midpoint\nname: a\noverrides: 3\n")
    with pytest.raises(ScenarioError, match="overrides"):
        load_scenario(a)
