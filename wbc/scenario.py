"""Scenario YAML: schema (pydantic), loading, command-line overrides, and building the parts.

A scenario names a robot, a stack (a name in ``tasks/``, a path, or inline), the plant, the
references, the duration and the controller rate and solver. Every error names the file, the
dotted path inside it and what was expected.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationInfo, field_validator, model_validator

from wbc.bundled import bundled_names
from wbc.errors import ScenarioError, UnknownName, WbcError, closest
from wbc.references import ReferenceSpec
from wbc.safe_yaml import excerpt, parse_yaml
from wbc.sim.actuation import CommandDelaySpec
from wbc.sim.obstacle import ObstacleSpec
from wbc.sim.sensor import SensorSpec
from wbc.sim.servos import ServoSpec
from wbc.sim.surface import SurfaceSpec
from wbc.spec import Spec, load_yaml, resolve_named_file, validate
from wbc.stack import StackSpec

MIN_PLANT_DT = 1e-6
"""Shortest plant step [s]: a microsecond, a thousand times finer than the bundled scenarios."""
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
"""Most obstacles of a scenario (each adds contact points to every plant step)."""
MAX_UPDATERS = 100
"""Most updaters of a scenario."""


class ModelErrorSpec(Spec):
    """The controller's model differs from the plant's (robustness studies)."""

    jacobian_error: float = Field(
        0.0, ge=0, lt=1, description="j_e: elementwise relative error of J_n (Solanes 7.4) [-]"
    )
    jacobian_sign_seed: int = Field(
        0, ge=0, description="seed of the +-1 sign pattern of the error"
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


class ControllerSpec(Spec):
    """The controller: rate, solver, stack, updaters."""

    rate_hz: float = Field(50.0, gt=0, description="control rate [Hz]")
    solver: str = Field("hqp", description="nullspace | hqp | weighted")
    solver_options: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="options per solver name, e.g. {weighted: {backend: daqp}, hqp: {...}}",
    )
    stack: str | dict[str, Any] = Field(description="stack name in tasks/, a path, or inline")
    updaters: list[dict[str, Any]] = Field(default_factory=list, max_length=MAX_UPDATERS)

    @field_validator("solver")
    @classmethod
    def _known_solver(cls, name: str) -> str:
        from wbc.solvers import SOLVERS

        if name not in SOLVERS:
            raise ValueError(str(UnknownName("solver", name, SOLVERS.names())))
        return name

    @field_validator("solver_options", mode="before")
    @classmethod
    def _per_solver(cls, value: Any) -> Any:
        from wbc.solvers import SOLVERS

        if not isinstance(value, dict):
            return value
        for key, opts in value.items():
            if str(key) not in SOLVERS or not isinstance(opts, dict):
                raise ValueError(
                    f"{UnknownName('solver', str(key), SOLVERS.names())}: solver_options holds "
                    "one mapping of options per solver name, e.g. {weighted: {backend: daqp}}"
                )
        return value


class ControllerFilesSpec(ControllerSpec):
    """A controller and its references, without a scenario (``Controller.from_files``)."""

    references: dict[str, ReferenceSpec] = Field(default_factory=dict)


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

    @model_validator(mode="after")
    def _rates(self) -> ScenarioSpec:
        rate, dt = self.controller.rate_hz, self.plant.dt
        period = 1.0 / rate  # [s], maybe inf for a denormal rate: refused below
        ratio = period / dt
        if not ratio <= MAX_PLANT_STEPS:
            raise ValueError(
                f"the control period 1/{rate:g} Hz is {ratio:.3g} plant steps of {dt:g} s, more "
                f"than {MAX_PLANT_STEPS:.0e}"
            )
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"the control period 1/{rate:g} Hz must be a whole number of "
                f"plant steps of {dt:g} s"
            )
        ticks = self.duration / period
        if not ticks * round(ratio) <= MAX_PLANT_STEPS:
            raise ValueError(
                f"duration {self.duration:g} s is {ticks * round(ratio):.3g} plant steps of "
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
        return self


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


def _split_path(path: str) -> list[str | int]:
    parts: list[str | int] = []
    for token in path.split("."):
        m = _INDEX.match(token)
        if not m:
            raise ScenarioError("<override>", path, f"cannot parse path segment {token!r}")
        parts.append(m.group("key"))
        parts += [int(i) for i in re.findall(r"\[(-?\d+)\]", token)]
    return parts


def apply_override(data: dict, assignment: str) -> None:
    """Apply ``dotted.path[i].key=value`` to ``data`` in place (value parsed as YAML)."""
    if "=" not in assignment:
        raise ScenarioError("<override>", assignment, "expected dotted.path=value")
    path, text = assignment.split("=", 1)
    path = path.strip()
    try:
        value = parse_yaml(text, "<override>")
    except ScenarioError as exc:
        cause = f"invalid value {excerpt(text)}: {exc.cause}"
        raise ScenarioError("<override>", path, cause) from None
    parts = _split_path(path)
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
            raise ScenarioError("<override>", path, f"no such place ({key!r})") from None
    last = parts[-1]
    try:
        node[last] = value
    except (IndexError, TypeError):
        raise ScenarioError("<override>", path, f"no such place ({last!r})") from None


def load_stack_mapping(ref: str | dict, relative_to: Path) -> tuple[dict, str]:
    """The stack mapping and the file it came from (name, path or inline)."""
    if isinstance(ref, dict):
        return ref, ""
    try:
        path = resolve_named_file(ref, "tasks", relative_to)
    except UnknownName as exc:
        raise ScenarioError("", "controller.stack", str(exc)) from None
    return load_yaml(path), str(path)


def _merge(base: dict, child: dict) -> dict:
    """``child`` laid over ``base``: mappings merge key by key, anything else is replaced."""
    out = copy.deepcopy(base)
    for key, value in child.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _load_raw(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, list[str]]:
    """A scenario mapping with its ``extends`` chain resolved, and its file ``overrides``.

    A scenario may start from another one (``extends: NAME``), change any mapping entry by
    giving it again, and reach inside lists or the base's stack with ``overrides``, a list of
    ``dotted.path=value`` assignments (the syntax of ``--set``), applied after the base's own.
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
    base_ref = raw.pop("extends", None)
    if base_ref is None:
        return raw, own
    if not isinstance(base_ref, str):
        raise ScenarioError(file, "extends", "expected a scenario name or path")
    try:
        base_path = resolve_named_file(base_ref, "scenarios", path.parent)
    except UnknownName as exc:
        raise ScenarioError(file, "extends", str(exc)) from None
    if base_path in (path, *seen):
        raise ScenarioError(file, "extends", f"circular: {base_ref!r} extends back to this file")
    base, base_overrides = _load_raw(base_path, (*seen, path))
    base.pop("description", None)
    return _merge(base, raw), base_overrides + own


