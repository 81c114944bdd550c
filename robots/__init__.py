"""Bundled robot descriptions: the package ``wbc.bundled.robots`` (see ``wbc.bundled``)."""
