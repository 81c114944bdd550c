"""The run directory: the resolved scenario, the time series, the metrics, figures and replay.

Called by the command line and by the API after :func:`wbc.runner.run`; the loop itself writes
nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

from wbc.runner import RunRecord
from wbc.timeseries import write_parquet


def write_run(record: RunRecord, out: str | Path, artifacts: bool = True) -> Path:
    """Write ``scenario.yaml``, ``timeseries.parquet``, ``metrics.json`` and the artifacts.

    Args:
        record: the finished run.
        out: the run directory (created).
        artifacts: also write the figures (PNG) and ``replay.html``.

    Returns:
        The run directory.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(record.scenario.to_yaml())
    write_parquet(out / "timeseries.parquet", record.columns)
    (out / "metrics.json").write_text(json.dumps(record.metrics, indent=2, sort_keys=False) + "\n")
    if artifacts:
        from wbc.figures import write_figures
        from wbc.viz.replay import write_replay

        write_figures(out, record)
        write_replay(out, record)
    return out
