"""The library's version: a leaf, so that any layer may record it (branch metadata, the CLI)."""
__version__ = "0.1.0"
