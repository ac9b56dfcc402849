"""MuJoCo replay of a belt-routing gripper path and the belt-drive checks (wrap, ratio)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from tasks.belt_drive.scene import BeltLayout, scene_xml
from toolkit.errors import DataError, SimulationError

#: Radial tolerance beyond r + r_v within which a belt vertex counts as wrapped [m] (chord sag).
WRAP_TOLERANCE = 0.01
#: Radial tolerance beyond r + r_v within which a belt vertex counts as touching [m].
TOUCH_TOLERANCE = 0.003
#: Whole-belt stretch above which a replay counts as failed (the belt would have to tear).
MAX_LENGTH_STRETCH = 0.05
#: Hand names in the scene, in mocap order.
HANDS = ("hand", "hand2")


@dataclass
class BeltReplayReport:
    """What MuJoCo showed after the routing motion, the release and one revolution of pulley 1.

    Attributes:
        wrap_angle_deg: Wrap angle on pulley 1 and pulley 2 after settling [deg].
        wrap_angle_after_revolution_deg: The same after one revolution of pulley 1 [deg].
        on_both_pulleys: The settled belt touches both pulleys.
        stays_on: The belt still touches both pulleys with wrap >= 120 deg on each after pulley 1
            turned one full revolution.
        transmission_ratio: Measured omega2 / omega1 over the revolution (same sign = same
            direction).
        expected_ratio: r1 / r2.
        ratio_error: |transmission_ratio / expected_ratio - 1|.
        center_distance_m: Pulley centre distance after tensioning [m].
        max_edge_stretch: Largest relative stretch of a single edge during the replay (transient
            spikes at contacts reach 20-30 %).
        max_length_stretch: Largest relative stretch of the whole belt length during the replay;
            above MAX_LENGTH_STRETCH the path demanded more belt than there is (a failure).
        max_hand_lag_m: Largest distance between a hand and its grasped vertex while holding [m].
        sim_time_s: Simulated time [s].
        success: on_both_pulleys, stays_on, wrap >= 120 deg on both, ratio within 10 %.
    """

    wrap_angle_deg: list[float]
    wrap_angle_after_revolution_deg: list[float]
    on_both_pulleys: bool
    stays_on: bool
    transmission_ratio: float
    expected_ratio: float
    ratio_error: float
    center_distance_m: float
    max_edge_stretch: float
    max_length_stretch: float
    max_hand_lag_m: float
    sim_time_s: float
    success: bool
    notes: list[str] = field(default_factory=list)
    #: Recorded body poses when asked for (``record_dt``): times (S,), xpos (S, nbody, 3),
    #: xquat (S, nbody, 4), body_names; not part of :meth:`to_dict`.
    recording: dict | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """JSON-friendly dict (without the recording)."""
        out = asdict(self)
        out.pop("recording", None)
        return out


def build_model(layout: BeltLayout, grasp_vertices: tuple[int, ...]) -> mujoco.MjModel:
    """Compile the scene with connect equalities for the given vertices, anchored at the vertex.

    MuJoCo computes a connect's second anchor from the compile-time poses; the hands are moved
    onto the vertex before each grasp, so that anchor is reset to the hand's origin here.
    """
    model = mujoco.MjModel.from_xml_string(scene_xml(layout, grasp_vertices))
    for i in range(model.neq):
        if model.eq(i).name.startswith(HANDS):
            model.eq_data[i, 3:6] = 0.0
    return model


def wrap_angles(layout: BeltLayout, data: mujoco.MjData, model: mujoco.MjModel) -> list[float]:
    """Wrap angle [deg] of the belt on each pulley (REFERENCE.md definition).

    The angular span of belt vertices within r + r_v + WRAP_TOLERANCE of the pulley axis:
    360 deg minus the largest empty angular gap between them.
    """
    verts = data.flexvert_xpos
    out = []
    for body, radius in (("pulley1", layout.r1), ("pulley2", layout.r2)):
        c = data.xpos[model.body(body).id]
        rel = verts[:, :2] - c[:2]
        dist = np.linalg.norm(rel, axis=1)
        low = verts[:, 2] < c[2] + layout.pulley_height + layout.flange_thickness
        near = (dist < radius + layout.vertex_radius + WRAP_TOLERANCE) & low
        if near.sum() < 2:
            out.append(0.0)
            continue
        ang = np.sort(np.arctan2(rel[near, 1], rel[near, 0]))
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]))
        out.append(float(np.degrees(2 * np.pi - gaps.max())))
    return out


def touches(layout: BeltLayout, data: mujoco.MjData, model: mujoco.MjModel) -> list[bool]:
    """Whether any belt vertex is within TOUCH_TOLERANCE of each pulley's core surface."""
    verts = data.flexvert_xpos
    out = []
    for body, radius in (("pulley1", layout.r1), ("pulley2", layout.r2)):
        c = data.xpos[model.body(body).id]
        dist = np.linalg.norm(verts[:, :2] - c[:2], axis=1)
        low = verts[:, 2] < c[2] + layout.pulley_height
        out.append(bool(np.any((dist < radius + layout.vertex_radius + TOUCH_TOLERANCE) & low)))
    return out


