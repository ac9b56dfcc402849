"""Playback (meshcat HTML) and figures of a belt-routing plan over its MuJoCo replay."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from tasks.belt_drive.keypoints import KeypointBelt
from tasks.belt_drive.model import BeltModel
from toolkit.errors import DataError
from toolkit.plan import Plan


def plan_forces(belt: KeypointBelt, plan: Plan) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Belt tension, table and pulley forces of a plan over time [N] (for :func:`plot_belt_plan`).

    The pulley curves are, per pulley, the sum of the planned normal forces of the belt on
    it: at the keypoints (``f_n``) and at the segments' midpoints (``f_c``, where a phase has
    them), the contacts whose resultant the report gives as ``planned_contact_force_n``.

    Returns:
        label -> (interval end times (S,) [s], forces (S, n) [N]).
    """
    W = belt.force_unit
    t = plan.t_intervals()
    out = {}
    for key, label in (("f_el", "belt tension"), ("f_z", "table")):
        parts = [plan.y(f"{key}_{ph}", ph) for ph in plan.phases]
        width = max(v.shape[1] for v in parts)  # phase "seat" balances the hands' keypoints too
        v = np.vstack([np.pad(v, ((0, 0), (0, width - v.shape[1])), constant_values=np.nan)
                       for v in parts])  # fmt: skip
        out[label] = (t, W * v)
    rows = []
    for ph in plan.phases:
        total = plan.y(f"f_n_{ph}", ph).reshape(len(plan.t_intervals(ph)), -1, 2).sum(axis=1)
        if f"{ph}/f_c_{ph}" in plan.arrays:
            fc = plan.y(f"f_c_{ph}", ph)
            total = total + fc.reshape(len(fc), -1, 2).sum(axis=1)
        rows.append(total)
    pulleys = W * np.vstack(rows)
    for q in range(pulleys.shape[1]):
        out[f"pulley {q + 1}: sum of normal forces"] = (t, pulleys[:, q])
    return out


def write_belt_playback(
    path: str | os.PathLike,
    model: BeltModel,
    grasp_vertices: tuple[int, ...],
    recording: dict,
    plan_times: np.ndarray | None = None,
    keypoints: np.ndarray | None = None,
    hands: np.ndarray | None = None,
    label: str = "plan",
) -> Path:
    """Write a self-contained meshcat HTML: the simulated belt with the plan drawn over it.

    The MuJoCo replay (pulleys, tensioner, belt vertices, hands) moves the opaque scene; the
    planned hand positions are a translucent ghost of the two hands; the keypoint belt of the
    plan is a red closed polyline with its keypoints as spheres.

    Args:
        path: Destination .html file.
        model: The belt model of the replay.
        grasp_vertices: Grasped vertices of the replay (the scene's connect equalities).
        recording: ``BeltReplayReport.recording`` (times, xpos, xquat, body_names).
        plan_times: (T,) node times of the plan [s].
        keypoints: (T, K, 3) keypoint positions of the plan [m], in loop order.
        hands: (T, 2, 3) planned hand positions [m].
        label: Name of the ghost and markers ("plan", "scripted", ...).

    Returns:
        The HTML path.
    """
    from toolkit.viz import BodyTrajectory, CameraView, Marker, load_scene, write_animation_html

    if not recording or len(recording.get("times", ())) < 2:
        raise DataError("playback needs a replay recorded with record_dt")
    scene = load_scene(model.compile(tuple(grasp_vertices)))
    names = recording["body_names"]
    sim = BodyTrajectory.from_body_arrays(
        recording["times"], names[1:], recording["xpos"][:, 1:], recording["xquat"][:, 1:], "sim"
    )
    trajs, markers = [sim], []
    if plan_times is not None and hands is not None:
        trajs.append(
            BodyTrajectory(plan_times, {"hand": hands[:, 0], "hand2": hands[:, 1]}, name=label)
        )
    if plan_times is not None and keypoints is not None:
        markers.append(
            Marker(f"{label}_belt", keypoints, plan_times, kind="line", closed=True,
                   color=(0.9, 0.15, 0.1), radius=0.002, opacity=0.9)
        )  # fmt: skip
        markers.append(
            Marker(f"{label}_keypoints", keypoints, plan_times, color=(0.9, 0.15, 0.1),
                   radius=0.006, opacity=0.9)
        )  # fmt: skip
    cam = CameraView(azimuth_deg=-70.0, elevation_deg=50.0, target=(0.06, 0.0, 0.0))
    return write_animation_html(
        path, scene, trajs, markers, ghost_colors=[(0.9, 0.15, 0.1)], camera=cam, fps=30.0
    )


