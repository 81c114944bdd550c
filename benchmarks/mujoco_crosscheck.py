"""The compiled Pinocchio plant against MuJoCo: the cross-check of the README's Fidelity section.

Runs the main job (``solanes2018_obstacle_midpoint``) and ``free_space_circle`` on both engines
(``plant.engine: pinocchio | mujoco``, :mod:`wbc.sim.mujoco_plant`), once as declared and once
with both frictions off (the robot's joint friction and the surface's ``mu``), and the static
press (``static_press``) on both; prints a markdown table and the numbers as JSON::

    python benchmarks/mujoco_crosscheck.py [--duration S] [--json FILE] [--markdown FILE]

The engines share the rigid-body model (MuJoCo reads the same URDF; its mass matrix and bias
forces equal Pinocchio's to round-off), the servo law, the semi-implicit Euler step and the
contact law ``K_e delta + D_e rate`` (:mod:`wbc.sim.mujoco.model`). They differ in

1. the joint friction: MuJoCo's dry-friction constraint (stiction) against ``tanh(v / v_s)``;
2. the surface friction below the Coulomb bound: viscous of slope ``D_e`` in MuJoCo against
   ``mu f_n / v_eps`` (saturated above ``mu f_n / D_e`` = 15 mm/s against 1 mm/s here);
3. the contact's timing (MuJoCo's force of a step is solved at its start, the compiled plant's
   at its end: one plant step) and MuJoCo's added mass along the contact normal (1.6 % of the
   tool's effective mass).

Tolerance of a metric with the frictions as declared: the engines must differ by less than
what the two friction laws (1-2) change in it, ``|m(declared) - m(frictionless)|`` on the
compiled plant, plus the frictionless engines' own difference (3). Checks of the shared parts:
frictionless free space must agree to round-off (the same equations), and a static press must
give ``F = K_e d`` on both (to 1e-3 of F; the rest is the damping of the last creep).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from study_output import emit

from wbc.runs.runner import run
from wbc.runs.scenario import load_scenario
from wbc.runs.session import Session

SCENARIOS = ("solanes2018_obstacle_midpoint", "free_space_circle")
ENGINES = ("pinocchio", "mujoco")
METRICS = (
    ("force_rms", "N", "force RMS"),
    ("force_peak", "N", "force peak"),
    ("lateral_force_max", "N", "lateral max"),
    ("tracking_rms", "m", "tracking RMS"),
)
FRICTIONLESS = ("plant.friction=false",)
"""The overrides of the frictionless runs (with a surface, ``plant.surface.mu=0`` too)."""


def metrics_of(scenario: str, engine: str, frictionless: bool, duration: float | None) -> dict:
    """The metrics of one run, with the time of the force peak [s]."""
    overrides = [f"plant.engine={engine}"]
    if duration is not None:
        overrides.append(f"duration={duration}")
    probe = load_scenario(scenario)
    if frictionless:
        overrides += list(FRICTIONLESS)
        if probe.spec.plant.surface is not None:
            overrides.append("plant.surface.mu=0")
    record = run(load_scenario(scenario, overrides), progress=False)
    out = {key: record.metrics.get(key) for key, _, _ in METRICS}
    out["completed"] = record.metrics.get("completed")
    out["stop_reason"] = record.metrics.get("stop_reason")
    out["wall_s"] = record.wall_s
    force = np.asarray(record.columns["force_n"])
    t = np.asarray(record.columns["t"])
    out["force_peak_t_s"] = float(t[int(np.argmax(force))]) if force.size else None
    return out


def static_press(engine: str) -> dict:
    """The end of ``static_press``: the normal force against ``K_e`` times the face's depth."""
    scenario = load_scenario("static_press", [f"plant.engine={engine}"])
    session = Session(scenario)
    session.reset()
    for _ in range(session.n_ticks):
        if not session.step():
            break
    state = session.plant.state
    stiffness = scenario.spec.plant.surface.stiffness
    weights = session.sim.contact.tool.face_weights  # K_e w_i per face point
    depth = float(weights @ state.contact.penetration)
    return {
        "force_n": state.force_normal,
        "depth_m": depth,
        "k_e_times_depth_n": stiffness * depth,
        "relative_error": abs(state.force_normal - stiffness * depth) / state.force_normal,
        "stop_reason": session.stop_reason,
    }


def tolerances(results: dict, scenario: str) -> dict:
    """Per metric: the friction laws' effect on the compiled plant + the frictionless gap."""
    pin, pin_free = (
        results[scenario]["pinocchio"]["declared"],
        results[scenario]["pinocchio"]["frictionless"],
    )
    mj_free = results[scenario]["mujoco"]["frictionless"]
    out = {}
    for key, _, _ in METRICS:
        values = (pin[key], pin_free[key], mj_free[key])
        if any(v is None or not math.isfinite(v) for v in values):
            out[key] = None
            continue
        out[key] = abs(pin[key] - pin_free[key]) + abs(pin_free[key] - mj_free[key])
    return out


def _shown(value, unit: str) -> str:
    if value is None:
        return "-"
    return f"{value * 1e3:.3f} mm" if unit == "m" else f"{value:.2f} {unit}"


def markdown(results: dict, presses: dict) -> str:
    """The table of the README's Fidelity section."""
    lines = [
        "| scenario | frictions | metric | Pinocchio | MuJoCo | difference | tolerance | within |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for scenario in SCENARIOS:
        tol = tolerances(results, scenario)
        for variant in ("declared", "frictionless"):
            for key, unit, label in METRICS:
                a = results[scenario]["pinocchio"][variant][key]
                b = results[scenario]["mujoco"][variant][key]
                if a is None or b is None:
                    continue
                diff = b - a
                t = tol[key] if variant == "declared" else None
                within = "-" if t is None else ("yes" if abs(diff) <= t else "no")
                lines.append(
                    f"| {scenario} | {variant} | {label} | {_shown(a, unit)} | {_shown(b, unit)} "
                    f"| {_shown(diff, unit)} | {_shown(t, unit)} | {within} |"
                )
    for engine in ENGINES:
        p = presses[engine]
        lines.append(
            f"| static_press | declared | F vs K_e d ({engine}) | {p['force_n']:.4f} N | "
            f"{p['k_e_times_depth_n']:.4f} N | {p['relative_error']:.1e} (relative) | 1e-3 | "
            f"{'yes' if p['relative_error'] <= 1e-3 else 'no'} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the study; print the table (stderr) and the JSON (stdout)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="[s] (default: each's)")
    parser.add_argument("--json", default=None, help="write the numbers here too")
    parser.add_argument("--markdown", default=None, help="write the table here too")
    args = parser.parse_args(argv)
    results: dict = {}
    for scenario in SCENARIOS:
        results[scenario] = {}
        for engine in ENGINES:
            results[scenario][engine] = {
                variant: metrics_of(scenario, engine, variant == "frictionless", args.duration)
                for variant in ("declared", "frictionless")
            }
            print(f"{scenario} on {engine}: done", file=sys.stderr, flush=True)
    presses = {engine: static_press(engine) for engine in ENGINES}
    table = markdown(results, presses)
    print(table, file=sys.stderr)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(table + "\n")
    tol = {scenario: tolerances(results, scenario) for scenario in SCENARIOS}
    emit({"runs": results, "tolerance": tol, "static_press": presses}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
