"""Live tuning: sliders made from the declared parameters of a controller's tasks.

A task parameter is tunable when its declaration says so (:func:`wbc.control.tasks.task.tunable`: a
unit and a tuning range in the field's ``json_schema_extra``): the gains of pose tracking and
posture (Solanes et al. 2018, eq. 37-38), the sliding-mode constant ``K``, the switching gain
``u+`` and the force limit of the force tasks (eq. 18-34), the admittance's force reference,
Gierlak's co-operation gain. Two per-axis parameters of the sliding-mode tasks are live state
rather than plain fields, and are handled by their types as the updaters are
(:class:`~wbc.control.updaters.base.Updater.task_type`): the gain weights ``W_i`` of every
:class:`~wbc.control.tasks.force_equality.SlidingWrenchTask` (``task.gains``, which the
switching-gain updaters adapt, eq. 21-22) and the force and torque references ``F_i,ref`` of a
:class:`~wbc.control.tasks.force_equality.ForceEquality` (eq. 27-29).

A change is validated like the declaration (a gain that must be positive stays positive) and
becomes the task's declared value, so a reset keeps it. Widgets never change a task while a
tick runs: a slider queues its value and :meth:`TuningPanel.apply` writes the queue between
ticks (:meth:`LiveTuning.step` calls it before each step of the session)::

    panel = TuningPanel(session.controller)
    display(panel.widget)
    ...
    panel.apply()      # between two ticks
    session.step()

:class:`LiveTuning` puts the sliders beside a live plot of the normal force and the tracking
error and an optional meshcat view (:class:`wbc.viz.live.LiveView`), and steps the session,
synchronously (:meth:`LiveTuning.run`) or as a background task of the notebook's event loop
(:meth:`LiveTuning.run_async`) so that the sliders can be moved while it runs.
"""

from __future__ import annotations

import asyncio
import io
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import ValidationError

from wbc.control.tasks.force_equality import (
    UNITS,
    ForceEquality,
    SlidingWrenchParams,
    SlidingWrenchTask,
)
from wbc.control.tasks.task import TUNING_RANGE_KEY, UNIT_KEY, Task
from wbc.core.errors import WbcError

__all__ = ["LiveTuning", "Tunable", "TuningPanel", "declared_bounds", "declared_tuning", "tunables"]

SLIDER_STEPS = 200
"""Steps of a slider across its tuning range."""


@dataclass
class Tunable:
    """One parameter of one task that may change between ticks.

    Attributes:
        task: the task it belongs to.
        field: the name of the parameter in the task's ``Params``.
        axis: the wrench axis of a per-axis parameter (``gains``, ``targets``), else None.
        unit: its unit (None when the declaration gives none).
        lower: lowest value of the slider, in the unit.
        upper: highest value of the slider.
        description: the declaration's description.
    """

    task: Task
    field: str
    axis: str | None
    unit: str | None
    lower: float
    upper: float
    description: str

    @property
    def name(self) -> str:
        """``task.field`` or ``task.field.axis``."""
        tail = f".{self.axis}" if self.axis is not None else ""
        return f"{self.task.name}.{self.field}{tail}"

    @property
    def label(self) -> str:
        """``field [unit]`` or ``field axis [unit]``, for a slider."""
        what = self.field if self.axis is None else f"{self.field} {self.axis}"
        return f"{what} [{self.unit}]"

    def value(self) -> float:
        """The value the task uses now."""
        t, p = self.task, self.task.params
        if self.field == "gains" and isinstance(t, SlidingWrenchTask):
            return float(t.gains[self._axis_index()])
        if self.field == "targets" and isinstance(t, ForceEquality):
            return float(t.reference[self._axis_index()])
        return float(getattr(p, self.field))

    def set(self, value: float) -> None:
        """Give the task a new value, validated as the declaration is; acts on the next tick.

        Raises:
            WbcError: a value the declaration refuses, naming the parameter.
        """
        value = float(value)
        t, p = self.task, self.task.params
        try:
            if self.field == "gains" and isinstance(t, SlidingWrenchTask):
                # W_i: the live gain, and the declared one a reset uses
                i = self._axis_index()
                declared = np.array(t.initial_gains, float)
                declared[i] = value
                t.params.gains = declared.tolist()
                t.initial_gains = declared
                t.gains[i] = value
            elif self.field == "targets" and isinstance(t, ForceEquality):
                # F_i,ref: the declaration and the reference row
                t.params.targets = {**t.params.targets, self._axis(): value}
                t.reference[self._axis_index()] = value
            else:
                setattr(p, self.field, value)
        except ValidationError as exc:
            cause = "; ".join(e["msg"] for e in exc.errors())
            raise WbcError(f"{self.name} = {value:g}: {cause}") from exc

    def _axis(self) -> str:
        """The wrench axis of a per-axis parameter."""
        if self.axis is None:
            raise WbcError(f"{self.name}: not a per-axis parameter")
        return self.axis

    def _axis_index(self) -> int:
        params = self.task.params
        if not isinstance(params, SlidingWrenchParams):
            raise WbcError(f"{self.name}: {params.type} has no wrench axes")
        return params.axes.index(self._axis())


