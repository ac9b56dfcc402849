"""Belt-drive benchmark: seeded random two-pulley layouts planned from the geometric guess.

Each layout (pulley 2 at 0.15-0.30 m from pulley 1, within +-30 deg of the x axis, radii
0.02-0.05 m, the default belt) is planned and its hand path replayed in MuJoCo; a success is
a solved plan (complementarity residual <= 1e-6) whose replay routes the belt (both pulleys,
wrap >= 120 deg each, ratio within 10 % of r1 / r2). 2-10 s per layout on the coarse grid,
minutes on the fine one it falls back to (``tasks.belt_drive.tuning.DT_SCHEDULE``). Writes
the report file and the page docs/benchmarks/belt.md.

Usage:
    python scripts/benchmark_belt.py [--layouts 10] [--seed 0] [--dt 0.2 0.04] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import tasks.belt_drive as belt_drive
from tasks.belt_drive import random_layouts
from tasks.belt_drive.tuning import DT_SCHEDULE
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page

#: Layouts of the default run (``scripts/benchmark.py`` runs :func:`run` with it).
LAYOUTS = 2
PAGE = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "belt.md"


def one(scen, dts: tuple[float, ...] | None = None) -> dict:
    """Plan and replay one layout (on the grid steps ``dts`` [s], default the task's); its row."""
    model = belt_drive.load_model(scen)
    row = {"layout": scen.name, "x2": scen.x2, "y2": scen.y2, "r1": scen.r1, "r2": scen.r2,
           "belt_length_m": scen.belt_length}  # fmt: skip
    try:
        plan = belt_drive.plan(scen, model, **({"dt_schedule": dts} if dts else {}))
    except ToolkitError as err:
        return row | {"status": "error", "message": str(err), "success": False}
    st = plan.stats
    row |= {
        "status": plan.status,
        "solve_time_s": st.get("solve_time_s"),
        "build_time_s": st.get("build_time_s"),
        "iterations": st.get("iterations"),
        "max_complementarity_residual": st.get("max_complementarity_residual"),
        "iterations_per_s": (st.get("iterations") or 0) / max(st.get("solve_time_s") or 0, 1e-9),
        "dt_s": st.get("dt_s"),
        "attempts": st.get("attempts"),
    }
    ok = plan.success and st["max_complementarity_residual"] <= 1e-6
    if not ok:
        return row | {"success": False}
    sim = belt_drive.validate(plan, scen, model)
    row |= {k: sim[k] for k in ("on_both_pulleys", "wrap_angle_deg", "transmission_ratio",
                                "expected_ratio", "stays_on", "wrap_angle_after_revolution_deg",
                                "max_length_stretch", "notes", "success")}  # fmt: skip
    return row


def _median(rows: list, key: str) -> float | None:
    vals = [r[key] for r in rows if r.get(key) is not None]
    return float(np.median(vals)) if vals else None


def run(
    n: int = LAYOUTS, seed: int = 0, progress: bool = False, dts: tuple[float, ...] | None = None
) -> dict:
    """Plan and replay ``n`` seeded random layouts; success count and solve times."""
    rows = []
    for scen in random_layouts(n, seed):
        rows.append(one(scen, dts))
        if progress:
            r = rows[-1]
            print(f"{r['layout']}: {r['status']} solve {r.get('solve_time_s') or 0:.1f} s, "
                  f"wrap {r.get('wrap_angle_deg')}, ratio {r.get('transmission_ratio')} / "
                  f"{r.get('expected_ratio')}, success {r['success']}", file=sys.stderr,
                  flush=True)  # fmt: skip
    return {
        "layouts": n,
        "seed": seed,
        "guess": "geometry",
        "dt_schedule": list(dts or DT_SCHEDULE),
        "successes": sum(bool(r["success"]) for r in rows),
        "under_2_s": sum((r.get("solve_time_s") or 1e9) < 2.0 for r in rows),
        "target": "9 of 10 routed, solve < 2 s each",
        "median_solve_time_s": _median(rows, "solve_time_s"),
        "median_build_time_s": _median(rows, "build_time_s"),
        "median_iterations": _median(rows, "iterations"),
        "rows": rows,
    }


def _f(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def page_sections(result: dict) -> list[tuple[str, str]]:
    """The page: the summary of the run and one row per layout."""
    n = result["layouts"]
    summary = (
        f"{n} random layouts (seed {result['seed']}), planned from the `{result['guess']}` "
        f"guess on the grid steps {result['dt_schedule']} s tried in turn, each replayed in "
        f"MuJoCo. Routed (solved, on both pulleys, wrap >= 120 deg each, ratio within 10 %): "
        f"**{result['successes']} of {n}**; solves under 2 s: {result['under_2_s']} of {n}; "
        f"median solve {_f(result['median_solve_time_s'], '.2f')} s, median build "
        f"{_f(result['median_build_time_s'], '.2f')} s, median "
        f"{_f(result['median_iterations'], '.0f')} Ipopt iterations."
    )
    rows = []
    for r in result["rows"]:
        wrap = r.get("wrap_angle_deg")
        wraps = " / ".join(f"{w:.0f}" for w in wrap) if isinstance(wrap, list | tuple) else wrap
        ratio, expected = r.get("transmission_ratio"), r.get("expected_ratio")
        err = abs(ratio / expected - 1) if ratio and expected else None
        rows.append((r["layout"], f"{r['x2']:.3f}, {r['y2']:.3f}", f"{r['r1']:.3f} / {r['r2']:.3f}",
                     r["status"], _f(r.get("solve_time_s"), ".2f"), _f(r.get("iterations"), ".0f"),
                     r.get("dt_s"), wraps, _f(err, ".1%"), r.get("success")))  # fmt: skip
    head = ("layout", "pulley 2 at x, y [m]", "r1 / r2 [m]", "status", "solve [s]",
            "iterations", "grid step [s]", "wrap [deg]", "ratio error", "routed")  # fmt: skip
    return [("Random layouts", summary), ("Per layout", markdown_table(head, rows))]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--layouts", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/belt_drive/benchmark.json", help="report file")
    grids = "grid steps [s] tried in turn (default tasks.belt_drive.tuning.DT_SCHEDULE)"
    ap.add_argument("--dt", type=float, nargs="+", default=None, help=grids)
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    a = ap.parse_args()
    started = machine()
    if a.dt is not None and not all(math.isfinite(d) and d > 0 for d in a.dt):
        print(f"error: --dt needs positive grid steps [s], got {a.dt}", file=sys.stderr)
        sys.exit(2)
    result = run(a.layouts, a.seed, progress=True, dts=tuple(a.dt) if a.dt else None)
    write_json(Path(a.out), result)
    if not a.no_page:
        write_page(a.page, "Belt drive: random two-pulley layouts", None, page_sections(result),
                   program="python scripts/benchmark_belt.py", started=started)  # fmt: skip
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=2))
