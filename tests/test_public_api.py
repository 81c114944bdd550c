"""What a user scripts with: ``import wbc`` and its exports, typed results, optional extras."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import wbc
from wbc.core import extras
from wbc.core.errors import ScenarioError, placed
from wbc.core.timing import WHOLE_STEPS_RTOL, plant_steps_per_period


def test_import_wbc_is_light_and_every_export_resolves():
    heavy = "('pinocchio', 'numpy', 'meshcat')"
    code = f"import sys, wbc; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    for name in wbc.__all__:
        assert getattr(wbc, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'Contoller'"):
        _ = wbc.Contoller


def test_the_exports_run_a_scenario_and_type_its_solves(tmp_path):
    scenario = wbc.load_scenario("free_space_circle", ["duration=0.2"])
    record = wbc.run(scenario, progress=False)
    out = wbc.write_run(record, tmp_path / "run")
    assert (out / "metrics.json").is_file() and (out / "report.html").is_file()
    session = wbc.Session(scenario)
    session.reset()
    assert session.step()
    result = session.last.result
    assert isinstance(result, wbc.SolveResult) and result.status is wbc.SolveStatus.SOLVED
    assert result.ok and not result.relaxed and result.message == "solved"
    assert result.details.qp_levels is not None and len(result.details.iterations) == 2


def test_register_decorators_fill_the_registries():
    from wbc.control.tasks import TASKS

    class Twin(wbc.Task):
        pass

    wbc.register_task("twin_for_a_test")(Twin)
    try:
        assert TASKS.get("twin_for_a_test") is Twin
    finally:
        TASKS._items.pop("twin_for_a_test")


def test_an_error_re_placed_keeps_its_cause():
    try:
        try:
            raise ValueError("kp must be positive")
        except ValueError as exc:
            raise placed("stack.yaml", "levels[0].tasks[0].kp", exc) from exc
    except ScenarioError as err:
        assert str(err) == "stack.yaml: levels[0].tasks[0].kp: kp must be positive"
        assert isinstance(err.__cause__, ValueError)
    inner = ScenarioError("", "x", "bad", [("y", "worse")])
    outer = placed("scenario.yaml", "controller.x", inner)
    assert outer.file == "scenario.yaml" and outer.more == [("y", "worse")]


def test_a_missing_extra_is_one_line_with_its_pip_command(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(extras.EXTRAS, "figures", ("no_such_module_for_a_test",))
    with pytest.raises(extras.MissingExtra) as err:
        extras.require("figures", "the run's figures")
    assert str(err.value) == (
        "the run's figures needs the 'figures' extra (no_such_module_for_a_test is not "
        "installed): pip install 'wbc[figures]'"
    )
    # a run directory is still written whole, without the figures, and says why
    record = wbc.run(wbc.load_scenario("free_space_circle", ["duration=0.2"]), progress=False)
    out = wbc.write_run(record, tmp_path / "run")
    assert not list(out.glob("*.png")) and (out / "report.html").is_file()
    warning = capsys.readouterr().err
    assert "the figures not written" in warning and "pip install 'wbc[figures]'" in warning
    # a study needs its extra: one line, exit 2
    monkeypatch.setitem(extras.EXTRAS, "studies", ("no_such_module_for_a_test",))
    from wbc.cli.main import main

    code = main(["sweep", "free_space_circle", "--vary", "controller.rate_hz=50,100",
                 "--out", str(tmp_path / "sweep")])  # fmt: skip
    err_text = capsys.readouterr().err
    errors = [line for line in err_text.splitlines() if line.startswith("error:")]
    assert code == 2 and len(errors) == 1 and "pip install 'wbc[studies]'" in errors[0]
    assert "Traceback" not in err_text


@pytest.mark.parametrize(
    ("rate", "dt", "steps"), [(50, 1e-3, 20), (1000, 1e-4, 10), (7, 1 / 7000, 1000)]
)
def test_the_plant_steps_of_a_period_are_derived_once(rate, dt, steps):
    assert plant_steps_per_period(rate, dt) == steps
    with pytest.raises(ValueError, match="whole number of plant steps"):
        plant_steps_per_period(rate, dt * (1 + 10 * WHOLE_STEPS_RTOL))
    # the simulator and the sensor take the same count (the scenario's property is this one)
    scenario = wbc.load_scenario("static_press", ["duration=0.1"])
    assert scenario.spec.plant_steps_per_tick == round(
        1 / (scenario.spec.controller.rate_hz * scenario.spec.plant.dt)
    )
    session = wbc.Session(scenario)
    assert session.sim.steps_per_tick == scenario.spec.plant_steps_per_tick
    assert np.isclose(session.dt_control, 1 / scenario.spec.controller.rate_hz)
