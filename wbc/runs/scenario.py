"""Scenario YAML: schema (pydantic), loading, command-line overrides, and building the parts.

A scenario names a robot, a stack (a name in ``tasks/``, a path, or inline), the plant, the
references, the duration and the controller rate and solver. Every error names the file, the
dotted path inside it and what was expected.
"""

from __future__ import annotations

import contextlib
import copy
import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator

from wbc.bundled import bundled_names
from wbc.control.assembly import ControllerSpec, load_stack_mapping
from wbc.control.references import CircleSpec, ReferenceSpec
from wbc.control.stack import StackSpec
from wbc.core.errors import (
    MAX_PATH,
    OverrideError,
    ScenarioError,
    UnknownName,
    WbcError,
    closest,
    placed,
)
from wbc.core.safe_yaml import excerpt, parse_yaml
from wbc.core.spec import (
    MIN_TIME,
    Spec,
    format_location,
    is_bundled_name,
    load_yaml,
    number_error,
    resolve_named_file,
    validate,
)
from wbc.core.timing import control_period, plant_steps_per_period
from wbc.model.servos import ServoSpec
from wbc.sim.actuation import CommandDelaySpec
from wbc.sim.obstacle import ObstacleSpec
from wbc.sim.sensor import SensorSpec
from wbc.sim.surface import SurfaceSpec

MIN_PLANT_DT = MIN_TIME
"""Shortest plant step [s]: a microsecond, a thousand times finer than the bundled scenarios
(:data:`wbc.core.spec.MIN_TIME`, the shortest time of any declaration)."""
MAX_PLANT_STEPS = 100_000_000
"""Most plant steps of one run (``duration / plant.dt``), and of one control period: 1e8 steps
are about 28 simulated hours at the default 1 ms, and hours of computing; a longer run is an
error in the duration or the step, not a study."""
MAX_CONTROL_TICKS = 10_000_000
"""Most control ticks of one run (``duration * controller.rate_hz``): each is a row of the time
series, kept in memory (1e7 rows of a hundred columns are 8 GB)."""
FILE_KEYS = ("extends", "overrides")
"""Keys of a scenario file that are resolved before it is validated."""
MAX_OBSTACLES = 100
MAX_PACKS = 20
"""Most pack folders a scenario names."""
"""Most obstacles of a scenario (each adds contact points to every plant step)."""


class ModelErrorSpec(Spec):
    """The controller's model differs from the plant's (robustness studies)."""

    jacobian_error: float = Field(
        0.0, ge=0, lt=1, description="j_e: elementwise relative error of J_n (Solanes 7.4) [-]"
    )
    jacobian_sign_seed: int = Field(
        0, ge=0, description="seed of the +-1 sign pattern of the error"
    )
    jacobian_error_pattern: Literal["signs", "uniform"] = Field(
        "signs",
        description="signs: J_n o (1 + j_e S), S the +-1 pattern of jacobian_sign_seed; "
        "uniform: (1 - j_e) J_n, every entry scaled alike (the seed unused)",
    )
    inertia_scale: float = Field(1.0, gt=0, description="controller's masses and inertias x this")


class DisturbanceSpec(Spec):
    """Bounded external joint torques (Gierlak's Psi): ``a_j sin(2 pi f t + phi_j)``."""

    amplitude: list[float] | float = Field(0.0, description="a_j [N m], per joint or one value")
    frequency: float = Field(0.5, ge=0, description="f [Hz]")


class SafetySpec(Spec):
    """Limits of the cell: crossing one stops the run with a recorded reason."""

    max_normal_force: float = Field(100.0, gt=0, description="true normal contact force [N]")
    max_lateral_force: float = Field(60.0, gt=0, description="true |F_xy| in the tool frame [N]")


