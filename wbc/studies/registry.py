"""Registered studies (``wbc study list``, ``wbc study run NAME``) and the sweep's pack figures.

A study is a named set of runs with the numbers it draws from them: a paper's claim checked at
full length, a robustness sweep of a pack's own. It is a subclass of :class:`Study` registered
in :data:`STUDIES` (packs register theirs lazily from their ``__init__``). It declares

- ``description``: one line, shown by ``wbc study list``;
- ``Params``: its parameters, a :class:`StudyParams` model with the unit of each in its
  description (``wbc study run NAME --set PARAM=VALUE`` validates them);
- ``run(params, out, jobs, progress)``: runs its scenarios on the Dask layer
  (:mod:`wbc.studies.execute`) and writes into ``out`` the dataset ``results.parquet``
  (:mod:`wbc.studies.dataset`), its tables (``summary.md``), figures and ``report.html``
  (:func:`wbc.studies.report.write_study_report`).

Most studies are a list of variants of bundled scenarios scored once they all finished:
:class:`VariantStudy` does the running and the writing, a subclass gives ``variants`` and
``numbers`` (a JSON-able dict, written as ``numbers.json`` and shown in ``summary.md``).

:data:`SWEEP_FIGURES` holds the figures ``wbc sweep`` adds when its runs have their columns
(a :class:`SweepFigure` each: Gierlak's Fig. 14 is one), so that the generic sweep knows no
paper.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from wbc.core.declaration import Declaration
from wbc.core.registry import Registry

__all__ = [
    "STUDIES",
    "SWEEP_FIGURES",
    "Study",
    "StudyParams",
    "StudyResult",
    "SweepFigure",
    "VariantStudy",
    "finite",
]


class StudyParams(Declaration):
    """Parameters of a study (none by default). Give each field its unit in its description."""


@dataclass
class StudyResult:
    """What a study's run wrote.

    Attributes:
        out: the study's folder.
        files: the files written besides the dataset and the run directories.
        runs: runs of the study.
        stopped: runs that ended in a safety stop (a result of the study, not a failure).
        failed: runs that raised or were lost.
    """

    out: Path
    files: list[Path] = field(default_factory=list)
    runs: int = 0
    stopped: int = 0
    failed: int = 0


class Study:
    """Base of a registered study: a name, a one-line description, parameters and a run.

    Subclasses set ``name`` (the registered name), ``description`` and ``Params``, and
    implement :meth:`run`.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[StudyParams]] = StudyParams

    def run(
        self, params: StudyParams, out: Path, jobs: int | None = None, progress: bool = True
    ) -> StudyResult:
        """Run the study into ``out`` (a study folder, see :func:`wbc.runs.rundir.claim_study_dir`).

        Args:
            params: validated parameters (an instance of ``Params``).
            out: the study's folder.
            jobs: worker processes of the local Dask cluster (None: one per core).
            progress: report the finished runs (the studies' progress bar).
        """
        raise NotImplementedError


STUDIES: Registry[type[Study]] = Registry("study", packs=True)
"""Study name -> study class."""


def finite(x: Any) -> Any:
    """``x`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _timing(results: Sequence[Any], wall_s: float) -> str:
    """How long the study took: simulated time, the runs' closed loops and this invocation."""
    simulated = sum(float(r.metrics.get("duration_s") or 0.0) for r in results)
    loops = sum(float(r.metrics.get("wall_s") or 0.0) for r in results)
    return (
        f"Time: {simulated:.0f} s simulated; the runs' closed loops took {loops:.0f} s in all "
        f"(`wall_s`, one core each); this invocation took {wall_s:.0f} s of wall time "
        "(runs already in the folder are not run again)."
    )


def _shown_params(params: StudyParams) -> str:
    values = params.model_dump(mode="json")
    return ", ".join(f"{k} = {json.dumps(v)}" for k, v in values.items()) or "none"


class VariantStudy(Study):
    """A study of variants of scenarios (:class:`wbc.studies.compare.Variant`), scored at the end.

    Subclasses implement :meth:`variants` and :meth:`numbers`. The run directories go to
    ``out/<label>/`` (time series and metrics, no figures), the dataset to
    ``out/results.parquet``; a variant already there is not run again.

    Attributes:
        overlay: draw the variants overlaid, one PNG per quantity (off for studies of many runs).
    """

    overlay: ClassVar[bool] = True

    def variants(self, params: Any) -> list[Any]:
        """The runs of the study (labels distinct)."""
        raise NotImplementedError

    def numbers(self, params: Any, results: Sequence[Any]) -> dict[str, Any]:
        """What the study measured, as JSON-able values, from the finished variants.

        Args:
            params: the study's parameters.
            results: one :class:`wbc.studies.compare.VariantResult` per variant, in order.
        """
        raise NotImplementedError

    def run(
        self, params: StudyParams, out: Path, jobs: int | None = None, progress: bool = True
    ) -> StudyResult:
        """Run the variants on the Dask layer, then write numbers, summary, figures, report."""
        from wbc.studies.cluster import stderr_log
        from wbc.studies.compare import run_variants
        from wbc.studies.report import write_study_report

        out = Path(out)
        started = time.perf_counter()
        results = run_variants(
            self.variants(params),
            out,
            jobs=jobs,
            progress=progress,
            artifacts=False,
            log=stderr_log if progress else None,
            study=self.name,
        )
        wall_s = time.perf_counter() - started
        numbers = finite(self.numbers(params, results))
        statuses = [r.status for r in results]
        result = StudyResult(
            out,
            runs=len(results),
            stopped=statuses.count("stopped"),
            failed=statuses.count("error") + statuses.count("lost"),
        )
        text = json.dumps(numbers, indent=2)
        (out / "numbers.json").write_text(text + "\n", encoding="utf-8")
        summary = out / "summary.md"
        summary.write_text(
            f"# {self.name}\n\n{self.description}\n\nParameters: {_shown_params(params)}\n\n"
            f"{result.runs} runs: {result.runs - result.stopped - result.failed} completed, "
            f"{result.stopped} ended in a safety stop, {result.failed} raised or lost.\n\n"
            f"{_timing(results, wall_s)}\n\n"
            f"```json\n{text}\n```\n",
            encoding="utf-8",
        )
        result.files += [out / "numbers.json", summary]
        runs = {r.variant.label: r.columns for r in results if "t" in r.columns}
        if self.overlay and runs:
            from wbc.viz.figures import overlay_figures

            result.files += overlay_figures(runs, out)
        title = f"{self.name}: {self.description}"
        result.files.append(write_study_report(out, title))
        return result


class SweepFigure:
    """A figure ``wbc sweep`` adds for runs that have its columns (registered by a pack).

    Attributes:
        quantities: columns the sweep also overlays (``overlay_<name>.png``).
    """

    quantities: ClassVar[tuple[str, ...]] = ()

    def write(self, runs: Mapping[str, Mapping[str, Any]], out: Path) -> list[Path]:
        """Write the figure's files into ``out``; none when no run has the columns.

        Args:
            runs: label -> the run's columns (``t`` [s] and the others).
            out: the sweep's folder.
        """
        raise NotImplementedError


SWEEP_FIGURES: Registry[type[SweepFigure]] = Registry("sweep figure", packs=True)
"""Figure name -> figure class, written by every sweep whose runs have its columns."""
