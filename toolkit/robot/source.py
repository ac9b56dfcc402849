"""MJCF text preparation for MuJoCo's parser: unique names and absolute asset and include paths."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from toolkit.errors import ModelError


@dataclass
class MjcfSource:
    """An MJCF model as text, with the directory its relative paths refer to.

    Attributes:
        xml: the MJCF text with every body and joint named and asset paths made absolute
            (the same physics as the input; MuJoCo compiles this one).
        base_dir: directory relative asset and include paths were resolved against.
        path: the input file, or None when the input was an XML string.
    """

    xml: str
    base_dir: Path
    path: Path | None


def _looks_like_xml(source: str | os.PathLike) -> bool:
    return isinstance(source, str) and source.lstrip().startswith("<")


def _parse(xml: str, what: str) -> ET.Element:
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise ModelError(f"{what} is not valid XML: {exc}") from exc
    if root.tag != "mujoco":
        raise ModelError(f"{what} is not MJCF: root element <{root.tag}>, expected <mujoco>")
    return root


def _absolutize(root: ET.Element, base_dir: Path) -> None:
    """Make compiler directories and include files absolute so the text can live anywhere."""
    compilers = root.findall("compiler")
    if not compilers:
        comp = ET.Element("compiler")
        root.insert(0, comp)
        compilers = [comp]
    comp = compilers[0]
    asset = comp.attrib.pop("assetdir", "")
    for attr in ("meshdir", "texturedir"):
        comp.set(attr, str((base_dir / (comp.get(attr) or asset)).resolve()))
    for inc in root.iter("include"):
        f = inc.get("file")
        if f and not os.path.isabs(f):
            inc.set("file", str((base_dir / f).resolve()))


def _name_everything(root: ET.Element) -> None:
    """Give every unnamed body and joint a name (Pinocchio invents names MuJoCo does not know)."""
    world = root.find("worldbody")
    if world is None:
        return
    used = {e.get("name") for e in world.iter() if e.get("name")}

    def fresh(base: str) -> str:
        k, name = 0, base
        while name in used:
            k += 1
            name = f"{base}_{k}"
        used.add(name)
        return name

    for i, body in enumerate(world.iter("body")):
        if not body.get("name"):
            body.set("name", fresh(f"body{i}"))
        k = 0
        for child in body:
            if child.tag in ("joint", "freejoint") and not child.get("name"):
                child.set("name", fresh(f"{body.get('name')}_joint{k}"))
            k += child.tag in ("joint", "freejoint")


def load_source(source: str | os.PathLike, base_dir: str | os.PathLike | None = None) -> MjcfSource:
    """Read an MJCF file or XML string and normalise it (names, absolute asset paths).

    Args:
        source: path to an MJCF file, or the MJCF text itself (starting with '<').
        base_dir: directory for relative paths of an XML string (default: current directory);
            ignored for files (their own directory is used).

    Raises:
        ModelError: the file is missing or is not MJCF.
    """
    if _looks_like_xml(source):
        text, path = str(source), None
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        what = "the MJCF string"
    else:
        path = Path(source)
        if not path.is_file():
            raise ModelError(f"MJCF file not found: {path}")
        text, base, what = path.read_text(), path.parent, f"MJCF file {path}"
    root = _parse(text, what)
    _absolutize(root, base.resolve())
    _name_everything(root)
    return MjcfSource(ET.tostring(root, encoding="unicode"), base.resolve(), path)
