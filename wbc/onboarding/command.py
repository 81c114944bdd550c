"""``wbc robot init``: a robot file for a new arm from its URDF, checked on the free-space circle.

Steps: find the URDF (a file, or ``--package DIST --path PATH``); without ``--flange``, list the
candidate flange links and stop (exit 2); mount the sensor and the ``--tool`` on the flange; find
a home with the tool pointing down (:mod:`wbc.onboarding.home`); take the limits and friction from
the URDF, with commented defaults for what it lacks (:mod:`wbc.onboarding.limits`); check the
plant's stability margin; write the commented file (:mod:`wbc.onboarding.writer`), read it back
as ``wbc validate`` does, and run the free-space circle with every solver
(:mod:`wbc.onboarding.check`).
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.errors import UnknownName, WbcError
from wbc.exit_codes import EXIT_OK, EXIT_SAFETY_STOP
from wbc.onboarding.check import CIRCLE_SCENARIO, Tracking, circle, plant_step, stability
from wbc.onboarding.flange import FlangeNotGiven, candidates, mounting
from wbc.onboarding.home import find_home
from wbc.onboarding.limits import from_urdf, servo_gains
from wbc.onboarding.source import locate
from wbc.onboarding.tool import parse_tool
from wbc.onboarding.writer import Draft, robot_yaml
from wbc.robot import RobotModel, RobotSpec
from wbc.spec import load_yaml, validate

SENSOR_THICKNESS = 0.035
"""Default sensor thickness [m] (that of the bundled robots' sensor)."""

DEFAULT_TOOL = "flat:0.043x0.043x0.010"
"""Default ``--tool``: Solanes et al.'s 43 x 43 x 10 mm flat tool."""

CIRCLE_DURATION = 3.0
"""Default time the new robot runs the free-space circle per solver [s]."""

TOLERANCE = 0.002
"""Largest tool position error of the circle runs that passes [m]."""


@dataclass(frozen=True)
class InitResult:
    """What ``wbc robot init`` wrote and measured.

    Attributes:
        path: the robot file written.
        draft: its contents.
        robot: the robot read back from it.
        tracking: the circle runs (empty with ``circle_duration = 0``).
    """

    path: Path
    draft: Draft
    robot: RobotModel
    tracking: list[Tracking]


def _name(text: str) -> str:
    name = re.sub(r"[^a-z0-9_]+", "_", text.lower()).strip("_")
    return name or "robot"


def init_robot(
    urdf: str | None = None,
    package: str | None = None,
    path: str | None = None,
    flange: str | None = None,
    tool: str = DEFAULT_TOOL,
    lock: list[str] | None = None,
    name: str | None = None,
    out: str | Path | None = None,
    sensor_thickness: float = SENSOR_THICKNESS,
    force: bool = False,
    circle_duration: float = CIRCLE_DURATION,
    solvers: list[str] | None = None,
    seed: int = 0,
) -> InitResult:
    """Write a robot file for an arm and check it (module docstring).

    Args:
        urdf: a URDF file; or ``package`` (a distribution) and ``path`` in its share folder.
        package: see ``urdf``.
        path: see ``urdf``.
        flange: the link the sensor is mounted on; None lists the candidates (FlangeNotGiven).
        tool: ``flat:SXxSYxT`` or ``ball:R`` [m].
        lock: joints held at their neutral value (a gripper's).
        name: the robot's name (default: the URDF's, made a plain identifier).
        out: the file to write (default ``NAME.yaml`` in the current folder).
        sensor_thickness: [m].
        force: overwrite an existing file.
        circle_duration: time of each circle run [s]; 0 skips them.
        solvers: the solvers of the circle runs (default: every registered one).
        seed: seed of the home search.

    Raises:
        WbcError: bad input (the message names the option and the cause); FlangeNotGiven lists
            the candidate flange links.
    """
    choice = parse_tool(tool)
    if not (np.isfinite(sensor_thickness) and 0.0 <= sensor_thickness <= 0.5):
        raise WbcError(f"--sensor-thickness must be in [0, 0.5] m, got {sensor_thickness!r}")
    if not (np.isfinite(circle_duration) and circle_duration >= 0):
        raise WbcError(f"--circle-duration must be >= 0 s, got {circle_duration!r}")
    source = locate(urdf, package, path)
    locked = list(lock or [])
    model = source.reduced(locked)
    found, leaves = candidates(model)
    if flange is None:
        raise FlangeNotGiven(found, leaves)
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    if flange not in links:
        raise WbcError(f"--flange: {UnknownName('link', flange, links)}")
    if [f.name for f in model.frames].count(flange) > 1:
        raise WbcError(
            f"--flange: link {flange!r} shares its name with another frame of the URDF (a "
            "joint's), so a frame cannot name it as its parent: choose another link"
        )
    rotation, axis = mounting(model, flange)
    robot_name = _name(name) if name is not None else _name(model.name or Path(source.path).stem)
    name_from = "--name" if name is not None else "the URDF's <robot name>"
    target = Path(out) if out is not None else Path(f"{robot_name}.yaml")
    if target.exists() and not force:
        raise WbcError(f"{target} exists: give another --out, or --force to overwrite it")
    if not target.parent.is_dir():
        raise WbcError(f"--out: the folder {target.parent} does not exist")
    limits = from_urdf(model, source.where)
    dt = plant_step()
    kp, kd, servo_why = servo_gains(dt, limits.has_friction)
    draft_args: dict[str, Any] = dict(
        name=robot_name,
        name_from=name_from,
        urdf=source.mapping(target),
        urdf_text=(source.where if package is None else f"--package {package} --path {path}"),
        locked=locked,
        flange=flange,
        sensor_translation=sensor_thickness * axis,
        sensor_rpy=pin.rpy.matrixToRpy(rotation),
        sensor_thickness=sensor_thickness,
        tool=choice,
        limits=limits,
        kp=kp,
        kd=kd,
        servo_why=servo_why,
    )
    # a first robot with the home in the middle of the ranges: the home search needs its frames
    middle = 0.5 * (limits.position_lower + limits.position_upper)
    provisional = _draft(draft_args, middle, dt)
    robot = _robot(provisional.mapping(), target)
    home = find_home(robot, seed)
    robot = _robot(_draft(draft_args, home.q, dt).mapping(), target)
    margins = stability(robot, dt)
    draft = Draft(**draft_args, home=home, servo_radius=margins.servo_radius, plant_dt=dt,
                  implicit_joints=margins.implicit_joints)  # fmt: skip
    target.write_text(robot_yaml(draft), encoding="utf-8")
    # read back as `wbc validate` reads a robot file
    written = RobotModel(validate(RobotSpec, load_yaml(target), target), target.resolve())
    tracking = circle(target, circle_duration, solvers) if circle_duration > 0 else []
    return InitResult(target, draft, written, tracking)


def _draft(args: dict[str, Any], q: np.ndarray, dt: float) -> Draft:
    from wbc.onboarding.home import Home

    home = Home(np.asarray(q, float), np.zeros(3), 0.0, np.zeros(3), 0.0, 0.0, 0.0, 0, 0)
    return Draft(**args, home=home, servo_radius=0.0, plant_dt=dt, implicit_joints=[])


def _robot(mapping: dict, target: Path) -> RobotModel:
    return RobotModel(validate(RobotSpec, mapping, target), target.resolve())


def report(result: InitResult) -> str:
    """What was chosen and measured, as printed by ``wbc robot init``."""
    d, h = result.draft, result.draft.home
    lines = [
        f"wrote {result.path}",
        f"  flange {d.flange}; sensor {d.sensor_thickness * 1000:g} mm; {d.tool.describe()}",
        f"  home [rad] {np.array2string(np.round(h.q, 4), separator=', ')}: tool Z down at "
        f"({h.target[0]:.3f}, {h.target[1]:.3f}, {h.target[2]:.3f}) m, manipulability "
        f"{h.manipulability:.4f}, joints >= {h.limit_margin:.0%} of their range from the limits",
        "  limits: position, velocity, torque from the URDF; acceleration a default",
        "  friction: " + ("from the URDF" if d.limits.has_friction else "none (the URDF has none)"),
        f"  servo kp {d.kp:g} 1/s^2, kd {d.kd:g} 1/s: spectral radius {d.servo_radius:.4f} at "
        f"dt {d.plant_dt:g} s (margin {1 - d.servo_radius:.4f})",
    ]
    if result.tracking:
        lines.append(f"free-space circle ({CIRCLE_SCENARIO}), tool position error:")
        lines.append(f"  {'solver':10s} {'time [s]':>9s} {'rms [mm]':>9s} {'max [mm]':>9s}")
        for t in result.tracking:
            stop = f"  stopped: {t.stop}" if t.stop else ""
            lines.append(f"  {t.solver:10s} {t.duration:9.2f} {t.rms * 1000:9.3f} "
                         f"{t.max * 1000:9.3f}{stop}")  # fmt: skip
    return "\n".join(lines)


def _cmd_init(args: argparse.Namespace) -> int:
    result = init_robot(
        urdf=args.urdf,
        package=args.package,
        path=args.path,
        flange=args.flange,
        tool=args.tool,
        lock=args.lock,
        name=args.name,
        out=args.out,
        sensor_thickness=args.sensor_thickness,
        force=args.force,
        circle_duration=args.circle_duration,
    )
    print(report(result))
    if any(t.stop for t in result.tracking):
        return EXIT_SAFETY_STOP
    worst = max((t.max for t in result.tracking), default=0.0)
    if worst > TOLERANCE:
        print(f"warning: the circle's error reached {worst * 1000:.2f} mm (above "
              f"{TOLERANCE * 1000:g} mm): check the home and the gains")  # fmt: skip
    return EXIT_OK


def add_parser(sub: Any) -> None:
    """Register ``wbc robot init`` on the sub-parsers of ``wbc``."""
    r = sub.add_parser("robot", help="robot descriptions: `wbc robot init` for a new arm")
    rs = r.add_subparsers(dest="robot_command", required=True)
    i = rs.add_parser(
        "init",
        help="write a robot file from a URDF and check it on the free-space circle",
        description="Write a commented robot file for an arm from its URDF (a file, or --package "
        "and --path): the sensor and tool on --flange, a home with the tool pointing down, the "
        "URDF's limits and friction; then check it on the free-space circle with every solver.",
    )
    i.add_argument("urdf", nargs="?", default=None, help="URDF file (or --package and --path)")
    i.add_argument(
        "--package", help="Python distribution shipping the URDF, e.g. example-robot-data"
    )
    i.add_argument("--path", help="the URDF's path inside the package's share folder")
    i.add_argument("--flange", help="link the sensor is mounted on (missing: list the candidates)")
    i.add_argument("--tool", default=DEFAULT_TOOL,
                   help="flat:SIZE_XxSIZE_YxTHICKNESS or ball:RADIUS, in metres "
                   f"(default {DEFAULT_TOOL})")  # fmt: skip
    i.add_argument("--lock", action="append", default=[], metavar="JOINT",
                   help="hold a joint (a gripper's) at its neutral value; repeatable")  # fmt: skip
    i.add_argument("--name", help="robot name (default: the URDF's)")
    i.add_argument("--out", help="file to write (default NAME.yaml)")
    i.add_argument("--sensor-thickness", type=float, default=SENSOR_THICKNESS,
                   help=f"[m] default {SENSOR_THICKNESS:g}")  # fmt: skip
    i.add_argument("--force", action="store_true", help="overwrite an existing file")
    i.add_argument("--circle-duration", type=float, default=CIRCLE_DURATION,
                   help=f"[s] of each solver's circle run; 0 skips them (default "
                   f"{CIRCLE_DURATION:g})")  # fmt: skip
    i.set_defaults(func=_cmd_init)
