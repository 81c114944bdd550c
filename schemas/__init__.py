"""Shipped JSON Schemas of the declaration files: ``wbc.bundled.schemas`` (see ``wbc.schema``)."""
