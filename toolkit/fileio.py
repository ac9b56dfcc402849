"""Atomic file writes (temporary file in the same folder, then os.replace): nothing half-written."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from toolkit.errors import ToolkitError


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> Path:
    """Write a file atomically: ``write`` fills a temporary file that then replaces ``path``.

    On any error the temporary file is removed and ``path`` is left as it was.

    Args:
        path: Destination file; its parent directories are created.
        write: Callable receiving a binary file object to write into.

    Returns:
        The destination path.

    Raises:
        ToolkitError: ``path`` is a directory.
    """
    dest = Path(path)
    if dest.is_dir():
        raise ToolkitError(f"cannot write {dest}: it is a directory")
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
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(data))


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, data, indent: int = 2) -> Path:
    """Write ``data`` as JSON atomically (numpy scalars and arrays become numbers and lists)."""
    return atomic_write_text(path, json.dumps(data, indent=indent, default=json_default))


def json_default(obj):
    """JSON encoder hook for numpy arrays and scalars (use as ``json.dumps(default=...)``)."""
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