def declared_bounds(field_info: Any) -> tuple[float, float]:
    """The validated bounds of a field (``ge``/``gt``, ``le``/``lt``), +-inf when open."""
    lo, hi = -np.inf, np.inf
    for m in field_info.metadata:  # annotated_types.Ge, Gt, Le, Lt
        for key in ("ge", "gt"):
            if getattr(m, key, None) is not None:
                lo = float(getattr(m, key))
        for key in ("le", "lt"):
            if getattr(m, key, None) is not None:
                hi = float(getattr(m, key))
    return lo, hi


def declared_tuning(field_info: Any) -> tuple[str | None, Any] | None:
    """A field's declared unit and tuning range, or None if it is not tunable."""
    extra = field_info.json_schema_extra
    if not isinstance(extra, dict) or TUNING_RANGE_KEY not in extra:
        return None
    return extra.get(UNIT_KEY), extra[TUNING_RANGE_KEY]


def _task_tunables(task: Task) -> list[Tunable]:
    out = []
    for field, info in type(task.params).model_fields.items():
        declared = declared_tuning(info)
        if declared is None:
            continue
        unit, rng = declared
        desc = info.description or ""
        if field in ("gains", "targets"):
            typed = ForceEquality if field == "targets" else SlidingWrenchTask
            if not isinstance(task, typed):
                continue
            for axis in task.params.axes:
                axis_unit = unit or UNITS[axis]
                lo, hi = rng[axis_unit] if isinstance(rng, dict) else rng
                out.append(Tunable(task, field, axis, axis_unit, lo, hi, desc))
        elif isinstance(getattr(task.params, field), float):
            out.append(Tunable(task, field, None, unit, rng[0], rng[1], desc))
    return out


def tunables(controller: Any) -> list[Tunable]:
    """Every tunable parameter of a controller's (or a stack's) tasks, in stack order."""
    stack = getattr(controller, "stack", controller)
    return [t for task in stack.tasks for t in _task_tunables(task)]


class TuningPanel:
    """One slider per tunable parameter, grouped by task; changes are applied between ticks.

    Args:
        controller: the controller (or session) whose tasks are tuned.
        on_apply: called with the names of the parameters after :meth:`apply` changed them.

    Attributes:
        tunables: the parameters, by name.
        sliders: their ``ipywidgets.FloatSlider``, by name.
        widget: the panel to display.
        applied: every change made, as (name, value), in order.
    """

    def __init__(self, controller: Any, on_apply: Callable[[list[str]], None] | None = None):
        import ipywidgets as w

        controller = getattr(controller, "controller", controller)
        self.tunables = {t.name: t for t in tunables(controller)}
        self.sliders: dict[str, Any] = {}
        self.applied: list[tuple[str, float]] = []
        self._on_apply = on_apply
        self._pending: dict[str, float] = {}
        self._lock = threading.Lock()
        self._syncing = False
        boxes, current = [], None
        for name, t in self.tunables.items():
            if t.task is not current:
                current = t.task
                title = f"<b>{t.task.name}</b> ({t.task.params.type})"
                boxes.append(w.HTML(title))
            slider = w.FloatSlider(
                value=t.value(),
                min=t.lower,
                max=t.upper,
                step=(t.upper - t.lower) / SLIDER_STEPS,
                description=t.label,
                tooltip=t.description,
                continuous_update=False,
                readout_format=".4g",
                style={"description_width": "11em"},
                layout=w.Layout(width="26em"),
            )
            slider.observe(self._queue(name), names="value")
            self.sliders[name] = slider
            boxes.append(slider)
        self.widget = w.VBox(boxes)

    def _queue(self, name: str) -> Callable[[dict], None]:
        def queue(change: dict) -> None:
            if self._syncing:
                return
            with self._lock:
                self._pending[name] = float(change["new"])

        return queue

    @property
    def pending(self) -> dict[str, float]:
        """Slider values not yet given to the tasks."""
        with self._lock:
            return dict(self._pending)

    def apply(self) -> list[str]:
        """Give the queued slider values to their tasks (call it between ticks).

        Returns:
            The names of the parameters changed.

        Raises:
            WbcError: a value the declaration refuses (the slider is set back).
        """
        with self._lock:
            pending, self._pending = self._pending, {}
        for name, value in pending.items():
            try:
                self.tunables[name].set(value)
            except WbcError:
                self.refresh()
                raise
            self.applied.append((name, value))
        if pending and self._on_apply is not None:
            self._on_apply(list(pending))
        return list(pending)

    def refresh(self) -> None:
        """Show the values the tasks use now (the adapted gains ``W_i``), queueing nothing."""
        self._syncing = True
        try:
            with self._lock:
                queued = set(self._pending)
            for name, slider in self.sliders.items():
                if name not in queued:
                    slider.value = self.tunables[name].value()
        finally:
            self._syncing = False