def plot_belt_plan(
    path: str | os.PathLike,
    model: BeltModel,
    times: np.ndarray,
    hands: np.ndarray,
    keypoints: np.ndarray | None = None,
    forces: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    title: str = "",
    contact_forces: list[float] | None = None,
) -> Path:
    """Figure: top view (pulleys, keypoint belt snapshots, hand paths), side view, forces.

    Args:
        path: Destination .png.
        model: The belt model (pulleys).
        times: (T,) node times [s].
        hands: (T, 2, 3) hand positions [m].
        keypoints: (T, K, 3) keypoint positions [m] (None: hands only).
        forces: name -> (times [s], values (S, n) [N]) curves for the third panel (the
            largest column of each; one column: the curve itself).
        title: Figure title.
        contact_forces: The report's resultant contact force per pulley at the plan's end
            [N], marked at the forces' last time (the numbers the console prints).

    Returns:
        The PNG path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from toolkit.viz import save_figure

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for pul in model.pulleys:
        c, r, rf = pul.center, pul.radius, pul.flange_radius
        ax[0].add_patch(plt.Circle(c, r, color="0.6"))
        ax[0].add_patch(plt.Circle(c, rf, color="0.6", fill=False))
        ax[1].add_patch(
            plt.Rectangle((c[0] - rf, model.table_z), 2 * rf, pul.flange_top, color="0.7")
        )
    if keypoints is not None:
        snaps = np.linspace(0, len(times) - 1, 5).astype(int)
        cmap = plt.get_cmap("viridis")
        for i, s in enumerate(snaps):
            loop = np.vstack([keypoints[s], keypoints[s][:1]])
            col = cmap(i / max(len(snaps) - 1, 1))
            ax[0].plot(loop[:, 0], loop[:, 1], "o-", ms=3, color=col, label=f"t={times[s]:.2f} s")
        ax[1].plot(keypoints[:, -1, 0], keypoints[:, -1, 2], "k--", label="strand middle")
    for h in range(hands.shape[1]):
        ax[0].plot(hands[:, h, 0], hands[:, h, 1], lw=2, label=f"hand {h}")
        ax[1].plot(hands[:, h, 0], hands[:, h, 2], lw=2, label=f"hand {h}")
    ax[0].set_aspect("equal")
    ax[0].set(xlabel="x [m]", ylabel="y [m]", title="top view")
    ax[0].legend(fontsize=7)
    ax[1].set_aspect("equal")
    ax[1].set(xlabel="x [m]", ylabel="z [m]", title="side view")
    ax[1].legend(fontsize=7)
    if forces:
        for name, (t, v) in forces.items():
            v = np.asarray(v)
            wide = v.ndim == 2 and v.shape[1] > 1
            y = np.nanmax(v, axis=1) if wide else v.ravel()
            ax[2].plot(t, y, label=f"{name} (largest)" if wide else name)
        t_end = max(float(np.max(t)) for t, _ in forces.values())
        for q, f in enumerate(contact_forces or ()):
            ax[2].plot([t_end], [f], "o" if q == 0 else "s", mfc="none", ms=8,
                       label=f"pulley {q + 1}: resultant at the end {f:.2f} N")  # fmt: skip
        ax[2].set(xlabel="t [s]", ylabel="force [N]", title="planned forces")
        ax[2].legend(fontsize=7)
    else:
        ax[2].axis("off")
    fig.suptitle(title)
    fig.tight_layout()
    out = save_figure(fig, path, dpi=90)
    plt.close(fig)
    return out
