"""``timeseries.mcap``: read back with the ``mcap`` reader, every value is the Parquet file's.

A run's log is written with :func:`wbc.runs.mcap_log.write_run_mcap` beside its Parquet time series;
the reader is the ``mcap`` package's own. JSON keeps a float64 exactly (its text is the float's
shortest round-trip repr), so the values are compared for equality, NaN written as ``null``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import defaultdict

import numpy as np
import pytest

pytest.importorskip("mcap")
import jsonschema
from mcap.reader import make_reader
from scipy.spatial.transform import Rotation

from wbc.core.errors import WbcError
from wbc.core.timeseries import TimeSeries, read_parquet
from wbc.model.rpy import rotation_from_rpy
from wbc.runs.mcap_log import (
    MCAP_FILE,
    PARTS,
    TRANSFORM_TOPIC,
    quaternion_from_rpy,
    split_columns,
    write_mcap,
    write_run_mcap,
)
from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.viz.artifacts import write_run

RUNS = {"free_space_circle": 1.0, "solanes2018_obstacle_midpoint": 1.0}
"""Scenario -> duration [s]: a free-space circle and a contact with force tasks (their states)."""

EPS = np.finfo(float).eps
ROTATION_TOL = 16 * EPS
"""Largest entry difference [-] between two rotation matrices of the same angles built two ways:
a few products of sines and cosines of unit size, each rounded once (about 10 roundings)."""


@pytest.fixture(scope="module", params=sorted(RUNS))
def logged(request, tmp_path_factory):
    """A run directory written with its MCAP log; the log read back, message by message."""
    name = request.param
    scenario = load_scenario(name, [f"duration={RUNS[name]}"])
    record = run(scenario, progress=False)
    out = write_run(record, tmp_path_factory.mktemp(name) / "run", False, [write_run_mcap])
    messages = defaultdict(list)
    with open(out / MCAP_FILE, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        for _schema, channel, message in reader.iter_messages():
            messages[channel.topic].append((message.log_time, json.loads(message.data)))
    channels = {c.topic: c for c in summary.channels.values()}
    schemas = {topic: summary.schemas[c.schema_id] for topic, c in channels.items()}
    return read_parquet(out / "timeseries.parquet"), channels, schemas, messages, metadata


def _part_topics(channels):
    return [topic for topic in channels if topic != TRANSFORM_TOPIC]


def _leaves(tree, key, prefix=""):
    """Column name -> leaf of a nested message or schema (``key``: the children's key)."""
    out = {}
    for name, node in (tree if key is None else tree[key]).items():
        if isinstance(node, dict) and (key is None or node.get("type") == "object"):
            out.update(_leaves(node, key, f"{prefix}{name}."))
        else:
            out[prefix + name] = node
    return out


def test_every_column_is_on_one_channel_with_its_unit(logged):
    series, channels, schemas, _, metadata = logged
    seen: dict[str, str] = {}
    for topic in _part_topics(channels):
        assert channels[topic].message_encoding == "json"
        assert schemas[topic].encoding == "jsonschema"
        properties = _leaves(json.loads(schemas[topic].data), "properties")
        assert properties["t"]["unit"] == "s"
        for name, prop in properties.items():
            if name == "t":
                continue
            assert name not in seen, f"{name} on {seen.get(name)} and {topic}"
            seen[name] = topic
            assert prop["unit"] == series.unit(name)
            assert prop["description"].endswith(f"[{series.unit(name)}]")
    assert set(seen) == set(series) - {"t"}
    assert {p.topic for p in PARTS} >= set(_part_topics(channels))
    assert channels and "/wbc/contact_truth" in channels and "/wbc/command" in channels
    assert seen["force_n"] == "/wbc/contact_truth" and seen["force_n_ref"] == "/wbc/reference"
    assert seen["tick_us"] == seen["plant_step_us"] == "/wbc/timing"
    assert metadata["wbc"]["scenario"] in RUNS


def _types(schema):
    """Every ``type`` of a schema's properties, nested ones included."""
    for prop in schema.get("properties", {}).values():
        yield prop["type"]
        yield from _types(prop)


def test_the_schemas_use_one_json_type_per_field(logged):
    """Foxglove reads a JSON Schema's field as one type (a list of types is refused)."""
    _, channels, schemas, _, _ = logged
    for topic in channels:
        schema = json.loads(schemas[topic].data)
        assert schema["type"] == "object"
        assert set(_types(schema)) <= {"number", "integer", "string", "object"}, topic


def test_a_column_that_would_hold_another_is_refused_in_one_line(tmp_path):
    t = np.zeros(2)
    series = TimeSeries({"t": t, "gain": t, "gain.z": t}, {"t": "s", "gain": "-", "gain.z": "-"})
    with pytest.raises(WbcError, match=r"^column 'gain.z' cannot be a field of the MCAP log"):
        write_mcap(tmp_path / "clash.mcap", series)


def test_every_value_reads_back_as_in_parquet(logged):
    series, channels, schemas, messages, _ = logged
    t = series["t"]
    for topic in _part_topics(channels):
        validator = jsonschema.Draft202012Validator(json.loads(schemas[topic].data))
        rows = messages[topic]
        assert len(rows) == len(t)
        flat = []
        for log_time, row in rows:
            validator.validate(row)
            assert log_time == round(row["t"] * 1e9)
            flat.append(_leaves(row, None))
        names = _leaves(json.loads(schemas[topic].data), "properties")
        np.testing.assert_array_equal([row["t"] for row in flat], t)
        for name in names:
            values = np.array([row.get(name, np.nan) for row in flat])
            assert np.array_equal(values, series[name], equal_nan=True), name
    assert np.isnan(series["plant_step_us"][0])  # a non-finite value is left out
    assert "plant_step_us" not in messages["/wbc/timing"][0][1]
    first = messages["/wbc/tasks"][0][1]  # a dotted name is a nested field
    assert first["taskcmd_pose_tracking"]["x"] == series["taskcmd_pose_tracking.x"][0]


def test_the_tool_frame_is_a_transform_of_the_logged_pose(logged):
    series, _, schemas, messages, _ = logged
    assert schemas[TRANSFORM_TOPIC].name == "foxglove.FrameTransform"
    validator = jsonschema.Draft202012Validator(json.loads(schemas[TRANSFORM_TOPIC].data))
    rows = messages[TRANSFORM_TOPIC]
    assert len(rows) == len(series["t"])
    for k, (log_time, msg) in enumerate(rows):
        validator.validate(msg)
        assert (msg["parent_frame_id"], msg["child_frame_id"]) == ("world", "tool")
        stamp = msg["timestamp"]
        assert stamp["sec"] * 1_000_000_000 + stamp["nsec"] == log_time
        assert log_time == round(series["t"][k] * 1e9)
        p = msg["translation"]
        assert [p["x"], p["y"], p["z"]] == [series[f"tool_{a}"][k] for a in "xyz"]
        r = msg["rotation"]
        q = np.array([r["x"], r["y"], r["z"], r["w"]])
        angles = np.array([series[f"tool_{a}"][k] for a in ("roll", "pitch", "yaw")])
        assert abs(np.linalg.norm(q) - 1.0) <= 4 * EPS
        R = Rotation.from_quat(q).as_matrix()
        np.testing.assert_allclose(R, rotation_from_rpy(angles), rtol=0, atol=ROTATION_TOL)


def test_each_column_goes_to_its_part_and_the_rest_to_the_tasks():
    names = ["t", "q3", "cmd2", "res_eq_1", "tick_us", "hw_period_us", "hw_overrun", "force_n"]
    names += ["force_n_ref", "sigma_eq_z", "my_column"]
    units = {n: "-" for n in names} | {"tick_us": "us", "hw_period_us": "us"}
    series = TimeSeries({n: np.zeros(1) for n in names}, units)
    parts = {p.name: cols for p, cols in split_columns(series).items()}
    assert parts == {
        "measurement": ["q3"],
        "reference": ["force_n_ref"],
        "command": ["cmd2"],
        "solver": ["res_eq_1"],
        "hardware": ["hw_period_us", "hw_overrun"],
        "timing": ["tick_us"],
        "contact_truth": ["force_n"],
        "tasks": ["sigma_eq_z", "my_column"],
    }
    assert [p.name for p in PARTS][-1] == "tasks"


def test_the_quaternion_is_that_of_the_project_angles():
    """Against SciPy's intrinsic X-Y-Z Euler angles, which are ``Rx Ry Rz`` too."""
    rng = np.random.default_rng(25)
    angles = rng.uniform(-np.pi, np.pi, (200, 3))
    angles[:, 1] /= 2  # pitch in (-pi/2, pi/2)
    q = quaternion_from_rpy(angles)
    theirs = Rotation.from_euler("XYZ", angles).as_matrix()
    ours = Rotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=ROTATION_TOL)
    for a, R in zip(angles[:5], ours[:5], strict=True):
        np.testing.assert_allclose(R, rotation_from_rpy(a), rtol=0, atol=ROTATION_TOL)


PROBE = """
import sys
{block}
from wbc.cli.main import main
code = main(sys.argv[1:])
print("mcap loaded" if "mcap" in sys.modules else "mcap not loaded")
sys.exit(code)
"""


def _wbc(args, block=""):
    return subprocess.run(
        [sys.executable, "-c", PROBE.format(block=block), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_a_missing_mcap_package_is_one_line_before_the_run(tmp_path):
    out = tmp_path / "run"
    blocked = "sys.modules['mcap'] = None  # as if not installed"
    proc = _wbc(["run", "free_space_circle", "--mcap", "--quiet", "--out", str(out)], blocked)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [
        "error: writing timeseries.mcap needs the mcap package: pip install 'wbc[mcap]'"
    ]
    assert not out.exists()


def test_a_plain_run_neither_loads_mcap_nor_writes_the_log(tmp_path):
    out = tmp_path / "run"
    proc = _wbc(["run", "free_space_circle", "--set", "duration=0.1", "--quiet", "--out", str(out)])
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "mcap not loaded"
    assert (out / "timeseries.parquet").is_file() and not (out / MCAP_FILE).exists()
