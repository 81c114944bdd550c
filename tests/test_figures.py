"""Figures carry the run's data on the expected axes (asserted on the artists, not on pixels)."""

import numpy as np
import pytest

from wbc.core.errors import WbcError
from wbc.papers.gierlak2021 import figures as gierlak_figures
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session
from wbc.viz import figures
from wbc.viz.artifacts import write_run


def _columns(n=200, **extra):
    t = np.arange(n) * 0.02
    cols = {
        "t": t,
        "tool_x": 0.4 + 0.08 * np.cos(t),
        "tool_y": 0.08 * np.sin(t),
        "tool_z": np.full(n, 0.38),
        "ref_x": 0.4 + 0.08 * np.cos(t) + 0.001,
        "ref_y": 0.08 * np.sin(t) - 0.002,
        "ref_z": np.full(n, 0.38),
        "tool_roll": np.full(n, np.pi - 0.01),
        "tool_pitch": np.zeros(n),
        "tool_yaw": np.zeros(n),
        "ref_roll": np.full(n, -np.pi + 0.01),  # wraps: the error is -0.02 rad, not 2 pi
        "ref_pitch": np.zeros(n),
        "ref_yaw": np.zeros(n),
        "force_n": 15 + np.sin(3 * t),
        "force_n_ref": np.full(n, 15.0),
        "wrench_fx": 0.5 * np.sin(t),
        "wrench_fy": 0.2 * np.cos(t),
        "wrench_fz": -(15 + np.sin(3 * t)) + 0.1,
        "tick_us": np.full(n, 300.0),
    }
    cols.update(extra)
    return cols


def _line(ax, label):
    for line in ax.get_lines():
        if line.get_label() == label:
            return line.get_xydata()
    raise AssertionError(f"no line {label!r}: {[x.get_label() for x in ax.get_lines()]}")


def test_force_figure():
    cols = _columns()
    fig = figures.force_figure(cols)
    normal, lateral = fig.axes
    assert normal.get_ylabel() == "normal force [N]"
    assert lateral.get_xlabel() == "t [s]"
    measured = _line(normal, "measured -Fz")
    assert np.allclose(measured[:, 0], cols["t"]) and np.allclose(
        measured[:, 1], -cols["wrench_fz"]
    )
    assert np.allclose(_line(normal, "true Fn")[:, 1], cols["force_n"])
    assert np.allclose(_line(normal, "desired Fn,ref")[:, 1], 15.0)
    assert np.allclose(_line(lateral, "measured Fx")[:, 1], cols["wrench_fx"])
    assert np.allclose(_line(lateral, "measured Fy")[:, 1], cols["wrench_fy"])


def test_path_figure_with_obstacles_and_defects():
    scenario = load_scenario(
        "free_space_circle",
        [
            "plant.surface={position: [0.0, 0.0, 0.38]}",
            "plant.obstacles=[{center: [0.3, -0.05], size: [0.06, 0.04], height: 0.01}]",
            "plant.surface.defects=[{kind: bump, center: [0.4, 0.05], length: 0.05, "
            "width: 0.03, height: 0.001, flank: 0.01}]",
        ],
    )
    cols = _columns()
    fig = figures.path_figure(cols, scenario.spec)
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "y [m]")
    assert np.allclose(_line(ax, "tool"), np.column_stack([cols["tool_x"], cols["tool_y"]]))
    assert np.allclose(_line(ax, "reference"), np.column_stack([cols["ref_x"], cols["ref_y"]]))
    patches = {p.get_label(): p for p in ax.patches}
    box = patches["obstacle 0"].get_xy()
    assert box[:, 0].min() == pytest.approx(0.27) and box[:, 0].max() == pytest.approx(0.33)
    assert box[:, 1].min() == pytest.approx(-0.07) and box[:, 1].max() == pytest.approx(-0.03)
    bump = patches["bump 0"].get_xy()
    assert bump[:, 0].max() - bump[:, 0].min() == pytest.approx(0.05)


def test_tracking_error_figure():
    cols = _columns()
    fig = figures.tracking_error_figure(cols)
    pos, ang = fig.axes
    assert pos.get_ylabel() == "position error [mm]"
    assert np.allclose(_line(pos, "e_x")[:, 1], -1.0)
    assert np.allclose(_line(pos, "e_y")[:, 1], 2.0)
    assert np.allclose(_line(pos, "|e|")[:, 1], np.sqrt(5.0))
    assert np.allclose(_line(ang, "e_roll")[:, 1], np.degrees(-0.02))


def test_controller_figures_only_with_their_columns():
    cols = _columns()
    assert figures.switching_gains_figure(cols) is None
    assert gierlak_figures.gierlak_delta_figure(cols) is None
    assert gierlak_figures.gierlak_control_figure(cols) is None
    assert gierlak_figures.gierlak_parameters_figure(cols) is None
    assert set(figures.build_figures(cols)) == {"force", "path", "tracking_error"}


def test_solanes_switching_gains_figure():
    n = 100
    t = np.arange(n) * 0.02
    extra = {
        "u_z_plus": np.linspace(0.02, 0.05, n),
        "u_x_plus": np.full(n, 0.14),
        "phi_eq_z": np.sin(t),
        "phi_in_x": np.cos(t),
        "active_in_x": (t > 1.0).astype(float),
    }
    fig = figures.switching_gains_figure(_columns(n, **extra))
    gains, phi_eq, phi_in = fig.axes
    assert np.allclose(_line(gains, "u_z_plus")[:, 1], extra["u_z_plus"])
    assert np.allclose(_line(gains, "u_x_plus")[:, 1], 0.14)
    assert np.allclose(_line(phi_eq, "phi_eq_z")[:, 1], extra["phi_eq_z"])
    assert np.allclose(_line(phi_in, "phi_in_x")[:, 1], extra["phi_in_x"])
    assert len(phi_in.collections) == 1  # the shaded activity of the inequality


