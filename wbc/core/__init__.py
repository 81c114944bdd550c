"""The core wing: errors, registries, packs, declarations, safe YAML, stops and columns.

It imports no other wing.
"""