class PlantSpec(Spec):
    """The simulated world."""

    engine: Literal["pinocchio", "mujoco"] = Field(
        "pinocchio",
        description="the plant's dynamics: pinocchio (the compiled plant) or mujoco (the same "
        "robot, servo, surface and obstacles in MuJoCo, a cross-check; pip install 'wbc[mujoco]')",
    )
    dt: float = Field(0.001, ge=MIN_PLANT_DT, le=0.01, description="integration step [s]")
    friction: bool = Field(True, description="apply the robot's joint friction")
    surface: SurfaceSpec | None = Field(None, description="the contact surface; none: free space")
    obstacles: list[ObstacleSpec] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    sensor: SensorSpec = Field(default_factory=SensorSpec, description="force/torque sensor")
    model_error: ModelErrorSpec = ModelErrorSpec()
    disturbance: DisturbanceSpec = DisturbanceSpec()
    safety: SafetySpec = SafetySpec()
    servo: ServoSpec | None = Field(
        None, description="the arm's servo model for this scenario; none: the robot's own"
    )
    command_delay: CommandDelaySpec = Field(
        default_factory=CommandDelaySpec, description="latency of the command (actuation)"
    )

    @field_validator("sensor")
    @classmethod
    def _cutoff_below_nyquist(cls, sensor: SensorSpec, info: ValidationInfo) -> SensorSpec:
        dt = info.data.get("dt")
        if dt is not None and sensor.cutoff_hz is not None and sensor.cutoff_hz > 0.5 / dt:
            raise ValueError(
                f"cutoff_hz {sensor.cutoff_hz:g} Hz is above the Nyquist rate of the plant step, "
                f"1/(2 dt) = {0.5 / dt:g} Hz, where the filter no longer filters; null disables it"
            )
        return sensor

    @model_validator(mode="after")
    def _obstacles_need_surface(self) -> PlantSpec:
        if self.obstacles and self.surface is None:
            raise ValueError("obstacles stand on a surface: declare plant.surface")
        return self


class InitialSpec(Spec):
    """Initial state; defaults to the robot's home configuration at rest."""

    q: list[float] | None = Field(None, description="[rad]")


class MetricsSpec(Spec):
    """Windows of the metrics."""

    tracking_start: float = Field(0.0, ge=0, description="[s] tracking_rms counts from here")
    contact_start: float | None = Field(
        None,
        ge=0,
        description="[s] force metrics count from here; default: when the normal force first "
        "reaches 90 % of its reference (the end of the approach)",
    )
    lateral_limit: float | None = Field(
        None,
        gt=0,
        description="[N] F_max of limit_excess_max; default: f_max of the stack's force_limit",
    )


class ScenarioSpec(Spec):
    """A scenario (``scenarios/*.yaml``)."""

    name: str
    description: str = ""
    robot: str = Field(description="bundled robot name or robot YAML path")
    duration: float = Field(gt=0, description="[s]")
    seed: int = Field(0, ge=0, description="seed of the sensor noise and the disturbance phases")
    plant: PlantSpec = PlantSpec()
    controller: ControllerSpec
    initial: InitialSpec = InitialSpec()
    references: dict[str, ReferenceSpec] = Field(default_factory=dict)
    metrics: MetricsSpec = MetricsSpec()
    packs: list[str] = Field(
        default_factory=list,
        max_length=MAX_PACKS,
        description="pack folders (tasks, updaters, figures... of one's own, see "
        "wbc.core.packs), relative to the file; loaded before the rest is validated",
    )

    @model_validator(mode="after")
    def _rates(self) -> ScenarioSpec:
        rate, dt = self.controller.rate_hz, self.plant.dt
        period = control_period(rate)  # [s], maybe inf for a denormal rate: refused below
        ratio = period / dt
        if not ratio <= MAX_PLANT_STEPS:
            raise ValueError(
                f"the control period 1/{rate:g} Hz is {ratio:.3g} plant steps of {dt:g} s, more "
                f"than {MAX_PLANT_STEPS:.0e}"
            )
        steps = plant_steps_per_period(rate, dt)
        ticks = self.duration / period
        if not ticks * steps <= MAX_PLANT_STEPS:
            raise ValueError(
                f"duration {self.duration:g} s is {ticks * steps:.3g} plant steps of "
                f"{dt:g} s, more than {MAX_PLANT_STEPS:.0e}: shorten it or lengthen plant.dt"
            )
        if not ticks <= MAX_CONTROL_TICKS:
            raise ValueError(
                f"duration {self.duration:g} s is {ticks:.3g} control ticks at {rate:g} Hz, more "
                f"than {MAX_CONTROL_TICKS:.0e}: shorten it or lower controller.rate_hz"
            )
        if round(ticks) < 1:
            raise ValueError(
                f"duration {self.duration:g} s rounds to no control period of {period:g} s: "
                "the run would have no control tick"
            )
        for name, ref in self.references.items():
            if isinstance(ref, CircleSpec) and ref.period < 2.0 * period:
                raise number_error(
                    ("references", name, "period"),
                    f"{ref.period!r} s is shorter than two control periods (2/{rate:g} Hz = "
                    f"{2.0 * period:g} s): sampled at {rate:g} Hz the circle is aliased",
                )
        return self

    @property
    def plant_steps_per_tick(self) -> int:
        """Plant steps in one control period (:func:`wbc.core.timing.plant_steps_per_period`)."""
        return plant_steps_per_period(self.controller.rate_hz, self.plant.dt)

    @property
    def n_ticks(self) -> int:
        """Control ticks in the duration."""
        return round(self.duration / self.controller.period_s)


