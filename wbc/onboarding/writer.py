"""The commented robot YAML of a new arm: every value with where it came from and why."""

from __future__ import annotations

import textwrap
from dataclasses import dataclass

import numpy as np

from wbc.onboarding.home import DOWN, LIMIT_MARGIN, MIN_HEIGHT, PATH_LIMIT_MARGIN, Home
from wbc.onboarding.limits import ACCELERATION_TIME, FRICTION_ERROR_MAX, JointLimits
from wbc.onboarding.tool import ToolChoice

SENSOR_NAME = "ft_sensor"
"""Name of the sensor frame written."""

TOOL_NAME = "tool"
"""Name of the tool frame written."""

SMOOTHING_VELOCITY = 0.01
"""``v_s`` of the smoothed Coulomb friction written with a URDF's friction [rad/s] (wbc's
default; a URDF has none)."""


@dataclass(frozen=True)
class Draft:
    """Everything a new robot file says.

    Attributes:
        name: the robot's name; name_from: where it came from.
        urdf: the ``urdf`` mapping; urdf_text: how the command named the URDF.
        locked: joints held fixed.
        flange: the link the sensor is mounted on.
        sensor_translation: [m] and sensor_rpy: [rad] of the sensor on the flange.
        sensor_thickness: [m].
        tool: the parsed ``--tool``.
        home: the chosen home and why.
        limits: the joint limits and friction.
        kp: [1/s^2] and kd: [1/s] of the joint servo.
        servo_radius: the servo's spectral radius at the plant step [-]; plant_dt: [s].
        implicit_joints: joints whose friction the plant steps implicitly.
    """

    name: str
    name_from: str
    urdf: dict[str, str]
    urdf_text: str
    locked: list[str]
    flange: str
    sensor_translation: np.ndarray
    sensor_rpy: np.ndarray
    sensor_thickness: float
    tool: ToolChoice
    home: Home
    limits: JointLimits
    kp: float
    kd: float
    servo_why: str
    servo_radius: float
    plant_dt: float
    implicit_joints: list[str]

    def mapping(self) -> dict:
        """The robot description as a mapping (:class:`wbc.model.robot.RobotSpec`)."""
        lim = self.limits
        out = {
            "name": self.name,
            "urdf": dict(self.urdf),
            "locked_joints": list(self.locked),
            "sensor": {
                "name": SENSOR_NAME,
                "parent": self.flange,
                "translation": _floats(np.round(self.sensor_translation, 12) + 0.0),
                "rpy": _floats(np.round(self.sensor_rpy, 12) + 0.0),
            },
            "tool": {
                "name": TOOL_NAME,
                "parent": SENSOR_NAME,
                "translation": [0.0, 0.0, float(self.tool.offset)],
                "rpy": [0.0, 0.0, 0.0],
                "shape": dict(self.tool.shape),
            },
            "home": _floats(np.round(self.home.q, 6) + 0.0),
            "limits": {
                "position_lower": _floats(lim.position_lower),
                "position_upper": _floats(lim.position_upper),
                "velocity": _floats(lim.velocity),
                "torque": _floats(lim.torque),
                "acceleration": _floats(np.round(lim.acceleration, 6)),
            },
            "joint_controller": {"kp": float(self.kp), "kd": float(self.kd)},
        }
        if lim.has_friction:
            out["friction"] = {
                "viscous": _floats(lim.written_viscous),
                "coulomb": _floats(lim.written_coulomb),
                "smoothing_velocity": SMOOTHING_VELOCITY,
            }
        return out


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, float)]


def _list(values) -> str:
    return "[" + ", ".join(repr(v) for v in values) + "]"


def _shape(shape: dict) -> str:
    return (
        "{"
        + ", ".join(f"{k}: {v!r}" if k != "kind" else f"kind: {v}" for k, v in shape.items())
        + "}"
    )


def _entry(text: str, comment: str) -> str:
    """``text   # comment``, the comment aligned when the text is short."""
    return f"{text:34s} # {comment}" if len(text) < 34 else f"{text}   # {comment}"


def _comment(text: str, indent: str = "") -> list[str]:
    """``text`` as comment lines of at most 100 characters."""
    return [
        f"{indent}# {ln}" for ln in textwrap.wrap(text, 98 - len(indent), break_on_hyphens=False)
    ]


