"""MuJoCo replay of a belt-routing hand path and the belt-drive checks (wrap, ratio)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.scene import HANDS
from toolkit.errors import DataError, SimulationError

#: Radial tolerance beyond r + r_v within which a belt vertex counts as wrapped [m] (chord sag).
WRAP_TOLERANCE = 0.01
#: Radial tolerance beyond r + r_v within which a belt vertex counts as touching [m].
TOUCH_TOLERANCE = 0.003
#: Whole-belt stretch above which a replay counts as failed (the belt would have to tear).
MAX_LENGTH_STRETCH = 0.05
#: Smallest wrap angle on each pulley of a routed belt [deg].
MIN_WRAP_DEG = 120.0
#: Largest relative error of the transmission ratio of a working drive.
MAX_RATIO_ERROR = 0.10
#: Largest distance [m] between a path's start and its grasped vertex.
START_TOLERANCE = 5e-3
#: The hands blend from the grasped vertex onto the path over this time [s].
BLEND_S = 0.1
#: Ramp-up of the drive before the measured revolution, and the coast after it [s]. 1 s, not
#: 0.3: a large pulley 2 is still spinning up after 0.3 s (x202_y103_r24_48, r2 = 0.048 m:
#: ratio 0.381 measured against r1 / r2 = 0.502 after 0.3 s, 0.482 after 1 s and 2 s).
RAMP_S, COAST_S = 1.0, 0.3
#: Tensioner control while the belt is routed (holds the slide at its retracted stop) [N].
RETRACT_FORCE = -1.0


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


def wrap_angles(model: BeltModel, mj: mujoco.MjModel, data: mujoco.MjData) -> list[float]:
    """Wrap angle [deg] of the belt on each pulley (docs/model_and_physics.md#belt-in-mujoco).

    The angular span of belt vertices within r + r_v + WRAP_TOLERANCE of the pulley axis, below
    the flange's top: 360 deg minus the largest empty angular gap between them.
    """
    verts = data.flexvert_xpos
    out = []
    for pul in model.pulleys:
        c = data.xpos[mj.body(pul.name).id]
        rel = verts[:, :2] - c[:2]
        dist = np.linalg.norm(rel, axis=1)
        low = verts[:, 2] < model.table_z + pul.flange_top
        near = (dist < pul.radius + model.vertex_radius + WRAP_TOLERANCE) & low
        if near.sum() < 2:
            out.append(0.0)
            continue
        ang = np.sort(np.arctan2(rel[near, 1], rel[near, 0]))
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]))
        out.append(float(np.degrees(2 * np.pi - gaps.max())))
    return out


def touches(model: BeltModel, mj: mujoco.MjModel, data: mujoco.MjData) -> list[bool]:
    """Whether any belt vertex is within TOUCH_TOLERANCE of each pulley's core surface."""
    verts = data.flexvert_xpos
    out = []
    for pul in model.pulleys:
        c = data.xpos[mj.body(pul.name).id]
        dist = np.linalg.norm(verts[:, :2] - c[:2], axis=1)
        low = verts[:, 2] < model.table_z + pul.core_top
        near = dist < pul.radius + model.vertex_radius + TOUCH_TOLERANCE
        out.append(bool(np.any(near & low)))
    return out


def stretch(model: BeltModel, data: mujoco.MjData) -> tuple[float, float]:
    """(largest edge stretch, whole-length stretch) of the belt, relative to the rest lengths."""
    v = data.flexvert_xpos
    e = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    return float((e / model.edge_lengths).max() - 1.0), float(e.sum() / model.belt_length - 1.0)


def _check_path(times, positions, release_time: float, grasp_vertices: tuple[int, ...]):
    """(times (T,), positions (T, H, 3)) as float arrays, or DataError naming the problem."""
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
    return times, pos


def grasp(mj: mujoco.MjModel, data: mujoco.MjData, grasp_vertices, start=None) -> list[int]:
    """Retract the tensioner, put each hand on its vertex and switch its connect on.

    Args:
        mj: Scene compiled with connects for ``grasp_vertices``.
        data: Its data at the initial state.
        grasp_vertices: Vertex held by each hand.
        start: (H, 3) planned start of each hand [m], checked against the vertices (or None).

    Returns:
        The equality ids of the grasps.

    Raises:
        DataError: A start is more than START_TOLERANCE from its vertex.
    """
    data.ctrl[mj.actuator("tensioner").id] = RETRACT_FORCE
    mujoco.mj_forward(mj, data)
    eq_ids = [mj.eq(f"{HANDS[h]}_{v}").id for h, v in enumerate(grasp_vertices)]
    for h, v in enumerate(grasp_vertices):
        if start is not None:
            gap = np.linalg.norm(start[h] - data.flexvert_xpos[v])
            if gap > START_TOLERANCE:
                raise DataError(f"hand {h} path starts {gap:.4f} m from belt vertex {v}")
        data.mocap_pos[h] = data.flexvert_xpos[v]
        data.eq_active[eq_ids[h]] = 1
    return eq_ids


def _carry(model, mj, data, times, pos, release_time, grasp_vertices, eq_ids, rec):
    """Drive the hands along the path, releasing at release_time; (edge, length, lag) maxima."""
    dt = mj.opt.timestep
    max_stretch, max_len, max_lag = 0.0, 0.0, 0.0
    offset = [data.flexvert_xpos[v] - pos[0, h] for h, v in enumerate(grasp_vertices)]
    while data.time < times[-1] - 1e-9:
        t = data.time + dt
        for h in range(pos.shape[1]):
            p = np.array([np.interp(t, times, pos[:, h, j]) for j in range(3)])
            data.mocap_pos[h] = p + offset[h] * max(0.0, 1.0 - t / BLEND_S)
        if t > release_time and data.eq_active[eq_ids[0]]:
            data.eq_active[eq_ids] = 0
        mujoco.mj_step(mj, data)
        rec(data)
        es, ls = stretch(model, data)
        max_stretch, max_len = max(max_stretch, es), max(max_len, ls)
        if data.eq_active[eq_ids[0]]:
            for h, v in enumerate(grasp_vertices):
                lag = np.linalg.norm(data.mocap_pos[h] - data.flexvert_xpos[v])
                max_lag = max(max_lag, float(lag))
    data.eq_active[eq_ids] = 0
    return max_stretch, max_len, max_lag


def drive_test(model: BeltModel, mj, data, settle_time, revolutions, rec=None) -> dict:
    """Tension, settle, turn pulley 1 ``revolutions`` times; wraps, contact and ratio.

    Runs on any compiled scene holding the belt scene's pulleys, tensioner and drive (the
    names of :func:`tasks.belt_drive.scene.scene_xml`). Returns ``wrap0`` (settled wrap angles
    [deg]), ``on_both``, ``center`` [m], ``ratio``, ``turned`` [rad], ``wrap1`` (after the
    revolutions [deg]) and ``stays``.
    """
    sc = model.scenario
    drive = mj.actuator("drive").id
    data.ctrl[mj.actuator("tensioner").id] = sc.tensioner_force
    _run(mj, data, settle_time, rec=rec)
    out = {"wrap0": wrap_angles(model, mj, data), "on_both": all(touches(model, mj, data))}
    c1, c2 = (data.xpos[mj.body(p.name).id] for p in model.pulleys)
    out["center"] = float(np.linalg.norm(c2[:2] - c1[:2]))
    j1, j2 = mj.joint("pulley1_hinge"), mj.joint("pulley2_hinge")
    _run(mj, data, RAMP_S, ctrl=(drive, sc.drive_speed), rec=rec)
    a1, a2 = data.qpos[j1.qposadr[0]], data.qpos[j2.qposadr[0]]
    turn = revolutions * 2 * math.pi / sc.drive_speed
    _run(mj, data, turn, ctrl=(drive, sc.drive_speed), rec=rec)
    d1 = data.qpos[j1.qposadr[0]] - a1
    d2 = data.qpos[j2.qposadr[0]] - a2
    data.ctrl[drive] = 0.0
    _run(mj, data, COAST_S, rec=rec)
    out["ratio"] = float(d2 / d1) if abs(d1) > 1e-6 else 0.0
    out["turned"] = float(d1)
    out["wrap1"] = wrap_angles(model, mj, data)
    out["stays"] = all(touches(model, mj, data)) and min(out["wrap1"]) >= MIN_WRAP_DEG
    return out


def replay_gripper_path(
    model: BeltModel,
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
        model: The belt model (its scene is compiled with the grasp connects).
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
    times, pos = _check_path(times, positions, release_time, grasp_vertices)
    mj = model.compile(tuple(grasp_vertices))
    data = mujoco.MjData(mj)
    eq_ids = grasp(mj, data, grasp_vertices, start=pos[0])
    rec = _Recorder(mj, record_dt)
    rec(data)
    carried = _carry(model, mj, data, times, pos, release_time, grasp_vertices, eq_ids, rec)
    max_stretch, max_len, max_lag = carried
    drv = drive_test(model, mj, data, settle_time, revolutions, rec)
    notes: list[str] = []
    if abs(drv["turned"]) < 0.9 * revolutions * 2 * math.pi:
        notes.append(f"pulley 1 turned only {math.degrees(drv['turned']):.0f} deg")
    exp = model.expected_ratio
    err = abs(drv["ratio"] / exp - 1.0)
    if max_len > MAX_LENGTH_STRETCH:
        notes.append(f"belt stretched {100 * max_len:.1f} % overall: the path needs more belt")
    ok = drv["on_both"] and drv["stays"] and min(drv["wrap0"]) >= MIN_WRAP_DEG
    ok = ok and err <= MAX_RATIO_ERROR and max_len <= MAX_LENGTH_STRETCH
    return BeltReplayReport(
        wrap_angle_deg=drv["wrap0"],
        wrap_angle_after_revolution_deg=drv["wrap1"],
        on_both_pulleys=drv["on_both"],
        stays_on=drv["stays"],
        transmission_ratio=drv["ratio"],
        expected_ratio=exp,
        ratio_error=float(err),
        center_distance_m=drv["center"],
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


def _run(mj: mujoco.MjModel, data: mujoco.MjData, duration: float, ctrl=None, rec=None) -> None:
    """Step for ``duration`` [s], with ``ctrl = (actuator id, value)`` set first."""
    if ctrl is not None:
        data.ctrl[ctrl[0]] = ctrl[1]
    for _ in range(int(round(duration / mj.opt.timestep))):
        mujoco.mj_step(mj, data)
        if rec is not None:
            rec(data)
    if not np.all(np.isfinite(data.qpos)):
        raise SimulationError("belt simulation diverged (non-finite state)")
