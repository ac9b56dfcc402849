"""Shared helpers of toolkit.viz: the VizError class, the scene root, colours, path names."""

from __future__ import annotations

from collections.abc import Sequence

from toolkit.errors import ToolkitError
from toolkit.fileio import atomic_write, atomic_write_bytes

__all__ = ["ROOT", "VizError", "atomic_write", "atomic_write_bytes", "rgb_to_int", "safe_name"]

ROOT = "scene"
"""Meshcat path of the drawn scene under ``/meshcat``."""


class VizError(ToolkitError):
    """A figure, scene or HTML export could not be produced (viewer, browser or file problem)."""


def rgb_to_int(rgb: Sequence[float]) -> int:
    """Convert an RGB(A) colour with components in [0, 1] to a 0xRRGGBB integer."""
    if len(rgb) < 3:
        raise VizError(f"a colour needs 3 components in [0, 1], got {list(rgb)}")
    r, g, b = (min(max(float(c), 0.0), 1.0) for c in rgb[:3])
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)


def safe_name(name: str, fallback: str) -> str:
    """Make a meshcat path element of a model name ('/' replaced, empty → ``fallback``)."""
    name = name.strip().replace("/", "_")
    return name if name else fallback
