"""Mass matrix and RNEA of the 7-DoF panda: casadi Function.map vs a loop over Pinocchio."""

from __future__ import annotations

import argparse
import importlib.metadata
import shutil
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page
from toolkit.robot.model import Robot

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks" / "rbd.md"

FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


def load_panda() -> Robot:
    """The example-robot-data panda with its fingers locked (7 DoF)."""
    share = Path(
        importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")
    )
    urdf = share / "example-robot-data/robots/panda_description/urdf/panda.urdf"
    return Robot.from_urdf(urdf, package_dirs=[share], lock_joints=FINGERS, geometry=False)


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def _jit_map(f: ca.Function, n: int) -> ca.Function:
    """The n-fold map of f compiled to C by casadi's jit (system compiler)."""
    args = [ca.MX.sym(f.name_in(i), f.size1_in(i), n) for i in range(f.n_in())]
    opts = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}}
    return ca.Function(f"{f.name()}_map{n}", args, [f.map(n)(*args)], opts)


def run(n: int = 1000, repeats: int = 7, seed: int = 0) -> dict:
    """Time M(q) and RNEA(q, v, a) over n random panda states.

    Returns:
        Medians over `repeats` runs in milliseconds for n evaluations: casadi's SX virtual
        machine through Function.map ("casadi_*_ms"), the same map compiled by casadi's jit
        when a C compiler is available ("casadi_jit_*_ms", else None), and a Python loop over
        pin.crba / pin.rnea ("pinocchio_*_ms"), plus the largest deviation between them.
    """
    robot = load_panda()
    model, data = robot.model, robot.model.createData()
    pin.seed(seed)
    rng = np.random.default_rng(seed)
    Q = np.array([pin.randomConfiguration(model) for _ in range(n)])
    V, A = rng.normal(size=(2, n, model.nv))
    fm, fr = robot.function("mass_matrix"), robot.function("rnea")
    Mmap, Rmap = fm.map(n), fr.map(n)
    Qt, Vt, At = Q.T.copy(), V.T.copy(), A.T.copy()

    def pin_crba() -> list:
        return [pin.crba(model, data, q) for q in Q]

    def pin_rnea() -> list:
        return [pin.rnea(model, data, q, v, a) for q, v, a in zip(Q, V, A, strict=True)]

    out: dict = {"robot": "panda (example-robot-data, fingers locked)", "nv": model.nv, "n": n}
    out["casadi_mass_matrix_ms"] = _median_ms(lambda: Mmap(Qt), repeats)
    out["casadi_rnea_ms"] = _median_ms(lambda: Rmap(Qt, Vt, At), repeats)
    out["pinocchio_mass_matrix_ms"] = _median_ms(pin_crba, repeats)
    out["pinocchio_rnea_ms"] = _median_ms(pin_rnea, repeats)
    out["casadi_jit_mass_matrix_ms"] = out["casadi_jit_rnea_ms"] = None
    if shutil.which("gcc") or shutil.which("cc"):
        t = time.perf_counter()
        Mjit, Rjit = _jit_map(fm, n), _jit_map(fr, n)
        Mjit(Qt), Rjit(Qt, Vt, At)
        out["jit_compile_s"] = time.perf_counter() - t
        out["casadi_jit_mass_matrix_ms"] = _median_ms(lambda: Mjit(Qt), repeats)
        out["casadi_jit_rnea_ms"] = _median_ms(lambda: Rjit(Qt, Vt, At), repeats)
    Mc = np.array(Mmap(Qt)).reshape(model.nv, n, model.nv)
    Mp = np.array([np.triu(M) + np.triu(M, 1).T for M in pin_crba()])
    out["max_mass_matrix_deviation"] = float(np.abs(Mc.transpose(1, 0, 2) - Mp).max())
    ref = np.array(pin_rnea()) + model.damping * V  # pin.rnea has no joint damping
    out["max_rnea_deviation"] = float(np.abs(np.array(Rmap(Qt, Vt, At)).T - ref).max())
    out["sx_instructions"] = {"mass_matrix": fm.n_instructions(), "rnea": fr.n_instructions()}
    return out


def _ms(x) -> str:
    return "-" if x is None else f"{x:.2f}"


def page_sections(res: dict) -> list[tuple[str, str]]:
    """The page of the benchmark: one table of the timings, the deviations, the sizes."""
    n = res["n"]
    rows = [
        (what, _ms(res[f"casadi_{key}_ms"]), _ms(res[f"casadi_jit_{key}_ms"]),
         _ms(res[f"pinocchio_{key}_ms"]))
        for what, key in (("mass matrix M(q)", "mass_matrix"), ("RNEA(q, v, a)", "rnea"))
    ]  # fmt: skip
    table = markdown_table(
        ("quantity", "casadi Function.map [ms]", "casadi map, jit-compiled [ms]",
         "Pinocchio, Python loop [ms]"), rows,
    )  # fmt: skip
    jit = res.get("jit_compile_s")
    text = (
        f"{res['robot']}, nv = {res['nv']}: median time of {n} evaluations at random states "
        f"(the casadi functions are `Robot.function(...)`, `-`: no C compiler for the jit).\n\n"
        f"{table}\n\n"
        f"Largest deviation from Pinocchio: mass matrix {res['max_mass_matrix_deviation']:.1e}, "
        f"RNEA {res['max_rnea_deviation']:.1e}. SX instructions: mass matrix "
        f"{res['sx_instructions']['mass_matrix']}, RNEA {res['sx_instructions']['rnea']}."
        + (f" jit compile time {jit:.1f} s." if jit is not None else "")
    )
    return [("casadi rigid-body functions against Pinocchio", text)]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line instead of argparse's usage dump
        print(f"error: {message} (command line; see --help)", file=sys.stderr)
        raise SystemExit(2)


def main(argv=None) -> int:
    """Run the benchmark; 0 when written, 2 for bad arguments (one ``error:`` line)."""
    parser = _Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="number of random configurations")
    parser.add_argument("--repeats", type=int, default=7, help="runs per timing (median)")
    parser.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    parser.add_argument("--no-page", action="store_true", help="do not write the page")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad argument (2, its line printed)
        return int(exc.code or 0)
    if args.n < 1 or args.repeats < 1:
        print(f"error: --n and --repeats must be >= 1, got {args.n} and {args.repeats} "
              "(--n / --repeats)", file=sys.stderr)  # fmt: skip
        return 2
    started = machine()
    res = run(args.n, args.repeats)
    out_dir = ROOT / "out" / "benchmark"
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / "rbd.json", res)
    if not args.no_page:
        title = "Rigid-body functions: casadi against Pinocchio"
        program = "python scripts/benchmark_rbd.py"
        write_page(args.page, title, argv, page_sections(res), program=program, started=started)
    for key, value in res.items():
        print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
