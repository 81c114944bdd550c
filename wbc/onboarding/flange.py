"""The flange: candidate links at the end of the arm, and the sensor's mounting on the chosen one.

A candidate is a link (a URDF link is a Pinocchio ``BODY`` frame) carried by a *leaf* joint, a
moving joint that no other moving joint follows: the links after the last joint of each chain.
The sensor's Z axis must leave the flange along the last joint's axis (the tool then turns about
its own Z axis with that joint). When the chosen link's Z axis is not that axis, the sensor frame
is turned so that it is, pointing away from the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.core.errors import WbcError

ALIGNED_COS = 1.0 - 1e-9
"""``|cos|`` above which two axes are taken as parallel [-]."""


@dataclass(frozen=True)
class FlangeCandidate:
    """A link after the last joint of a chain.

    Attributes:
        link: the link's name.
        joint: the leaf joint carrying it.
        distance: distance of the link's origin from the joint's origin [m].
        z_along_axis: whether the link's Z axis leaves it along the joint's axis, outwards.
    """

    link: str
    joint: str
    distance: float
    z_along_axis: bool


class FlangeNotGiven(WbcError):
    """``--flange`` is missing: the message lists the candidates.

    Attributes:
        candidates: the candidate links.
        leaves: the leaf joints carrying them.
    """

    def __init__(self, candidates: list[FlangeCandidate], leaves: list[str]):
        self.candidates, self.leaves = candidates, leaves
        lines = ["--flange is missing: the links after the last joint of the arm are"]
        for c in candidates:
            axis = "Z out along the joint axis" if c.z_along_axis else "Z not along the joint axis"
            lines.append(
                f"  {c.link:30s} on joint {c.joint}, {c.distance * 1000:.1f} mm from it, {axis}"
            )
        lines.append("choose one with --flange LINK (the sensor is turned to the joint axis)")
        if leaves:
            lines.append(
                f"is a last joint ({', '.join(leaves)}) a gripper's or a finger's? lock it with "
                "--lock JOINT: the links before it become candidates"
            )
        super().__init__("\n".join(lines))


def _joint_axis(model: pin.Model, joint: int) -> np.ndarray | None:
    """The axis of a one-dimensional revolute or prismatic joint in its own frame, or None."""
    short = model.joints[joint].shortname()
    for suffix, axis in (("X", (1.0, 0, 0)), ("Y", (0, 1.0, 0)), ("Z", (0, 0, 1.0))):
        if short in (f"JointModelR{suffix}", f"JointModelP{suffix}"):
            return np.array(axis)
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return np.array(model.joints[joint].extract().axis, dtype=float)
    return None


def mounting(model: pin.Model, link: str) -> tuple[np.ndarray, np.ndarray]:
    """How the sensor sits on ``link``: ``(R, axis)``.

    ``R`` [-] rotates the link's frame onto the sensor's; ``axis`` is the outward direction of
    the last joint's axis in the link's frame (the sensor's Z axis).

    The outward sign is that of the link's offset from the joint along the axis, or else that of
    the joint's offset from its parent joint (at the neutral configuration), else ``+``.

    Raises:
        WbcError: the link carries no one-dimensional joint axis (a fixed link of the base...).
    """
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    joint = frame.parentJoint
    axis_joint = _joint_axis(model, joint) if joint > 0 else None
    if axis_joint is None:
        raise WbcError(f"link {link!r} does not follow a revolute or prismatic joint")
    offset_link = frame.placement.translation @ axis_joint
    offset_joint = model.jointPlacements[joint].translation
    # the joint's offset from its parent, in the joint's frame
    offset_parent = (model.jointPlacements[joint].rotation.T @ offset_joint) @ axis_joint
    sign = 1.0
    if abs(offset_link) > 1e-3:
        sign = np.sign(offset_link)
    elif abs(offset_parent) > 1e-3:
        sign = np.sign(offset_parent)
    axis_link = frame.placement.rotation.T @ (sign * axis_joint)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ axis_link)
    if c >= ALIGNED_COS:
        return np.eye(3), axis_link
    if c <= -ALIGNED_COS:  # half a turn about X
        return np.diag([1.0, -1.0, -1.0]), axis_link
    k = np.cross(z, axis_link)
    k /= np.linalg.norm(k)
    return pin.exp3(k * np.arccos(np.clip(c, -1.0, 1.0))), axis_link


def candidates(model: pin.Model) -> tuple[list[FlangeCandidate], list[str]]:
    """The candidate flange links and the leaf joints that carry them.

    Returns:
        ``(candidates, leaf joints)``, in the URDF's order.
    """
    has_child = {int(model.parents[j]) for j in range(1, model.njoints)}
    leaves = [j for j in range(1, model.njoints) if j not in has_child]
    names = [f.name for f in model.frames]
    out = []
    for f in model.frames:
        if f.type != pin.FrameType.BODY or f.parentJoint not in leaves:
            continue
        if names.count(f.name) > 1:  # a frame of that name is ambiguous as a parent
            continue
        try:
            R, _ = mounting(model, f.name)
        except WbcError:
            continue
        out.append(
            FlangeCandidate(
                link=f.name,
                joint=model.names[f.parentJoint],
                distance=float(np.linalg.norm(f.placement.translation)),
                z_along_axis=bool(np.allclose(R, np.eye(3))),
            )
        )
    return out, [model.names[j] for j in leaves]
