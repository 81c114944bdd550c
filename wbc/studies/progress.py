"""Progress of a study: a bar over the finished runs with the count of failures so far.

On a terminal a ``tqdm`` bar (``12/100 runs, 2 failed``); otherwise (a log, CI) one line per
finished run. A failure is a run that ended in a safety stop, raised or was lost.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any, TextIO


class StudyProgress:
    """Reports finished runs.

    Args:
        total: runs to compute in this invocation.
        enabled: report at all.
        stream: where to (default stderr).
        bar: draw a bar (default: when ``stream`` is a terminal).
    """

    def __init__(
        self,
        total: int,
        enabled: bool = True,
        stream: TextIO | None = None,
        bar: bool | None = None,
    ):
        self.total = total
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.failed = 0
        self._bar = None
        use_bar = self.stream.isatty() if bar is None else bar
        if enabled and use_bar and total:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=self.stream, desc="runs")
            self._bar.set_postfix_str("0 failed")

    def update(self, row: Mapping[str, Any]) -> None:
        """Count one finished run (its dataset row)."""
        self.done += 1
        status = row.get("status")
        if status != "completed":
            self.failed += 1
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix_str(f"{self.failed} failed")
            return
        state = "completed" if status == "completed" else f"{status} ({row.get('stop_reason')})"
        wall = row.get("wall_s") or 0.0
        print(
            f"  [{self.done}/{self.total}, {self.failed} failed] {row.get('run_id')}: {state}, "
            f"{wall:.1f} s wall",
            file=self.stream,
            flush=True,
        )

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