class Scenario:
    """A validated scenario with its stack resolved inline.

    Attributes:
        spec: the validated scenario.
        stack: the validated stack.
        file: where it came from.
        stack_file: where the stack came from (the scenario file if inline).
        raw: the resolved mapping (stack inlined, overrides applied), for reproducibility.
    """

    def __init__(self, spec: ScenarioSpec, stack: StackSpec, file: str, stack_file: str, raw):
        self.spec = spec
        self.stack = stack
        self.file = file
        self.stack_file = stack_file
        self.raw = raw

    @property
    def name(self) -> str:
        """Scenario name."""
        return self.spec.name

    def to_yaml(self) -> str:
        """The resolved scenario as YAML."""
        return yaml.safe_dump(self.raw, sort_keys=False)


_INDEX = re.compile(r"^(?P<key>[^\[\]]+)((\[(?P<idx>-?\d+)\])*)$")
MAX_FLAG_VALUE = 40
"""Longest value of a ``--set`` flag shown in a message [characters]; longer ones are cut."""


def set_flag(assignment: str) -> str:
    """The ``--set`` flag of an assignment as a message shows it (a long value cut)."""
    path, sep, value = assignment.partition("=")
    if len(value) > MAX_FLAG_VALUE:
        value = value[: MAX_FLAG_VALUE - 3] + "..."
    return f"--set {excerpt(path, MAX_PATH, quote=False)}{sep}{value}"


def _split_path(path: str, flag: str = "") -> list[str | int]:
    parts: list[str | int] = []
    for token in path.split("."):
        m = _INDEX.match(token)
        if not m:
            cause = f"cannot parse path segment {excerpt(token)}"
            raise OverrideError(flag or set_flag(path), "", cause, structural=True)
        parts.append(m.group("key"))
        parts += [int(i) for i in re.findall(r"\[(-?\d+)\]", token)]
    return parts


def override_path(assignment: str) -> str:
    """The dotted place an assignment sets, as error messages write it (``a.b[1].c``)."""
    path = assignment.split("=", 1)[0].strip()
    try:
        return format_location(tuple(_split_path(path)))
    except ScenarioError:
        return path


def apply_override(data: dict, assignment: str, flag: str | None = None) -> None:
    """Apply ``dotted.path[i].key=value`` to ``data`` in place (value parsed as YAML).

    Args:
        data: the scenario mapping.
        assignment: ``dotted.path=value``.
        flag: how a message names the assignment; default ``--set dotted.path=value``.

    Raises:
        OverrideError: the assignment does not parse, its value is not valid YAML, or its
            place does not exist (``file`` is ``"<override>"``, the message names the flag).
    """
    flag = flag or set_flag(assignment)
    if "=" not in assignment:
        raise OverrideError(flag, "", "expected dotted.path=value", structural=True)
    path, text = assignment.split("=", 1)
    path = path.strip()
    try:
        value = parse_yaml(text, "<override>")
    except ScenarioError as exc:
        cause = f"invalid value {excerpt(text)}: {exc.cause}"
        raise OverrideError(flag, "", cause, structural=True) from exc
    parts = _split_path(path, flag)
    node: Any = data
    for i, key in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        try:
            if isinstance(key, int):
                node = node[key]
            else:
                if key not in node or node[key] is None:
                    node[key] = [] if isinstance(nxt, int) else {}
                node = node[key]
        except (KeyError, IndexError, TypeError):
            raise OverrideError(flag, "", f"no such place ({key!r})", structural=True) from None
    last = parts[-1]
    try:
        node[last] = value
    except (IndexError, TypeError):
        raise OverrideError(flag, "", f"no such place ({last!r})", structural=True) from None