def load_scenario(path_or_name: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load, override and validate a scenario; the stack is resolved and validated too.

    Args:
        path_or_name: a bundled scenario name or a YAML path.
        overrides: ``dotted.path=value`` assignments applied last (``wbc run --set``).
    """
    try:
        path = resolve_named_file(str(path_or_name), "scenarios")
    except UnknownName as exc:
        raise ScenarioError(str(path_or_name), "", str(exc)) from None
    file = str(path)
    raw, file_overrides = _load_raw(path)
    overrides = file_overrides + list(overrides or [])
    # a new stack by name first, so that later overrides can reach inside it
    whole = [o for o in overrides if o.split("=", 1)[0].strip() == "controller.stack"]
    for assignment in whole:
        apply_override(raw, assignment)
    ctrl = raw.get("controller")
    stack_file = file
    if isinstance(ctrl, dict) and "stack" in ctrl and not isinstance(ctrl["stack"], dict):
        if not isinstance(ctrl["stack"], str):
            raise ScenarioError(file, "controller.stack", "expected a stack name, path or mapping")
        try:
            mapping, sfile = load_stack_mapping(ctrl["stack"], path.parent)
        except ScenarioError as exc:
            raise ScenarioError(file, exc.path or "controller.stack", exc.cause) from None
        ctrl["stack"] = copy.deepcopy(mapping)
        stack_file = sfile
    for assignment in overrides:
        if assignment not in whole:
            apply_override(raw, assignment)
    spec = validate(ScenarioSpec, raw, file)
    stack_prefix = "" if stack_file != file else "controller.stack"
    stack = validate(StackSpec, spec.controller.stack, stack_file, stack_prefix)
    return Scenario(spec, stack, file, stack_file, raw)


def available_scenarios() -> list[str]:
    """Names of the bundled scenarios."""
    return bundled_names("scenarios")


def available_stacks() -> list[str]:
    """Names of the bundled stacks."""
    return bundled_names("tasks")


__all__ = ["Scenario", "ScenarioSpec", "WbcError", "apply_override", "load_scenario"]