def _stretch(layout: BeltLayout, data: mujoco.MjData) -> tuple[float, float]:
    """(max edge stretch, whole-length stretch) of the belt, relative."""
    v = data.flexvert_xpos
    e = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    return float(e.max() / layout.spacing - 1.0), float(e.sum() / layout.belt_length - 1.0)


def replay_gripper_path(
    layout: BeltLayout,
    times: np.ndarray,
    positions: np.ndarray,
    release_time: float,
    grasp_vertices: tuple[int, ...] = (0,),
    settle_time: float = 1.0,
    revolutions: float = 1.0,
    record_dt: float | None = None,
) -> BeltReplayReport:
    """Drive the hands along a path in MuJoCo, release, tension, turn pulley 1 and check the belt.

    Args:
        layout: Scene layout.
        times: Increasing sample times [s], shape (T,), starting at 0.
        positions: Hand positions [m], shape (T, 3) for one hand or (T, H, 3) for H <= 2 hands;
            hand h holds belt vertex grasp_vertices[h] from t = 0 until release_time. The path
            is linearly interpolated and must start at the grasped vertices' initial positions
            (within 5 mm; hands are snapped onto the vertices at t = 0).
        release_time: When the grasps are switched off [s].
        grasp_vertices: Belt vertex held by each hand.
        settle_time: Time with the tensioner pushing before the drive test [s].
        revolutions: Turns of pulley 1 in the drive test.
        record_dt: If given, record all body poses every record_dt [s] (for playback).

    Returns:
        The replay report.

    Raises:
        DataError: Bad shapes, times or a path that does not start at the vertices.
        SimulationError: The simulation diverged.
    """
    times = np.asarray(times, dtype=float)
    pos = np.asarray(positions, dtype=float)
    if pos.ndim == 2:
        pos = pos[:, None, :]
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[0] != times.shape[0] or times.ndim != 1:
        raise DataError(f"positions must be (T, 3) or (T, H, 3), T = len(times); got {pos.shape}")
    if pos.shape[1] != len(grasp_vertices) or pos.shape[1] > len(HANDS):
        raise DataError(f"{pos.shape[1]} hand paths for grasp vertices {grasp_vertices}")
    if times.size < 2 or np.any(np.diff(times) <= 0) or not np.all(np.isfinite(pos)):
        raise DataError("times must increase and positions must be finite")
    if not times[0] <= release_time <= times[-1]:
        raise DataError(f"release_time {release_time} outside [{times[0]}, {times[-1]}]")
    model = build_model(layout, tuple(grasp_vertices))
    data = mujoco.MjData(model)
    eq_ids = [model.eq(f"{HANDS[h]}_{v}").id for h, v in enumerate(grasp_vertices)]
    tens = model.actuator("tensioner").id
    drive = model.actuator("drive").id
    data.ctrl[tens] = -1.0
    mujoco.mj_forward(model, data)
    notes: list[str] = []
    for h, v in enumerate(grasp_vertices):
        gap = np.linalg.norm(pos[0, h] - data.flexvert_xpos[v])
        if gap > 5e-3:
            raise DataError(f"hand {h} path starts {gap:.4f} m from belt vertex {v}")
        data.mocap_pos[h] = data.flexvert_xpos[v]
        data.eq_active[eq_ids[h]] = 1
    dt = model.opt.timestep
    rec = _Recorder(model, record_dt)
    rec(data)
    max_stretch, max_len, max_lag = 0.0, 0.0, 0.0
    t_end = times[-1]
    offset = [data.flexvert_xpos[v] - pos[0, h] for h, v in enumerate(grasp_vertices)]
    while data.time < t_end - 1e-9:
        t = data.time + dt
        for h in range(pos.shape[1]):
            p = np.array([np.interp(t, times, pos[:, h, j]) for j in range(3)])
            data.mocap_pos[h] = p + offset[h] * max(0.0, 1.0 - t / 0.1)
        if t > release_time and data.eq_active[eq_ids[0]]:
            data.eq_active[eq_ids] = 0
        mujoco.mj_step(model, data)
        rec(data)
        es, ls = _stretch(layout, data)
        max_stretch, max_len = max(max_stretch, es), max(max_len, ls)
        if data.eq_active[eq_ids[0]]:
            for h, v in enumerate(grasp_vertices):
                lag = np.linalg.norm(data.mocap_pos[h] - data.flexvert_xpos[v])
                max_lag = max(max_lag, float(lag))
    data.eq_active[eq_ids] = 0
    data.ctrl[tens] = layout.tensioner_force
    _run(model, data, settle_time, rec=rec)
    wrap0 = wrap_angles(layout, data, model)
    on_both = all(touches(layout, data, model))
    c1, c2 = data.xpos[model.body("pulley1").id], data.xpos[model.body("pulley2").id]
    center = float(np.linalg.norm(c2[:2] - c1[:2]))
    j1, j2 = model.joint("pulley1_hinge"), model.joint("pulley2_hinge")
    ramp = 0.3
    _run(model, data, ramp, ctrl=(drive, layout.drive_speed), rec=rec)
    a1, a2 = data.qpos[j1.qposadr[0]], data.qpos[j2.qposadr[0]]
    turn = revolutions * 2 * math.pi / layout.drive_speed
    _run(model, data, turn, ctrl=(drive, layout.drive_speed), rec=rec)
    d1 = data.qpos[j1.qposadr[0]] - a1
    d2 = data.qpos[j2.qposadr[0]] - a2
    data.ctrl[drive] = 0.0
    _run(model, data, 0.3, rec=rec)
    ratio = float(d2 / d1) if abs(d1) > 1e-6 else 0.0
    if abs(d1) < 0.9 * revolutions * 2 * math.pi:
        notes.append(f"pulley 1 turned only {math.degrees(d1):.0f} deg")
    wrap1 = wrap_angles(layout, data, model)
    stays = all(touches(layout, data, model)) and min(wrap1) >= 120.0
    exp = layout.expected_ratio
    err = abs(ratio / exp - 1.0)
    if max_len > MAX_LENGTH_STRETCH:
        notes.append(f"belt stretched {100 * max_len:.1f} % overall: the path needs more belt")
    ok = on_both and stays and min(wrap0) >= 120.0 and err <= 0.10 and max_len <= MAX_LENGTH_STRETCH
    return BeltReplayReport(
        wrap_angle_deg=wrap0,
        wrap_angle_after_revolution_deg=wrap1,
        on_both_pulleys=on_both,
        stays_on=stays,
        transmission_ratio=ratio,
        expected_ratio=exp,
        ratio_error=float(err),
        center_distance_m=center,
        max_edge_stretch=max_stretch,
        max_length_stretch=max_len,
        max_hand_lag_m=max_lag,
        sim_time_s=float(data.time),
        success=bool(ok),
        notes=notes,
        recording=rec.result(),
    )


