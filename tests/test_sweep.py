"""``wbc sweep``: parsing, variants, the table, overlays and the packs' figures (Gierlak's Fig. 14,
registered in ``SWEEP_FIGURES``), parallel = serial."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wbc.cli import main as cli
from wbc.core.errors import WbcError
from wbc.papers.gierlak2021.fig14 import Fig14, write_fig14
from wbc.studies.compare import run_variants
from wbc.studies.registry import SWEEP_FIGURES
from wbc.studies.sweep import Axis, SweepError, build_variants, parse_vary

W_DELTA = "controller.stack.levels[0].tasks[0].w_delta"


def test_parse_vary_reads_yaml_values():
    axis = parse_vary(f"{W_DELTA}=0, 2500,1e4")
    assert axis.path == W_DELTA
    assert axis.values == (0, 2500, 1e4)
    assert axis.name == "w_delta"
    assert parse_vary("controller.solver=hqp,nullspace").values == ("hqp", "nullspace")
    assert parse_vary("plant.friction=true,false").values == (True, False)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("controller.rate_hz", "expected dotted.path=v1,v2"),
        ("=1,2", "the path before '=' is empty"),
        ("controller.rate_hz=", "no values after '='"),
        ("controller.rate_hz=50,,100", "an empty value between commas"),
        ("controller.rate_hz=50,50", "values repeated"),
        ("controller.rate_hz=[1, 2]", "is not valid YAML"),
        ("controller.rate_hz={a: 1}", "is not a scalar"),
    ],
)
def test_parse_vary_refuses_bad_specifications(text, message):
    with pytest.raises(SweepError, match=message):
        parse_vary(text)


def test_variants_are_the_product_of_the_axes():
    axes = [Axis("controller.rate_hz", (50, 100)), Axis(W_DELTA, (0.0, 1e4))]
    pairs = build_variants("static_press", axes, ["duration=1"])
    labels = [v.label for v, _ in pairs]
    assert labels == [
        "rate_hz=50,w_delta=0",
        "rate_hz=50,w_delta=10000",
        "rate_hz=100,w_delta=0",
        "rate_hz=100,w_delta=10000",
    ]
    variant, values = pairs[1]
    assert variant.overrides == ("duration=1", "controller.rate_hz=50", f"{W_DELTA}=10000.0")
    assert values == {"controller.rate_hz": 50, W_DELTA: 1e4}
    with pytest.raises(SweepError, match="varied twice"):
        build_variants("static_press", [axes[0], axes[0]])
    with pytest.raises(SweepError, match="at least one"):
        build_variants("static_press", [])


def test_fig14_writes_the_curves_of_every_run(tmp_path):
    t = np.arange(0.0, 2.0, 0.001)
    runs = {
        f"w_delta={w}": {"t": t, "z_d": 0.19 - 1e-3 * np.sin(t) / (1 + w), "force_en": 10.0 - w * t}
        for w in (0, 1)
    }
    runs["other"] = {"t": t, "force_n": t}  # a run without the columns is left out
    files = write_fig14(runs, tmp_path)
    assert [f.name for f in files] == ["fig14.png", "fig14.csv"]
    with (tmp_path / "fig14.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "z_d[w_delta=0]", "force_en[w_delta=0]", "z_d[w_delta=1]",
                       "force_en[w_delta=1]"]  # fmt: skip
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (200, 5)  # decimated to 100 Hz
    np.testing.assert_allclose(data[:, 0], t[::10])
    np.testing.assert_allclose(data[:, 4], 10.0 - t[::10])
    assert write_fig14({"other": runs["other"]}, tmp_path / "none") == []


def test_the_gierlak_pack_registers_fig14_for_the_sweep():
    assert SWEEP_FIGURES.get("gierlak2021_fig14") is Fig14
    assert Fig14.quantities == ("z_d", "force_en")


def test_sweep_cli_writes_table_overlays_and_fig14(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = cli.main(
        [
            "sweep",
            "gierlak2021_depression",
            "--vary",
            f"{W_DELTA}=0,10000",
            "--set",
            "duration=0.4",
            "--set",
            "controller.rate_hz=500",
            "--set",
            "plant.dt=0.002",
            "--jobs",
            "2",
            "--quantities",
            "delta,s_n",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "| w_delta=0 | 0 |" in printed and "| w_delta=10000 | 10000 |" in printed
    with (out / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["variant"] for r in rows] == ["w_delta=0", "w_delta=10000"]
    assert [float(r[W_DELTA]) for r in rows] == [0.0, 10000.0]
    assert all(r["completed"] == "True" for r in rows)
    for name in ("overlay_force_n.png", "overlay_z_d.png", "overlay_force_en.png",
                 "overlay_delta.png", "overlay_s_n.png", "fig14.png", "fig14.csv"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    for label in ("w_delta=0", "w_delta=10000"):
        assert (out / label / "metrics.json").is_file()
        assert (out / label / "timeseries.parquet").is_file()


def test_sweep_cli_refuses_bad_input(tmp_path, capsys):
    assert cli.main(["sweep", "static_press", "--vary", "x", "--out", str(tmp_path)]) == 2
    assert "--vary 'x': expected dotted.path=v1,v2" in capsys.readouterr().err
    code = cli.main(["sweep", "static_press", "--vary", "nowhere.rate=1,2", "--out", str(tmp_path)])
    assert code == 2
    assert "nowhere" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing ran


def test_parallel_runs_equal_serial_runs():
    pairs = build_variants(
        "static_press", [Axis("controller.rate_hz", (50, 100))], ["duration=0.3"]
    )
    variants = [v for v, _ in pairs]
    serial = run_variants(variants, None, jobs=1, progress=False)
    parallel = run_variants(variants, None, jobs=2, progress=False)
    for a, b in zip(serial, parallel, strict=True):
        assert a.variant.label == b.variant.label
        for key in ("force_peak", "lateral_force_max", "tracking_rms"):
            assert a.metrics[key] == b.metrics[key]
        np.testing.assert_array_equal(a.columns["force_n"], b.columns["force_n"])
    with pytest.raises(WbcError, match="jobs must be >= 1"):
        run_variants(variants, None, jobs=0)
