"""MJCF corpus benchmark: the dm_control suite and the Menagerie arms loaded and checked vs MuJoCo.

For every model: whether ``Robot.from_mjcf`` loads it (without ``ignore``, or the refusal's
first line), the CPU time of loading [s], what it read (springs, dry-friction dofs, fixed
tendons, equalities, actuators), and the worst disagreement with MuJoCo over random states of
the mass matrix and bias forces (relative), passive forces and accelerations (relative), tendon
lengths / moment arms and equality residuals / Jacobians (absolute), see
toolkit.robot.mujoco_elements. Writes out/benchmark_mjcf_corpus.json and the page
docs/benchmarks/mjcf_corpus.md.

Usage: python scripts/benchmark_mjcf_corpus.py [--states 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from toolkit.errors import ModelError
from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_elements import element_errors

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks" / "mjcf_corpus.md"
GROUPS = ("mass_matrix", "bias", "passive_force", "acceleration", "actuator_force")
COUPLINGS = ("tendon_lengths", "tendon_jacobian", "equality_residual", "equality_jacobian")


def corpus() -> list[tuple[str, Path]]:
    """(name, path) of every suite model and the Menagerie arms."""
    import dm_control

    suite = Path(dm_control.__file__).resolve().parent / "suite"
    out = [(f"suite/{p.stem}", p) for p in sorted(suite.glob("*.xml"))]
    menagerie = ROOT / "models" / "menagerie"
    return out + [(f"menagerie/{n}", menagerie / f"{n}.xml") for n in ("panda", "fr3")]


def _random_state(m, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    qpos = m.qpos0 + 0.3 * rng.normal(size=m.nq)
    for j in range(m.njnt):
        kind, a = int(m.jnt_type[j]), int(m.jnt_qposadr[j])
        if kind < 2:  # free or ball: a unit quaternion
            sl = slice(a + 3, a + 7) if kind == 0 else slice(a, a + 4)
            qpos[sl] /= np.linalg.norm(qpos[sl])
        elif m.jnt_limited[j]:
            qpos[a] = np.clip(qpos[a], *m.jnt_range[j])
    return qpos, rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nu)


def measure(name: str, path: Path, states: int, seed: int) -> dict:
    """Load one model and compare it with MuJoCo at random states."""
    t0 = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = Robot.from_mjcf(path, geometry=False)
    except ModelError as exc:
        lines = str(exc).splitlines()
        return {"model": name, "loaded": False, "refused": lines[-1].lstrip("- ")}
    load_s = time.process_time() - t0
    rng, worst = np.random.default_rng(seed), {}
    t0 = time.process_time()
    for _ in range(states):
        for key, err in element_errors(robot, *_random_state(robot.mj_model, rng)).items():
            worst[key] = max(worst.get(key, 0.0), err)
    return {
        "model": name, "loaded": True, "nq": robot.nq, "nv": robot.nv, "load_cpu_s": load_s,
        "check_cpu_s": time.process_time() - t0, "springs": len(robot.elements.springs),
        "friction_dofs": int((robot.frictionloss > 0).sum()), "tendons": len(robot.tendons),
        "equalities": len(robot.equalities), "actuators": robot.nu, "errors": worst,
    }  # fmt: skip


def _fmt(x: float | None) -> str:
    return "" if x is None else f"{x:.1e}"


def page_sections(rows: list[dict], states: int) -> list[tuple[str, str]]:
    """The page: one table of the loaded models, one of the refused ones."""
    head = ["model", "nq / nv", "load CPU [s]", "springs", "friction dofs", "tendons",
            "equalities", "actuators", "M, bias, passive, qacc, actuator (rel.)",
            "tendons, equalities (abs.)"]  # fmt: skip
    loaded = []
    for r in (r for r in rows if r["loaded"]):
        e = r["errors"]
        dyn = max((e[k] for k in GROUPS if k in e), default=0.0)
        cpl = max((e[k] for k in COUPLINGS if e.get(k) is not None and k in e), default=None)
        loaded.append([r["model"], f"{r['nq']} / {r['nv']}", f"{r['load_cpu_s']:.2f}",
                       r["springs"], r["friction_dofs"], r["tendons"], r["equalities"],
                       r["actuators"], _fmt(dyn), _fmt(cpl) if r["tendons"] or r["equalities"]
                       else "-"])  # fmt: skip
    refused = [[r["model"], r["refused"]] for r in rows if not r["loaded"]]
    intro = (
        f"Worst difference from MuJoCo over {states} random states per model (no `ignore`). "
        "Relative errors are scaled by MuJoCo's largest entry; the couplings column is "
        "absolute ([m], [rad])."
    )
    return [
        ("Loaded", intro + "\n\n" + markdown_table(head, loaded)),
        ("Refused by name", markdown_table(["model", "refusal (its ignore key)"], refused)),
    ]


def main(argv: list[str] | None = None) -> int:
    """Run the corpus, write the JSON and the page; 2 with one error line on bad arguments."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=5, help="random states per model")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "benchmark_mjcf_corpus.json")
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if args.states < 1 or args.seed < 0:
        print("error: --states must be >= 1 and --seed >= 0", file=sys.stderr)
        return 2
    started = machine()
    rows = [measure(n, p, args.states, args.seed) for n, p in corpus()]
    write_json(args.out, {"states": args.states, "seed": args.seed, "models": rows})
    if not args.no_page:
        write_page(args.page, "MJCF corpus: dm_control suite and Menagerie arms vs MuJoCo",
                   argv, page_sections(rows, args.states),
                   program="python scripts/benchmark_mjcf_corpus.py", started=started)  # fmt: skip
    n_ok = sum(r["loaded"] for r in rows)
    print(f"{n_ok} of {len(rows)} models loaded; wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
