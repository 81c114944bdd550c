"""Where the URDF is (a file, or a Python package's share folder) and the arm it describes."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from wbc.core.errors import UnknownName, WbcError
from wbc.model.robot import RobotModel, UrdfSource, _read_urdf


@dataclass(frozen=True)
class Urdf:
    """A located and read URDF.

    Attributes:
        source: where it is, as a robot YAML names it.
        path: the file [absolute].
        model: Pinocchio's model of it (every joint).
        where: how messages name it.
    """

    source: UrdfSource
    path: Path
    model: pin.Model
    where: str

    def mapping(self, robot_yaml: Path) -> dict[str, str]:
        """The ``urdf`` entry of a robot YAML written at ``robot_yaml``.

        A file is named relative to the YAML's folder (where :class:`~wbc.model.robot.RobotModel`
        looks for it); a package's URDF by the package and the path inside its share folder.
        """
        if self.source.file is None:
            return {"package": str(self.source.package), "path": str(self.source.path)}
        relative = os.path.relpath(self.path, robot_yaml.resolve().parent)
        return {"file": Path(relative).as_posix()}

    def reduced(self, locked: list[str]) -> pin.Model:
        """The model with the ``locked`` joints held at their neutral value.

        Raises:
            WbcError: an unknown joint, naming the known ones.
        """
        model = self.model
        ids = []
        for name in locked:
            if not model.existJointName(name):
                known = [n for n in model.names if n != "universe"]
                raise WbcError(f"--lock: {UnknownName('joint', name, known)}")
            ids.append(model.getJointId(name))
        return pin.buildReducedModel(model, ids, pin.neutral(model)) if ids else model


def locate(file: str | None, package: str | None, path: str | None) -> Urdf:
    """Find and read the URDF given as a file, or as ``--package DIST --path PATH``.

    Raises:
        WbcError: both or neither given, a file that is missing or not a URDF Pinocchio reads,
            a package that is not installed, a joint that wbc cannot drive (not one coordinate
            per degree of freedom: a continuous or a floating joint).
    """
    if file is None and package is None and path is not None:
        raise WbcError("--path needs --package DIST (the Python package shipping the URDF)")
    if (file is None) == (package is None):
        raise WbcError("give a URDF file, or --package DIST with --path PATH, not both")
    if package is not None and path is None:
        raise WbcError("--package needs --path PATH (the URDF inside the package's share folder)")
    if file is not None:
        source = UrdfSource(file=str(Path(file).resolve()))
        where = file
    else:
        source = UrdfSource(package=package, path=path)
        where = f"{package}:{path}"
    located, _ = RobotModel._locate_urdf(source, None, where)
    key = "urdf.file" if file is not None else "urdf.path"
    model = _read_urdf(located, where, key)
    bad = [model.names[j] for j in range(1, model.njoints) if model.nqs[j] != model.nvs[j]]
    if bad:
        raise WbcError(
            f"{where}: joints {', '.join(bad)} have more coordinates than degrees of freedom "
            "(continuous or floating joints): wbc drives revolute and prismatic joints with "
            "position limits; make them revolute with <limit lower=... upper=...> in the URDF"
        )
    if model.nv == 0:
        raise WbcError(f"{where}: the URDF has no joint to move")
    return Urdf(source, located, model, where)
