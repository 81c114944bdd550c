"""Metrics a pack adds to every run's ``metrics.json``, registered by name.

A metric source declares its metrics (:class:`MetricInfo`: unit, meaning, group) and computes
them from the run's columns and its scenario spec; it returns no value for a run whose columns
it does not find. :func:`wbc.runs.metrics.compute` adds every registered source's values, and
:func:`wbc.runs.metrics.metric_info` knows their declarations, so report pages show their units.
A source may also derive columns of the time series from a finished run (its declared
``columns``, filled by ``derive``): they are added after the loop, before the metrics, so the
loop's cost and its own columns do not change (:func:`wbc.runs.metrics.add_pack_columns`).
This module imports nothing heavy, so a pack registers its source lazily::

    METRICS.register_lazy("gierlak2021", "wbc.papers.gierlak2021.metrics")
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from wbc.core.registry import Registry
from wbc.core.timeseries import Column

GROUPS = ("outcome", "tracking", "force", "limits", "solver", "timing", "paper")
"""The groups of the metrics, in the order they are shown (a pack's are ``paper``)."""


@dataclass(frozen=True)
class MetricInfo:
    """What one metric of ``metrics.json`` is.

    Attributes:
        unit: its unit (``m``, ``N``, ``rad``, ``s``, ``us``...; ``-`` for a pure number, ``''``
            for a value that is not a quantity: a text, a flag, a list, a mapping).
        meaning: one line saying what it is.
        group: one of :data:`GROUPS`.
    """

    unit: str
    meaning: str
    group: str


@dataclass(frozen=True)
class MetricSource:
    """Metrics of a pack: their declarations and the function that computes them.

    Attributes:
        info: metric name -> its declaration; ``compute`` returns only these names.
        compute: ``compute(columns, spec) -> {name: value}``, empty when the run lacks the
            columns it reads.
        columns: the columns ``derive`` may add to the run's time series (name, unit, meaning).
        derive: ``derive(record) -> {name: values}`` from a finished
            :class:`~wbc.runs.runner.RunRecord` (its columns, scenario and robot), one value per
            tick, only names of ``columns``; empty when the run lacks what it reads.
    """

    info: Mapping[str, MetricInfo]
    compute: Callable[[Mapping[str, Any], Any], dict[str, Any]]
    columns: Sequence[Column] = ()
    derive: Callable[[Any], Mapping[str, Any]] | None = None


METRICS: Registry[MetricSource] = Registry("metric source", packs=True)
"""Source name -> its :class:`MetricSource`."""
