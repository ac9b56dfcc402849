"""Provenance of pushing results: the generic helpers of :mod:`toolkit.provenance`."""

from toolkit.provenance import command_line, versions

__all__ = ["command_line", "versions"]
