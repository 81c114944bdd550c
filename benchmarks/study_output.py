"""The output of a fidelity benchmark: its numbers as JSON on stdout and, optionally, in a file."""

from __future__ import annotations

import json
import math
from typing import Any


def finite(x: Any) -> Any:
    """``x`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def emit(out: dict, path: str | None) -> None:
    """Print ``out`` as indented JSON and write the same text to ``path`` when given."""
    text = json.dumps(finite(out), indent=2)
    print(text)
    if path:
        with open(path, "w") as f:
            f.write(text + "\n")