class LiveTuning:
    """Sliders, a live plot of force and tracking error, and a meshcat view of a session.

    Args:
        session: a :class:`wbc.runs.session.Session`, reset.
        view: a :class:`wbc.viz.live.LiveView` to draw each tick in, or None.
        plot_every: ticks between two redraws of the plot.
        window_s: the plot shows the last ``window_s`` seconds [s].

    Attributes:
        panel: the :class:`TuningPanel`.
        plot: an ``ipywidgets.Image`` (PNG) with the normal force and its reference [N] and
            the tracking error [mm].
        widget: sliders beside the plot and the viewer.
        marks: (t [s], parameter names) of each change applied, in order.
    """

    def __init__(self, session: Any, view: Any = None, plot_every: int = 25, window_s=10.0):
        import ipywidgets as w

        if session.obs is None:
            raise WbcError("LiveTuning needs a session after reset()")
        self.session = session
        self.view = view
        self.plot_every = max(int(plot_every), 1)
        self.window_s = float(window_s)
        self.panel = TuningPanel(session.controller, on_apply=self._mark)
        self.plot = w.Image(format="png", layout=w.Layout(width="34em"))
        self.marks: list[tuple[float, str]] = []
        self._axes = session.stack.tracked_position_axes()
        right = [self.plot]
        if view is not None:
            frame = f'<iframe src="{view.url}" style="width:34em;height:24em;border:0"></iframe>'
            right.insert(0, w.HTML(frame))
        self.widget = w.HBox([self.panel.widget, w.VBox(right)])
        self._stop = False
        self.task: asyncio.Task | None = None

    def _mark(self, names: list[str]) -> None:
        self.marks.append((float(self.session.obs.t), ", ".join(names)))

    def step(self) -> bool:
        """Apply queued slider values, step the session once, draw; False once stopped."""
        self.panel.apply()
        ok = self.session.step()
        if self.view is not None:
            self.view(self.session)
        if self.session.tick_index % self.plot_every == 0 or not ok:
            self.redraw()
        return ok

    def run(self, ticks: int) -> int:
        """Step ``ticks`` times (or until the session stops); returns the ticks stepped."""
        for k in range(int(ticks)):
            if not self.step():
                return k
        self.redraw()
        return int(ticks)

    async def run_async(self, ticks: int, pause_s: float = 0.0) -> int:
        """As :meth:`run`, yielding to the event loop after every tick so widgets stay live.

        In a notebook, ``live.task = asyncio.ensure_future(live.run_async(2500))`` returns at
        once; the sliders act while it runs, :meth:`stop` ends it.

        Args:
            ticks: most ticks to step.
            pause_s: wall time to wait after each tick [s] (0: as fast as the view allows).
        """
        self._stop = False
        k = 0
        for k in range(int(ticks)):  # noqa: B007
            if self._stop or not self.step():
                break
            await asyncio.sleep(pause_s)
        else:
            k = int(ticks)
        self.redraw()
        return k

    def start(self, ticks: int, pause_s: float = 0.0) -> asyncio.Task:
        """Run :meth:`run_async` as a task of the running event loop (a notebook's)."""
        self.task = asyncio.ensure_future(self.run_async(ticks, pause_s))
        return self.task

    def stop(self) -> None:
        """Ask :meth:`run_async` to end after the current tick."""
        self._stop = True

    def series(self) -> dict[str, np.ndarray]:
        """``t`` [s], ``force_n`` and ``force_n_ref`` [N], ``tracking_error`` [m] so far."""
        cols = self.session.log.columns()
        err = np.zeros(len(cols["t"]))
        for a in self._axes:
            err += (cols[f"tool_{a}"] - cols[f"ref_{a}"]) ** 2
        return {
            "t": cols["t"],
            "force_n": cols["force_n"],
            "force_n_ref": cols["force_n_ref"],
            "tracking_error": np.sqrt(err),
        }

    def redraw(self) -> None:
        """Draw the last ``window_s`` seconds of force and tracking error into :attr:`plot`."""
        from wbc.core.extras import require

        require("figures", "the tuning panel's plot")
        from matplotlib.figure import Figure  # drawn off screen, no pyplot state touched

        s = self.series()
        fig = Figure(figsize=(6.8, 4.2), dpi=72)
        fig.subplots_adjust(left=0.11, right=0.98, top=0.93, bottom=0.11, hspace=0.15)
        force, error = fig.subplots(2, 1, sharex=True)
        if len(s["t"]):
            keep = s["t"] >= s["t"][-1] - self.window_s
            t = s["t"][keep]
            force.plot(t, s["force_n"][keep], label="normal force (true)")
            force.plot(t, s["force_n_ref"][keep], "k--", label="reference")
            error.plot(t, 1e3 * s["tracking_error"][keep], color="C2")
            for t_mark, _ in self.marks:
                if t_mark >= t[0]:
                    for ax in (force, error):
                        ax.axvline(t_mark, color="C3", lw=0.8, ls=":")
        force.set(ylabel="force [N]", title="normal force; dotted: a parameter changed")
        force.legend(loc="upper left", fontsize="small")
        axes = "".join(self._axes) or "-"
        error.set(xlabel="t [s]", ylabel=f"tracking error {axes} [mm]")
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        self.plot.value = buf.getvalue()
