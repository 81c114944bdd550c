"""Shipped JSON Schemas of the declaration files: ``wbc.bundled.schemas`` (``wbc.cli.schema``)."""