class _Assignment:
    """One override and where it comes from: a file's ``overrides`` entry or a flag."""

    def __init__(self, text: str, flag: str = "", file: str = "", index: int = 0):
        self.text, self.flag, self.file, self.index = text, flag, file, index
        self.path = override_path(text)

    def apply(self, data: dict) -> None:
        """Apply it; an error names the flag, or the file and its ``overrides`` entry."""
        if self.flag:
            apply_override(data, self.text, self.flag)
            return
        try:
            apply_override(data, self.text)
        except ScenarioError as exc:
            where = f"overrides[{self.index}]"
            raise ScenarioError(self.file, where, f"{excerpt(self.text)}: {exc.cause}") from exc

    def covers(self, path: str) -> bool:
        """Whether the error place ``path`` is at or under what this assignment sets."""
        return _under(path, self.path)

    def covers_from(self, path: str) -> bool:
        """Whether what this assignment sets is at or under the error place ``path``."""
        return _under(self.path, path)


def _under(inner: str, outer: str) -> bool:
    """Whether the dotted place ``inner`` is ``outer`` or inside it."""
    return inner == outer or inner.startswith((f"{outer}.", f"{outer}["))


def _placed(exc: ScenarioError, flags: list[_Assignment]) -> ScenarioError:
    """``exc`` naming the flag that set the place of its first error, if one did."""
    for assignment in reversed(flags):  # the last one given is the one that holds
        if assignment.flag and assignment.covers(exc.path):
            more = [(p, c) for p, c in exc.more if assignment.covers(p)]
            return OverrideError(assignment.flag, exc.path, exc.cause, more)
    inside = [a.flag for a in flags if a.flag and (not exc.path or a.covers_from(exc.path))]
    if inside:  # an error of a whole the flags changed part of: say which
        return ScenarioError(
            exc.file, exc.path, f"{exc.cause} (with {', '.join(inside)})", exc.more
        )
    return exc


def _check_controller(controller: ControllerSpec, file: str) -> None:
    """Validate the parameters of the updaters and the options of every solver named.

    The options of every solver in ``solver_options`` are checked, not only the selected
    one's (a scenario may be run with another ``--solver``); what needs the solver built (an
    installed QP backend) is left to :func:`wbc.solvers.build_solver`.
    """
    from wbc.control.updaters import UPDATERS
    from wbc.core.spec import registered_entry, validation_error
    from wbc.solvers import SOLVERS

    for i, entry in enumerate(controller.updaters):
        registered_entry(UPDATERS, entry, file, f"controller.updaters[{i}]")
    for name, options in controller.solver_options.items():
        place = f"controller.solver_options.{name}"
        model = SOLVERS.get(name).Options
        accepted = list(model.model_fields)
        for key in options:
            if key not in accepted:
                hint = closest(str(key), accepted)
                cause = f"unknown option of solver {name!r}"
                cause += f" (did you mean {hint!r}?)" if hint else ""
                raise ScenarioError(
                    file, f"{place}.{key}", f"{cause}; its options: {', '.join(accepted)}"
                )
        try:
            model.model_validate(dict(options))
        except ValidationError as exc:
            raise validation_error(exc, file, place, model) from exc


def _check_tasks(stack: StackSpec, file: str, prefix: str) -> None:
    """Validate the parameters of every task entry of a stack (its type, its values).

    Building the tasks needs the robot; their declared parameters are checked here already,
    so that a bad value is found by loading the scenario, and named by the flag that set it.
    """
    from wbc.control.tasks import TASKS
    from wbc.core.spec import registered_entry

    pre = f"{prefix}." if prefix else ""
    entries = [(f"{pre}hard[{i}]", e) for i, e in enumerate(stack.hard)]
    for i, level in enumerate(stack.levels):
        entries += [(f"{pre}levels[{i}].tasks[{j}]", e) for j, e in enumerate(level.tasks)]
    for place, entry in entries:
        if isinstance(entry, dict):
            registered_entry(TASKS, entry, file, place)


