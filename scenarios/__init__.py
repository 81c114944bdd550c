"""Bundled scenarios: the package ``wbc.bundled.scenarios`` (see ``wbc.bundled``)."""