def _circle_comment(h: Home) -> str:
    """What the check of the circle from the home found (empty without one)."""
    c = h.circle
    if c is None:
        return ""
    return (
        f" Chosen for the free-space circle (radius {c.radius * 1000:g} mm, starting here, the "
        f"tool keeping this orientation): all {c.points} points of one revolution reached, "
        f"least w along it {c.manipulability:.4f}, every joint at least {c.limit_margin:.0%} of "
        f"its range from its limits ({PATH_LIMIT_MARGIN:.0%} required), joints travelling up "
        f"to {float(np.max(c.joint_travel)):.2f} rad"
        + (
            f", the servo holding the self-motion against the friction within "
            f"{c.self_motion_error:.3g} rad ({FRICTION_ERROR_MAX:g} required)."
            if c.self_motion_error > 0
            else "."
        )
    )


def _left_out_comment(lim: JointLimits, kp: float) -> list[str]:
    """The joints whose URDF friction is not written, each with its values and why."""
    if not lim.left_out:
        return []
    i = {n: k for k, n in enumerate(lim.names)}
    viscous, coulomb = lim.friction()  # a joint is left out for its friction
    each = "; ".join(
        f"{n} (URDF damping {viscous[i[n]]:g} N m s/rad, friction {coulomb[i[n]]:g} N m: "
        f"{e:.3g} rad)"
        for n, e in lim.left_out.items()
    )
    return _comment(
        f"LEFT OUT (written as 0): the friction of {each}. The servo has no integral action: "
        f"a joint moves once kp e overcomes (M^-1)_jj times its Coulomb friction, and these need "
        f"an error e above {FRICTION_ERROR_MAX:g} rad at home (kp = {kp:g} 1/s^2), so they would "
        "stick and slip (the URDF gives the friction but not the motor's rotor inertia that "
        "carries it on the real arm). Put the values back once the arm's inertias include it."
    )


