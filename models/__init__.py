"""The MJCF models the tasks use, shipped as package data (installed as ``tasks.models``)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from toolkit.errors import ModelError


def path(name: str, file: str = "scene.xml") -> Path:
    """Path of a shipped model file.

    Args:
        name: model folder, e.g. "pusher_slider".
        file: file inside it.

    Returns:
        The absolute path (works from a checkout and from an installed package).

    Raises:
        ModelError: no such model file.
    """
    root = Path(str(files(__name__)))
    p = root / name / file
    if not p.is_file():
        known = sorted(d.name for d in root.iterdir() if d.is_dir() and not d.name.startswith("_"))
        raise ModelError(f"no model file {name}/{file} (models: {', '.join(known)})")
    return p