class _Recorder:
    """Samples body poses every ``period`` seconds of simulated time (no-op without one)."""

    def __init__(self, model: mujoco.MjModel, period: float | None):
        if period is not None and not period > 0:
            raise DataError(f"record_dt must be > 0 [s], got {period}")
        self.model, self.period, self.next = model, period, 0.0
        self.t, self.xpos, self.xquat = [], [], []

    def __call__(self, data: mujoco.MjData) -> None:
        if self.period is None or data.time < self.next - 1e-9:
            return
        self.t.append(float(data.time))
        self.xpos.append(data.xpos.copy())
        self.xquat.append(data.xquat.copy())
        self.next = data.time + self.period

    def result(self) -> dict | None:
        if self.period is None:
            return None
        names = [self.model.body(i).name for i in range(self.model.nbody)]
        return {
            "times": np.array(self.t),
            "xpos": np.array(self.xpos),
            "xquat": np.array(self.xquat),
            "body_names": names,
        }


def _run(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    duration: float,
    ctrl=None,
    rec: _Recorder | None = None,
) -> None:
    if ctrl is not None:
        data.ctrl[ctrl[0]] = ctrl[1]
    for _ in range(int(round(duration / model.opt.timestep))):
        mujoco.mj_step(model, data)
        if rec is not None:
            rec(data)
    if not np.all(np.isfinite(data.qpos)):
        raise SimulationError("belt simulation diverged (non-finite state)")


