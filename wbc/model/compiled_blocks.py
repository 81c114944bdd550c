"""Views of the blocks the compiled core returns.

A compiled call returns its results as one fresh float64 array (exporting a NumPy array costs
about a microsecond, more than most results take to compute); its caller takes views of it, in a
layout fixed when the caller is built.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["block_layout"]


def block_layout(shapes: Sequence[tuple[int, ...]]) -> list[tuple[slice, tuple[int, ...]]]:
    """Where each array of a block is, and its shape: ``block[part].reshape(shape)``.

    Args:
        shapes: the arrays' shapes, in their order in the block.
    """
    layout, start = [], 0
    for shape in shapes:
        size = math.prod(shape)
        layout.append((slice(start, start + size), tuple(shape)))
        start += size
    return layout