def _merge(base: dict, child: dict) -> dict:
    """``child`` laid over ``base``: mappings merge key by key, anything else is replaced."""
    out = copy.deepcopy(base)
    for key, value in child.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _absolute_references(raw: dict, folder: Path) -> None:
    """A robot or stack path of a scenario file made absolute, against the file's folder.

    A path is relative to the file that names it (or else to the current folder); made
    absolute where it is read, it means the same file in a scenario that extends this one and
    in the resolved scenario a run writes (``scenario.yaml``). A path that names no file is
    left as it is: a later file may replace it, else :func:`load_scenario` reports it.
    """
    ctrl = raw.get("controller")
    places = [(raw, "robot", "robots")]
    if isinstance(ctrl, dict):
        places.append((ctrl, "stack", "tasks"))
    packs = raw.get("packs")
    if isinstance(packs, list):
        raw["packs"] = [
            str((folder / p).resolve()) if isinstance(p, str) and p.strip() else p for p in packs
        ]
    for node, key, folder_kind in places:
        ref = node.get(key)
        if isinstance(ref, str) and not is_bundled_name(ref):
            with contextlib.suppress(UnknownName):
                node[key] = str(resolve_named_file(ref, folder_kind, folder))


def _load_raw(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, list[_Assignment]]:
    """A scenario mapping with its ``extends`` chain resolved, and its file ``overrides``.

    A scenario may start from another one (``extends: NAME``), change any mapping entry by
    giving it again, and reach inside lists or the base's stack with ``overrides``, a list of
    ``dotted.path=value`` assignments (the syntax of ``--set``), applied after the base's own.
    Robot and stack paths are made absolute against the folder of the file that names them.
    """
    raw = load_yaml(path)
    file = str(path)
    for key in raw:  # a misspelt "extends" or "overrides" is not left for the schema to find
        if key not in FILE_KEYS and key not in ScenarioSpec.model_fields:
            hint = closest(str(key), [*FILE_KEYS, *ScenarioSpec.model_fields])
            if hint in FILE_KEYS:
                raise ScenarioError(file, str(key), f"unknown key (did you mean {hint!r}?)")
    own = raw.pop("overrides", [])
    if not isinstance(own, list) or not all(isinstance(o, str) for o in own):
        raise ScenarioError(file, "overrides", "expected a list of 'dotted.path=value' strings")
    assignments = [_Assignment(o, file=file, index=i) for i, o in enumerate(own)]
    _absolute_references(raw, path.parent)
    base_ref = raw.pop("extends", None)
    if base_ref is None:
        return raw, assignments
    if not isinstance(base_ref, str):
        raise ScenarioError(file, "extends", "expected a scenario name or path")
    try:
        base_path = resolve_named_file(base_ref, "scenarios", path.parent)
    except UnknownName as exc:
        raise placed(file, "extends", exc) from exc
    if base_path in (path, *seen):
        raise ScenarioError(file, "extends", f"circular: {base_ref!r} extends back to this file")
    base, base_overrides = _load_raw(base_path, (*seen, path))
    base.pop("description", None)
    return _merge(base, raw), base_overrides + assignments


def _load_packs(raw: dict, file: str, flags: list[_Assignment]) -> None:
    """Import the packs a scenario names, before its tasks and updaters are validated."""
    from wbc.core.packs import load_pack

    packs = raw.get("packs", [])
    if not isinstance(packs, list) or len(packs) > MAX_PACKS:
        return  # the model's validation names what is wrong
    for i, folder in enumerate(packs):
        if not isinstance(folder, str):
            continue
        try:
            load_pack(folder)
        except WbcError as exc:
            raise _placed(placed(file, f"packs[{i}]", exc), flags) from exc


