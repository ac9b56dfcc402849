"""Planar geometry of pushing: slider faces, footprints, square obstacles, Coal distances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.errors import GeometryError, ProblemError
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import TALL, Obstacle, box, rot_z

FACES = ("left", "right", "top", "bottom")


@dataclass(frozen=True)
class Face:
    """A pushed face in the slider frame: inward normal n, tangent t = z x n, centre, half size."""

    name: str
    n: np.ndarray
    t: np.ndarray
    center: np.ndarray
    half_length: float


def face(name: str, size) -> Face:
    """Return the geometry of a face ("left", "right", "top" or "bottom") of a slider.

    Args:
        name: The face.
        size: Anything with the slider's ``half_x`` and ``half_y`` [m] (e.g. SliderParams).

    Raises:
        ProblemError: On an unknown face name.
    """
    hx, hy = size.half_x, size.half_y
    table = {
        "left": ((1.0, 0.0), (-hx, 0.0), hy),
        "right": ((-1.0, 0.0), (hx, 0.0), hy),
        "bottom": ((0.0, 1.0), (0.0, -hy), hx),
        "top": ((0.0, -1.0), (0.0, hy), hx),
    }
    if name not in table:
        raise ProblemError(f"unknown face {name!r}; choose from {FACES}")
    n, c, half = table[name]
    n = np.array(n)
    return Face(name, n, np.array([-n[1], n[0]]), np.array(c), half)


def box_vertices(pose: tuple[float, float, float], hx: float, hy: float) -> np.ndarray:
    """Return the corners of a rectangle of half sizes (hx, hy) at a planar pose, (4, 2) [m].

    Counter-clockwise, starting at the (+hx, +hy) corner.
    """
    x, y, th = pose
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = np.cos(th), np.sin(th)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def square(x: float, y: float, half: float, name: str = "obstacle") -> Obstacle:
    """A square obstacle of half side ``half`` [m] centred at (x, y) [m], tall in z.

    Raises:
        GeometryError: On a non-positive size or non-finite values.
    """
    if not (np.isfinite(half) and half > 0):
        raise GeometryError(f"obstacle {name!r}: half size must be finite and > 0, got {half}")
    return Obstacle.planar_box(name, (x, y), (2 * half, 2 * half))


def squares(rows, prefix: str = "obstacle_") -> tuple[Obstacle, ...]:
    """Square obstacles from rows (x, y, half) [m], named ``<prefix><i>``."""
    return tuple(square(x, y, h, f"{prefix}{i}") for i, (x, y, h) in enumerate(rows))


def footprint(ob: Obstacle) -> np.ndarray:
    """The 4 footprint corners of a box obstacle in the world, counter-clockwise, (4, 2) [m]."""
    c, half, yaw = ob.planar_footprint()
    return box_vertices((c[0], c[1], yaw), half[0], half[1])


def as_row(ob: Obstacle) -> list[float]:
    """An obstacle as the row [x, y, half_x] [m] of reports and plan files."""
    c, half, _ = ob.planar_footprint()
    return [float(c[0]), float(c[1]), float(half[0])]


def footprint_distance(pose, hx: float, hy: float, ob: Obstacle) -> float:
    """Signed distance [m] (Coal) between a rectangle at a planar pose and an obstacle.

    Both are extruded along z (tall, centred on the table plane), so the distance is the
    planar one; negative values are penetration depths.

    Args:
        pose: (x, y, theta) of the rectangle [m, m, rad].
        hx: Its half length along its x axis [m].
        hy: Its half width [m].
        ob: The obstacle.
    """
    shape = box([2 * hx, 2 * hy, TALL])
    p = np.array([pose[0], pose[1], 0.0])
    return query(shape, p, rot_z(pose[2]), ob.shape, ob.position, ob.rotation).distance
