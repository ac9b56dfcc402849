"""Figures and playback of an arm-belt plan: hand paths, joints, torques, clearances; meshcat."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from tasks.arm_belt import clearance as cl
from tasks.arm_belt.execute import arm_paths
from tasks.arm_belt.model import ArmBeltModel
from tasks.arm_belt.solve import joint_paths, plan_reference
from toolkit.errors import DataError
from toolkit.plan import Plan

#: Colour of the plan's ghost in the playback.
GHOST = (0.9, 0.15, 0.1)


def ghost_poses(
    model: ArmBeltModel, plan: Plan, mj: mujoco.MjModel
) -> tuple[list, np.ndarray, np.ndarray]:
    """Arm body names and their planned poses at the plan's nodes: (names, xpos, xquat)."""
    d = mujoco.MjData(mj)
    names = [mj.body(i).name for i in range(mj.nbody)
             if mj.body(i).name.startswith(("left_", "right_"))]  # fmt: skip
    ids = [mj.body(n).id for n in names]
    Qs = joint_paths(plan, model)
    xpos, xquat = [], []
    for k in range(len(Qs[0])):
        for arm, Q in zip(model.arms, Qs, strict=True):
            for n, q in zip(arm.joints, Q[k], strict=True):
                d.qpos[mj.jnt_qposadr[mj.joint(f"{arm.name}_{n}").id]] = q
        mujoco.mj_kinematics(mj, d)
        xpos.append(d.xpos[ids].copy())
        xquat.append(d.xquat[ids].copy())
    return names, np.array(xpos), np.array(xquat)


def write_playback(path: str | os.PathLike, model: ArmBeltModel, plan: Plan,
                   recording: dict) -> Path:  # fmt: skip
    """Self-contained meshcat HTML: the MuJoCo run and the plan's arms as a ghost.

    The run moves both arms' meshes, the belt, the pulleys and the tensioner; the planned
    arm poses are drawn translucent over it.

    Raises:
        DataError: The recording is missing (execute with ``record_dt``).
    """
    from toolkit.viz import BodyTrajectory, CameraView, load_scene, write_animation_html

    if not recording or len(recording.get("times", ())) < 2:
        raise DataError("playback needs a run recorded with record_dt")
    ref = plan_reference(plan)
    mj = model.compile(ref.grasp_vertices)
    scene = load_scene(mj)
    names = recording["body_names"]
    sim = BodyTrajectory.from_body_arrays(recording["times"], names[1:], recording["xpos"][:, 1:],
                                          recording["xquat"][:, 1:], "sim")  # fmt: skip
    gnames, gpos, gquat = ghost_poses(model, plan, mj)
    # the ghost holds the release pose to the end of the run (it would jump back to qpos0)
    end = float(recording["times"][-1])
    gt = np.append(ref.times, max(end, ref.times[-1] + 1e-3))
    gpos, gquat = np.concatenate([gpos, gpos[-1:]]), np.concatenate([gquat, gquat[-1:]])
    ghost = BodyTrajectory.from_body_arrays(gt, gnames, gpos, gquat, "plan")
    cam = CameraView(azimuth_deg=-60.0, elevation_deg=35.0, target=(0.12, 0.0, 0.1))
    legend = [("MuJoCo run", (0.6, 0.6, 0.6)), ("plan (arms)", GHOST)]
    return write_animation_html(path, scene, [sim, ghost], ghost_colors=[GHOST], camera=cam,
                                fps=30.0, legend=legend, title="arm_belt")  # fmt: skip


def _panels(model: ArmBeltModel, plan: Plan) -> dict:
    """What the figure draws: grasp paths, joints, torque ratios, clearances per node."""
    ref = plan_reference(plan)
    Qs = joint_paths(plan, model)
    Vs = [plan.x(f"v_{a.name}") for a in model.arms]
    As = [plan.u(f"a_{a.name}") for a in model.arms]
    paths = arm_paths(model, ref, Qs, Vs, As)
    pairs = cl.all_pairs(model)
    rows = cl.measure(model, Qs, pairs)
    K = len(ref.times)

    def low(sel) -> np.ndarray:
        return np.array([min([r[k][0].distance for p, r in zip(pairs, rows, strict=True)
                              if sel(p) and r[k] is not None] or [cl.SCREEN])
                         for k in range(K)])  # fmt: skip

    arm_arm, others = low(lambda p: p.arm_arm), low(lambda p: not p.arm_arm)
    tau = [p.tau for p in paths]
    return {"ref": ref, "Qs": Qs, "tau": tau, "arm_arm": arm_arm, "obstacles": others}


def plot_plan(path: str | os.PathLike, model: ArmBeltModel, plan: Plan, title: str = "") -> Path:
    """Figure: grasp paths (top view), joints and torques against limits, Coal clearances.

    Every panel shows the plan at its nodes (the torques per interval).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from toolkit.viz import save_figure

    pn = _panels(model, plan)
    ref, t = pn["ref"], pn["ref"].times
    fig, ax = plt.subplots(1, 4, figsize=(20, 4.5))
    for pul in model.belt.pulleys:
        ax[0].add_patch(plt.Circle(pul.center, pul.radius, color="0.6"))
        ax[0].add_patch(plt.Circle(pul.center, pul.flange_radius, color="0.6", fill=False))
    for arm in model.arms:
        g = ref.grasp[:, arm.hand]
        ax[0].plot(g[:, 0], g[:, 1], lw=2, label=f"{arm.name} grasp")
    ax[0].set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="grasp paths (top view)")
    for arm, Q in zip(model.arms, pn["Qs"], strict=True):
        span = arm.q_hi - arm.q_lo
        ax[1].plot(t, (Q - arm.q_lo) / span, ls="-" if arm.name == "left" else "--")
    ax[1].set(ylim=(-0.05, 1.05), xlabel="t [s]", title="joints in their range (0 low, 1 high)")
    names = [
        Line2D([], [], color=f"C{j}", label=f"joint {j + 1}") for j in range(pn["Qs"][0].shape[1])
    ]
    styles = [Line2D([], [], color="k", ls="-" if a.name == "left" else "--", label=f"{a.name} arm")
              for a in model.arms]  # fmt: skip
    ax[1].legend(handles=names + styles, fontsize=7, ncol=3, loc="lower right")
    for arm, tau in zip(model.arms, pn["tau"], strict=True):
        ax[2].step(t[1:], np.abs(tau) / arm.effort, ls="-" if arm.name == "left" else "--")
    ax[2].axhline(1.0, color="r", lw=1)
    ax[2].set(xlabel="t [s]", title="|torque| / limit per joint (planned)")
    sc = model.scenario
    ax[3].plot(t, 1e3 * pn["arm_arm"], label="arm-arm")
    ax[3].plot(t, 1e3 * pn["obstacles"], label="arms-pulleys/tensioner/table")
    ax[3].axhline(1e3 * sc.arm_margin, color="C0", ls=":")
    ax[3].axhline(1e3 * sc.obstacle_margin, color="C1", ls=":")
    ax[3].set(
        xlabel="t [s]",
        ylabel="[mm]",
        title=f"Coal clearance (not measured beyond ~{1e3 * cl.SCREEN:.0f} mm)",
    )
    for a in (ax[0], ax[3]):
        a.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    out = save_figure(fig, path)
    plt.close(fig)
    return out