def load_scenario(
    path_or_name: str | Path,
    overrides: Sequence[str | tuple[str, str]] | None = None,
    solver: str | None = None,
) -> Scenario:
    """Load, override and validate a scenario; the stack is resolved and validated too.

    The resolved scenario (:attr:`Scenario.raw`, written by :meth:`Scenario.to_yaml`) names
    its robot by a bundled name or an absolute path and holds its stack inline, so that it
    means the same from any working directory.

    Args:
        path_or_name: a bundled scenario name or a YAML path.
        overrides: ``dotted.path=value`` assignments applied last (``wbc run --set``); an
            error in a value one of them sets names it (``--set controller.rate_hz=-5:
            controller.rate_hz: ...``). An ``(assignment, flag)`` pair names ``flag`` instead
            (a study's ``--sample``).
        solver: the solver to use instead of the scenario's (``wbc run --solver``), named by
            a message about it (``--solver qp: unknown solver 'qp' ...``).
    """
    try:
        path = resolve_named_file(str(path_or_name), "scenarios")
    except UnknownName as exc:
        raise placed(str(path_or_name), "", exc) from exc
    file = str(path)
    raw, file_overrides = _load_raw(path)
    flags = [
        _Assignment(o, flag=set_flag(o)) if isinstance(o, str) else _Assignment(o[0], flag=o[1])
        for o in overrides or []
    ]
    if solver is not None:
        flags.append(_Assignment(f"controller.solver={json.dumps(solver)}", f"--solver {solver}"))
    assignments = file_overrides + flags

    def _folder_of(place: str) -> Path | None:
        """Where a relative path at ``place`` is read first (None: the current folder).

        The folder of the file that set it last; a flag's path is the current folder's.
        """
        last = [a for a in assignments if a.path == place]
        if not last:
            return path.parent
        return Path(last[-1].file).parent if last[-1].file else None

    # a new stack by name first, so that later overrides can reach inside it
    whole = [a for a in assignments if a.path == "controller.stack"]
    for assignment in whole:
        assignment.apply(raw)
    ctrl = raw.get("controller")
    stack_file = file
    if isinstance(ctrl, dict) and "stack" in ctrl and not isinstance(ctrl["stack"], dict):
        if not isinstance(ctrl["stack"], str):
            raise _placed(
                ScenarioError(file, "controller.stack", "expected a stack name, path or mapping"),
                flags,
            )
        try:
            mapping, sfile = load_stack_mapping(ctrl["stack"], _folder_of("controller.stack"))
        except ScenarioError as exc:
            error = ScenarioError(file, exc.path or "controller.stack", exc.cause)
            raise _placed(error, flags) from exc
        ctrl["stack"] = copy.deepcopy(mapping)
        stack_file = sfile
    for assignment in assignments:
        if assignment not in whole:
            assignment.apply(raw)
    robot = raw.get("robot")
    if isinstance(robot, str) and not is_bundled_name(robot):
        try:
            raw["robot"] = str(resolve_named_file(robot, "robots", _folder_of("robot")))
        except UnknownName as exc:
            raise _placed(placed(file, "robot", exc), flags) from exc
    _load_packs(raw, file, flags)
    try:
        spec = validate(ScenarioSpec, raw, file)
        _check_controller(spec.controller, file)
    except ScenarioError as exc:
        raise _placed(exc, flags) from exc
    stack_prefix = "" if stack_file != file else "controller.stack"
    try:
        stack = validate(StackSpec, spec.controller.stack, stack_file, stack_prefix)
        _check_tasks(stack, stack_file, stack_prefix)
    except ScenarioError as exc:
        if stack_file == file:
            raise _placed(exc, flags) from exc
        inside = [a for a in flags if a.path != "controller.stack"]  # not the file's name
        named = _placed(exc.relocated(file, "controller.stack"), inside)
        raise (named if isinstance(named, OverrideError) else exc) from exc
    return Scenario(spec, stack, file, stack_file, raw)


def available_scenarios() -> list[str]:
    """Names of the bundled scenarios."""
    return bundled_names("scenarios")


def available_stacks() -> list[str]:
    """Names of the bundled stacks."""
    return bundled_names("tasks")


__all__ = ["Scenario", "ScenarioSpec", "WbcError", "apply_override", "load_scenario"]
