"""Bundled task stacks: the package ``wbc.bundled.tasks`` (see ``wbc.bundled``)."""