def test_gierlak_figures():
    n = 100
    extra = {
        "delta": np.linspace(0, 1e-3, n),
        "s_n": np.zeros(n),
        "s_tau_1": np.ones(n),
        "u_pd_1": np.full(n, 1.0),
        "u_pd_2": np.full(n, 2.0),
        "u_comp_1": np.full(n, 3.0),
        "u_robust_1": np.full(n, 4.0),
        "p_hat_1": np.linspace(0, 1, n),
        "p_hat_2": np.linspace(1, 0, n),
    }
    cols = _columns(n, **extra)
    delta_ax, s_tau_ax, s_n_ax = gierlak_figures.gierlak_delta_figure(cols).axes
    assert delta_ax.get_ylabel() == "delta [mm]"
    assert np.allclose(_line(delta_ax, "delta")[:, 1], 1e3 * extra["delta"])
    assert {x.get_label() for x in s_tau_ax.get_lines()} == {"s_tau_1"}
    assert s_tau_ax.get_ylabel() == "s [m/s]"
    assert {x.get_label() for x in s_n_ax.get_lines()} == {"s_n"}
    assert s_n_ax.get_ylabel() == "s [N/s]"
    pd, comp, robust = gierlak_figures.gierlak_control_figure(cols).axes
    assert {x.get_label() for x in pd.get_lines()} == {"u_pd_1", "u_pd_2"}
    assert np.allclose(_line(comp, "u_comp_1")[:, 1], 3.0)
    assert np.allclose(_line(robust, "u_robust_1")[:, 1], 4.0)
    (p_ax,) = gierlak_figures.gierlak_parameters_figure(cols).axes
    assert np.allclose(_line(p_ax, "p_hat_2")[:, 1], extra["p_hat_2"])


def test_overlay_figures(tmp_path):
    a = _columns(100)
    b = _columns(80, u_z_plus=np.ones(80))
    del b["tick_us"]
    paths = figures.overlay_figures({"hqp": a, "nullspace": b}, tmp_path / "cmp")
    names = [p.name for p in paths]
    assert names == [f"overlay_{q}.png" for q in figures.DEFAULT_OVERLAY_QUANTITIES]
    assert all(p.stat().st_size > 1000 for p in paths)
    fig = figures.overlay_figure({"hqp": a, "nullspace": b}, "force_n")
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["hqp", "nullspace"]
    assert np.allclose(_line(ax, "nullspace")[:, 1], b["force_n"])
    assert ax.get_ylabel() == "force_n [N]"
    # a column only one run has: one line; none has: no file
    (ax,) = figures.overlay_figure({"hqp": a, "nullspace": b}, "tick_us").axes
    assert [x.get_label() for x in ax.get_lines()] == ["hqp"]
    paths = figures.overlay_figures({"a": a, "b": b}, tmp_path / "x", ["u_z_plus", "nothing"])
    assert [p.name for p in paths] == ["overlay_u_z_plus.png"]
    # derived: tracking error [m]
    (ax,) = figures.overlay_figure({"a": a}, "tracking_error").axes
    assert np.allclose(_line(ax, "a")[:, 1], np.sqrt(0.001**2 + 0.002**2))
    with pytest.raises(WbcError, match="no runs"):
        figures.overlay_figures({}, tmp_path)
    with pytest.raises(WbcError, match="has no time column"):
        figures.overlay_figures({"a": {"force_n": np.zeros(3)}}, tmp_path)


def test_write_figures_of_a_run(tmp_path):
    scenario = load_scenario("free_space_circle", ["duration=1"])
    result = run(scenario, progress=False)
    write_run(result, tmp_path / "run")
    for name in ("force", "path", "tracking_error"):
        assert (tmp_path / "run" / f"{name}.png").stat().st_size > 1000
    assert not (tmp_path / "run" / "switching_gains.png").exists()
    fig = figures.path_figure(result.columns, Session(scenario).scenario.spec)
    assert len(_line(fig.axes[0], "tool")) == 50


def test_a_long_line_is_drawn_as_its_envelope_with_the_same_extremes():
    """An hour at 1 kHz: the figure holds a bounded number of points, every peak still drawn."""
    n = 3_600_000
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(0)
    y = np.sin(2 * np.pi * 0.01 * t) + 0.1 * rng.standard_normal(n)
    y[1_234_567] = 50.0  # one spike of one sample
    y[2_000_000] = np.nan  # a failing tick
    te, ye = figures._envelope(t, y)
    assert len(ye) <= 2 * figures.ENVELOPE_BINS
    assert np.nanmax(ye) == 50.0 and np.nanmin(ye) == np.nanmin(y)
    assert np.all(np.diff(te) >= 0)  # still a function of time, in order
    # every bin's band is the band of its samples: the envelope's values are samples of y
    assert np.all(np.isin(ye[np.isfinite(ye)], y))
    _, short_y = figures._envelope(t[:1000], y[:1000])
    assert short_y is not None and np.array_equal(short_y, y[:1000])  # a short line unchanged
    fig = figures.force_figure({"t": t, "force_n": y, "force_n_ref": np.full(n, 15.0)})
    assert all(len(line.get_xdata()) <= 2 * figures.ENVELOPE_BINS for line in fig.axes[0].lines)
