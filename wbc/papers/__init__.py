"""The paper packs: one sub-package per paper, found by :mod:`wbc.core.packs`.

Each registers its tasks, updaters, figures, metrics and studies through the registries a
user's pack uses.
"""