def spread_routing_path(
    layout: BeltLayout,
    k: int = 5,
    spread: float = 0.055,
    speed: float = 0.25,
    dt: float = 0.01,
    pull_back: float = 0.035,
) -> tuple[np.ndarray, np.ndarray, float, tuple[int, int]]:
    """Hand-scripted two-grasp routing over pulley 2.

    Two hands take vertices k and n-k, lift the loop over pulley 2 with its strands spread to
    +-spread in y, lower it beyond pulley 2, pull it back against the far side and release.

    Returns:
        times [s], positions (T, 2, 3) [m], release time [s], grasp vertices.
    """
    model = build_model(layout, ())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ia, ib = k, layout.n_vertices - k
    pa, pb = data.flexvert_xpos[ia].copy(), data.flexvert_xpos[ib].copy()
    top = layout.pulley_height + layout.flange_thickness + 0.03
    z = layout.vertex_radius + 0.007
    xe = layout.x2 + layout.r2 + 0.05
    y2 = layout.y2
    wa = [
        pa,
        [pa[0] + 0.02, y2 + spread, top],
        [xe, y2 + spread, top],
        [xe, y2 + spread, z],
        [layout.x2, y2 + spread, z],
    ]
    wb = [
        pb,
        [pb[0] + 0.02, y2 - spread, top],
        [xe, y2 - spread, top],
        [xe, y2 - spread, z],
        [layout.x2, y2 - spread, z],
    ]
    return _waypoint_path(np.array([wa, wb]).transpose(1, 0, 2), speed, dt) + ((ia, ib),)


def _waypoint_path(
    wps: np.ndarray, speed: float, dt: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Cosine-eased segments between waypoints (W, H, 3), hands in step; hold 0.2 s at the end."""
    ts, ps = [0.0], [wps[0]]
    for a, b in zip(wps[:-1], wps[1:], strict=True):
        seg = float(np.max(np.linalg.norm(b - a, axis=1))) / speed + 0.05
        n = max(2, int(math.ceil(seg / dt)))
        for j in range(1, n + 1):
            s = 0.5 * (1 - math.cos(math.pi * j / n))
            ts.append(ts[-1] + seg / n)
            ps.append(a + s * (b - a))
    release = ts[-1]
    ts.append(release + 0.2)
    ps.append(ps[-1])
    return np.array(ts), np.array(ps), release


def trace_vertices(
    layout: BeltLayout,
    times: np.ndarray,
    positions: np.ndarray,
    grasp_vertices: tuple[int, ...],
    vertices: list[int],
) -> np.ndarray:
    """Positions [m] of some belt vertices at the given times while the hands hold the belt.

    Args:
        layout: Scene layout.
        times: Increasing times [s] starting at 0, shape (T,).
        positions: Hand positions (T, H, 3) [m], starting at the grasped vertices.
        grasp_vertices: Vertex held by each hand.
        vertices: Vertices to record.

    Returns:
        Array (T, len(vertices), 3).
    """
    times = np.asarray(times, dtype=float)
    pos = np.asarray(positions, dtype=float).reshape(len(times), len(grasp_vertices), 3)
    model = build_model(layout, tuple(grasp_vertices))
    data = mujoco.MjData(model)
    data.ctrl[model.actuator("tensioner").id] = -1.0
    mujoco.mj_forward(model, data)
    for h, v in enumerate(grasp_vertices):
        data.mocap_pos[h] = data.flexvert_xpos[v]
        data.eq_active[model.eq(f"{HANDS[h]}_{v}").id] = 1
    out = [data.flexvert_xpos[vertices].copy()]
    dt = model.opt.timestep
    for t_next in times[1:]:
        while data.time < t_next - 1e-9:
            t = data.time + dt
            for h in range(pos.shape[1]):
                data.mocap_pos[h] = [np.interp(t, times, pos[:, h, j]) for j in range(3)]
            mujoco.mj_step(model, data)
        out.append(data.flexvert_xpos[vertices].copy())
    return np.array(out)