def robot_yaml(draft: Draft) -> str:
    """The commented YAML text of ``draft`` (it loads back to :meth:`Draft.mapping`)."""
    m = draft.mapping()
    h, lim, s, t = draft.home, draft.limits, m["sensor"], m["tool"]
    tx, ty, tz = (float(v) for v in h.target)
    lines = _comment(
        f"{draft.name}: written by `wbc robot init` from {draft.urdf_text}. Every value says "
        "where it came from; after an edit, check the file with `wbc validate`."
    )
    lines += [_entry(f"name: {draft.name}", draft.name_from), _entry("urdf:", "the arm's model")]
    if "file" in m["urdf"]:
        lines.append(_entry(f"  file: {m['urdf']['file']}", "the URDF, relative to this file"))
    else:
        lines += [
            _entry(f"  package: {m['urdf']['package']}", "the Python package shipping the URDF"),
            _entry(f"  path: {m['urdf']['path']}", "inside its share folder"),
        ]
    if draft.locked:
        lines.append(
            _entry(f"locked_joints: {_list(draft.locked)}", "--lock: held at the URDF's neutral")
        )
    else:
        lines.append(_entry("locked_joints: []", "every joint of the URDF moves"))
    turned = not np.allclose(draft.sensor_rpy, 0.0)
    why = (
        "turned: its Z axis leaves the flange along the last joint's axis"
        if turned
        else "the flange's Z axis is the last joint's axis, out of the flange"
    )
    tool_origin = (
        "the tool's thickness: its frame is at the face centre, Z out"
        if t["shape"]["kind"] == "flat"
        else "the ball's diameter: its frame is at the tip, Z out"
    )
    lines += [
        _entry("sensor:", "6-axis force/torque sensor, measuring frame on its top face"),
        _entry(f"  name: {s['name']}", "the sensor frame's name"),
        _entry(f"  parent: {s['parent']}", "--flange: a link after the last joint"),
        _entry(
            f"  translation: {_list(s['translation'])}",
            f"[m] its thickness {draft.sensor_thickness:g} m (--sensor-thickness), along its Z",
        ),
        _entry(f"  rpy: {_list(s['rpy'])}", f"[rad] {why}"),
        _entry("tool:", f"--tool {draft.tool.text}: {draft.tool.describe()}"),
        _entry(f"  name: {t['name']}", "the tool frame's name"),
        _entry(f"  parent: {t['parent']}", "on the sensor's top face"),
        _entry(f"  translation: {_list(t['translation'])}", f"[m] {tool_origin}"),
        _entry(f"  rpy: {_list(t['rpy'])}", "[rad] aligned with the sensor"),
        _entry(f"  shape: {_shape(t['shape'])}", "[m]"),
    ]
    lines += _comment(
        f"Home: inverse kinematics (Pinocchio) with the tool's Z axis pointing down "
        f"{_list(DOWN.tolist())} at ({tx:.4f}, {ty:.4f}, {tz:.4f}) m in front of the base (reach "
        f"{h.reach:.3f} m from the shoulder): "
        + ("one" if h.circle is not None else "the most manipulable")
        + f" of {h.candidates} solutions "
        f"({h.tried} target points x seeds, then a climb of the manipulability in the null "
        f"space), w = {h.manipulability:.4f}, smallest singular value "
        f"{h.min_singular_value:.4f} (Jacobian, linear rows over the reach), every joint at "
        f"least {h.limit_margin:.0%} of its range from its limits ({LIMIT_MARGIN:.0%} "
        f"required), the tool and the joints after the shoulder at least {MIN_HEIGHT * 100:g} cm "
        "above the base's mounting plane." + _circle_comment(h)
    )
    lines += [
        _entry(f"home: {_list(m['home'])}", f"[rad] {', '.join(lim.names)}"),
        _entry("limits:", "of each joint, in the order of home"),
        "  # position, velocity and torque: the URDF's <limit lower upper velocity effort>",
        _entry(f"  position_lower: {_list(m['limits']['position_lower'])}", "[rad] URDF"),
        _entry(f"  position_upper: {_list(m['limits']['position_upper'])}", "[rad] URDF"),
        _entry(f"  velocity: {_list(m['limits']['velocity'])}", "[rad/s] URDF"),
        _entry(f"  torque: {_list(m['limits']['torque'])}", "[N m] URDF <limit effort>"),
    ]
    lines += _comment(
        "acceleration: a URDF has none; a DEFAULT that reaches each velocity limit in "
        f"{ACCELERATION_TIME:g} s: replace it with the datasheet's",
        "  ",
    )
    lines.append(
        _entry(
            f"  acceleration: {_list(m['limits']['acceleration'])}",
            f"[rad/s^2] velocity / {ACCELERATION_TIME:g} s",
        )
    )
    lines += _comment(
        "Joint servo (computed torque, wbc.sim.joint_controller), critically damped "
        f"(kd^2 = 4 kp) at {np.sqrt(draft.kp):g} rad/s: {draft.servo_why}; spectral radius "
        f"{draft.servo_radius:.4f} at the plant step {draft.plant_dt:g} s (stable below 1: "
        f"margin {1.0 - draft.servo_radius:.4f})."
    )
    lines.append(
        _entry(f"joint_controller: {{kp: {draft.kp!r}, kd: {draft.kd!r}}}", "[1/s^2], [1/s]")
    )
    if lim.has_friction:
        stepped = (
            f"the plant steps the friction of {', '.join(draft.implicit_joints)} implicitly "
            "(stiff on a light link), the others explicitly"
            if draft.implicit_joints
            else "the plant steps it explicitly on every joint (mild at the step)"
        )
        lines += _comment(f"Friction: the URDF's <dynamics damping friction>; {stepped}.")
        lines += _left_out_comment(lim, draft.kp)
        lines += [
            _entry("friction:", "tau_f = b v + c tanh(v / v_s)"),
            _entry(f"  viscous: {_list(m['friction']['viscous'])}", "[N m s/rad] URDF damping"),
            _entry(f"  coulomb: {_list(m['friction']['coulomb'])}", "[N m] URDF friction"),
            _entry(
                f"  smoothing_velocity: {SMOOTHING_VELOCITY!r}",
                "[rad/s] v_s of tanh(v / v_s): wbc's default, a URDF has none",
            ),
        ]
    else:
        lines += _comment(
            "Friction: none. The URDF gives no <dynamics damping friction>, so none is modelled "
            "(none invented)."
        )
    return "\n".join(lines) + "\n"
