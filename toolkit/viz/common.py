"""Shared helpers of toolkit.viz: the VizError class, atomic file writes, colours."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO

from toolkit.errors import ToolkitError


class VizError(ToolkitError):
    """A figure, scene or HTML export could not be produced (viewer, browser or file problem)."""


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> Path:
    """Write a file atomically: ``write`` fills a temporary file that then replaces ``path``.

    On any error the temporary file is removed and ``path`` is left as it was.

    Args:
        path: Destination file; its parent directories are created.
        write: Callable receiving a binary file object to write into.

    Returns:
        The destination path.
    """
    dest = Path(path)
    if dest.is_dir():
        raise VizError(f"cannot write {dest}: it is a directory")
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, dest)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return dest


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + os.replace)."""
    return atomic_write(path, lambda f: f.write(data))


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
