"""The hand-scripted two-grasp routing over pulley 2 and the MuJoCo trace of a held belt."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.replay import grasp

#: Height of the carry above pulley 2's flange [m].
LIFT = 0.03
#: Height of the hands above the belt's resting height when lowered beyond pulley 2 [m].
LOW = 0.007
#: How far beyond pulley 2's rim the loop is lowered [m].
BEYOND = 0.05
#: Forward step of the hands while lifting the loop off the table [m].
LEAD_IN = 0.02
#: Hold at the end of the scripted path, after the release [s].
END_HOLD = 0.2


def spread_routing_path(
    model: BeltModel,
    k: int = 5,
    spread: float = 0.055,
    speed: float = 0.25,
    dt: float = 0.01,
) -> tuple[np.ndarray, np.ndarray, float, tuple[int, int]]:
    """Hand-scripted two-grasp routing over pulley 2.

    Two hands take vertices k and n-k, lift the loop over pulley 2 with its strands spread to
    +-spread in y, lower it beyond pulley 2, pull it back against the far side and release.

    Args:
        model: The belt model (rest vertices, pulley 2, vertex radius).
        k: Hand a holds vertex k, hand b vertex n - k.
        spread: Half distance of the hands in y while carrying [m].
        speed: Largest hand speed of a segment [m/s].
        dt: Sample step of the path [s].

    Returns:
        times [s], positions (T, 2, 3) [m], release time [s], grasp vertices.
    """
    ia, ib = k, model.n_vertices - k
    pa, pb = model.rest_vertices[ia].copy(), model.rest_vertices[ib].copy()
    p2 = model.pulleys[1]
    x2, y2 = p2.center
    top = model.table_z + p2.flange_top + LIFT
    z = model.table_z + model.vertex_radius + LOW
    xe = x2 + p2.radius + BEYOND
    way = []
    for p, side in ((pa, 1.0), (pb, -1.0)):
        y = y2 + side * spread
        way.append([p, [p[0] + LEAD_IN, y, top], [xe, y, top], [xe, y, z], [x2, y, z]])
    return _waypoint_path(np.array(way).transpose(1, 0, 2), speed, dt) + ((ia, ib),)


def _waypoint_path(
    wps: np.ndarray, speed: float, dt: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Cosine-eased segments between waypoints (W, H, 3), hands in step; hold at the end."""
    ts, ps = [0.0], [wps[0]]
    for a, b in zip(wps[:-1], wps[1:], strict=True):
        seg = float(np.max(np.linalg.norm(b - a, axis=1))) / speed + 0.05
        n = max(2, int(math.ceil(seg / dt)))
        for j in range(1, n + 1):
            s = 0.5 * (1 - math.cos(math.pi * j / n))
            ts.append(ts[-1] + seg / n)
            ps.append(a + s * (b - a))
    release = ts[-1]
    ts.append(release + END_HOLD)
    ps.append(ps[-1])
    return np.array(ts), np.array(ps), release


def trace_vertices(
    model: BeltModel,
    times: np.ndarray,
    positions: np.ndarray,
    grasp_vertices: tuple[int, ...],
    vertices: list[int],
) -> np.ndarray:
    """Positions [m] of some belt vertices at the given times while the hands hold the belt.

    Args:
        model: The belt model.
        times: Increasing times [s] starting at 0, shape (T,).
        positions: Hand positions (T, H, 3) [m], starting at the grasped vertices.
        grasp_vertices: Vertex held by each hand.
        vertices: Vertices to record.

    Returns:
        Array (T, len(vertices), 3).
    """
    times = np.asarray(times, dtype=float)
    pos = np.asarray(positions, dtype=float).reshape(len(times), len(grasp_vertices), 3)
    mj = model.compile(tuple(grasp_vertices))
    data = mujoco.MjData(mj)
    grasp(mj, data, grasp_vertices)
    out = [data.flexvert_xpos[vertices].copy()]
    dt = mj.opt.timestep
    for t_next in times[1:]:
        while data.time < t_next - 1e-9:
            t = data.time + dt
            for h in range(pos.shape[1]):
                data.mocap_pos[h] = [np.interp(t, times, pos[:, h, j]) for j in range(3)]
            mujoco.mj_step(mj, data)
        out.append(data.flexvert_xpos[vertices].copy())
    return np.array(out)
