"""``wbc robot init``: a robot file for a new arm from its URDF, checked on the free-space circle.

Steps: find the URDF (a file, or ``--package DIST --path PATH``); without ``--flange``, list the
candidate flange links and stop (exit 2); mount the sensor and the ``--tool`` on the flange; find
a home with the tool pointing down that lets the tool go round the free-space circle
(:mod:`wbc.onboarding.home`); take the limits and friction from the URDF, with commented defaults
for what it lacks (:mod:`wbc.onboarding.limits`); check the plant's stability margin; write the
commented file (:mod:`wbc.onboarding.writer`), creating its folder, read it back as ``wbc
validate`` does, and run the free-space circle over its full length with every solver
(:mod:`wbc.onboarding.check`).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.core.defaults import DEFAULT_TOOL, SENSOR_THICKNESS
from wbc.core.errors import UnknownName, WbcError
from wbc.core.exit_codes import EXIT_OK, EXIT_SAFETY_STOP
from wbc.core.spec import load_yaml, validate
from wbc.model.robot import RobotModel, RobotSpec
from wbc.onboarding.check import (
    CIRCLE_SCENARIO,
    Tracking,
    circle,
    circle_radius,
    plant_step,
    stability,
    tolerance,
)
from wbc.onboarding.flange import FlangeNotGiven, candidates, mounting
from wbc.onboarding.home import find_home
from wbc.onboarding.limits import from_urdf, servo_gains, sticking_joints
from wbc.onboarding.source import locate
from wbc.onboarding.tool import parse_tool
from wbc.onboarding.writer import Draft, robot_yaml


@dataclass(frozen=True)
class InitResult:
    """What ``wbc robot init`` wrote and measured.

    Attributes:
        path: the robot file written.
        draft: its contents.
        robot: the robot read back from it.
        tracking: the circle runs (empty with ``circle_duration = 0``).
        tolerance: the largest tool position error of a run that passes [m].
    """

    path: Path
    draft: Draft
    robot: RobotModel
    tracking: list[Tracking]
    tolerance: float = 0.0

    def failures(self) -> list[str]:
        """``solver: why`` for every circle run that fails the check."""
        out = []
        for t in self.tracking:
            why = t.failure(self.tolerance)
            if why is not None:
                out.append(f"{t.solver}: {why}")
        return out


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
    circle_duration: float | None = None,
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
        force: overwrite an existing file (without it an existing file is never touched).
        circle_duration: time of each circle run [s]; None runs the scenario's full length
            (what ``wbc run free_space_circle`` runs); 0 skips them.
        solvers: the solvers of the circle runs (default: every registered one).
        seed: seed of the home search.

    Raises:
        WbcError: bad input (the message names the option and the cause); FlangeNotGiven lists
            the candidate flange links.
    """
    choice = parse_tool(tool)
    if not (np.isfinite(sensor_thickness) and 0.0 <= sensor_thickness <= 0.5):
        raise WbcError(f"--sensor-thickness must be in [0, 0.5] m, got {sensor_thickness!r}")
    if circle_duration is not None and not (np.isfinite(circle_duration) and circle_duration >= 0):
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
    _check_target(target, force)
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
    robot = _robot(_draft(draft_args, middle, dt).mapping(), target)
    home = find_home(robot, seed, circle_radius())
    # the friction the servo cannot overcome at that home is left out
    draft_args["limits"] = sticking_joints(limits, robot.model, home.q, kp)
    robot = _robot(_draft(draft_args, home.q, dt).mapping(), target)
    margins = stability(robot, dt)
    draft = Draft(**draft_args, home=home, servo_radius=margins.servo_radius, plant_dt=dt,
                  implicit_joints=margins.implicit_joints)  # fmt: skip
    _write(target, robot_yaml(draft), force)
    # read back as `wbc validate` reads a robot file
    written = RobotModel(validate(RobotSpec, load_yaml(target), target), target.resolve())
    tracking = circle(target, circle_duration, solvers) if circle_duration != 0 else []
    return InitResult(target, draft, written, tracking, tolerance())


def _check_target(target: Path, force: bool) -> None:
    """Refuse an ``--out`` that exists (without ``--force``), is a folder, or sits below a file.

    Missing folders are created when the file is written, after every check has passed.
    """
    if target.is_dir():
        raise WbcError(f"--out {target}: is a folder: give a file name, e.g. {target / 'arm.yaml'}")
    if (target.exists() or target.is_symlink()) and not force:
        raise WbcError(f"{target} exists: give another --out, or --force to overwrite it")
    for parent in [target.parent, *target.parent.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise WbcError(f"--out {target}: {parent} is a file, not a folder")
            break


def _write(target: Path, text: str, force: bool) -> None:
    """Write ``text`` to ``target``, creating its folders.

    Without ``force`` the file is created only if it does not exist (checked as it is opened,
    so a file that appeared meanwhile is kept); with ``force`` the new text replaces the old
    file in one rename, so an interrupted write leaves the old file whole.
    """
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if not force:
            with open(target, "x", encoding="utf-8") as f:
                f.write(text)
            return
        partial = target.with_name(f".{target.name}.writing-{os.getpid()}")
        try:
            partial.write_text(text, encoding="utf-8")
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    except FileExistsError:
        raise WbcError(f"{target} exists: give another --out, or --force to overwrite it") from None
    except OSError as exc:
        raise WbcError(f"--out {target}: cannot write it: {exc.strerror or exc}") from exc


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
        "  friction: " + _friction_text(d),
        f"  servo kp {d.kp:g} 1/s^2, kd {d.kd:g} 1/s: spectral radius {d.servo_radius:.4f} at "
        f"dt {d.plant_dt:g} s (margin {1 - d.servo_radius:.4f})",
    ]
    if h.circle is not None:
        c = h.circle
        lines.append(
            f"  the circle from home (radius {c.radius * 1000:g} mm): {c.points} points reached, "
            f"least manipulability {c.manipulability:.4f}, joints >= {c.limit_margin:.0%} of "
            f"their range from the limits"
        )
    for joint, error in d.limits.left_out.items():
        lines.append(
            f"  friction of {joint} LEFT OUT: the servo would need {error:.3g} rad of error to "
            "overcome it (see the file's comment)"
        )
    if result.tracking:
        lines.append(f"free-space circle ({CIRCLE_SCENARIO}), tool position and angle error:")
        lines.append(f"  {'solver':10s} {'time [s]':>9s} {'rms [mm]':>9s} {'max [mm]':>9s} "
                     f"{'max [deg]':>9s}")  # fmt: skip
        for t in result.tracking:
            stop = f"  stopped: {t.stop}" if t.stop else ""
            lines.append(f"  {t.solver:10s} {t.duration:9.2f} {t.rms * 1000:9.3f} "
                         f"{t.max * 1000:9.3f} {np.degrees(t.angle_max):9.3f}{stop}")  # fmt: skip
    return "\n".join(lines)


def _friction_text(d: Draft) -> str:
    if not d.limits.has_friction:
        return "none (the URDF has none)"
    if not d.limits.left_out:
        return "from the URDF"
    return f"from the URDF, except on {', '.join(d.limits.left_out)} (left out, below)"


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
    for line in result.failures():
        print(f"warning: the free-space circle fails with {line}: check the home and the gains",
              file=sys.stderr)  # fmt: skip
    if any(t.stop for t in result.tracking):
        return EXIT_SAFETY_STOP
    return EXIT_OK
