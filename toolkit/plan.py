"""The solution of a problem as data: time grids, named trajectories, parameters, solver stats."""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.errors import PlanFileError, ProblemError
from toolkit.fileio import atomic_write, json_default

FORMAT_VERSION = 1


@dataclass
class Plan:
    """A solved (or failed) plan; returned by every solve whatever happens.

    Trajectories are stored per phase under ``"<phase>/<name>"``: states at the N+1 nodes,
    controls and algebraic variables at the N interval ends (controls act on the interval
    before their sample). Use :meth:`x`, :meth:`u`, :meth:`y`, :meth:`t` to read them.

    Attributes:
        problem: name of the problem.
        status: "solved" (Ipopt converged and the toolkit's audit passed), or what went wrong:
            "acceptable" (Ipopt's acceptable level, audit not passed), "constraints_not_met",
            "complementarity_not_reached", "infeasible", "max_iterations", "time_limit",
            "error: ...", ... (Ipopt's raw statuses are in ``stats["ipopt_statuses"]``).
        phases: phase names in order.
        grid: number of intervals per phase.
        durations: phase durations [s].
        kinds: block name -> "state" | "control" | "algebraic".
        arrays: "<phase>/<name>" -> trajectory array; "p/<name>" -> parameter values.
        stats: iterations, homotopy log, timings [s], residuals, objective.
        w, lam_x, lam_g: raw NLP primal/dual vectors for warm starts (same structure only).
        signature: structure fingerprint of the NLP the vectors belong to.
        restarts: phases that do not continue the previous one (their first node is their
            own; concatenated trajectories keep it).
        meta: free-form JSON-serialisable metadata (task, scenario, parameters ...).
    """

    problem: str
    status: str
    phases: list[str]
    grid: dict[str, int]
    durations: dict[str, float]
    kinds: dict[str, str]
    arrays: dict[str, np.ndarray]
    stats: dict = field(default_factory=dict)
    w: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    signature: str = ""
    meta: dict = field(default_factory=dict)
    restarts: list = field(default_factory=list)

    def __repr__(self) -> str:
        """One line: problem, status, phases with grid and durations, and the trajectories."""
        phases = ", ".join(
            f"{ph} (N={self.grid.get(ph)}, {self.durations.get(ph, float('nan')):.3g} s)"
            for ph in self.phases
        )
        names = sorted(n for n in self.kinds if not n.startswith("_"))
        return (
            f"Plan({self.problem!r}, status={self.status!r}, phases=[{phases}], "
            f"trajectories={names})"
        )

    @property
    def success(self) -> bool:
        """True when the status is "solved"."""
        return self.status == "solved"

    # ------------------------------------------------------------------ access
    def _phases(self, phase: str | None) -> list[str]:
        if phase is None:
            return list(self.phases)
        if phase not in self.phases:
            raise ProblemError(f"unknown phase '{phase}'; phases: {self.phases}")
        return [phase]

    def t(self, phase: str | None = None) -> np.ndarray:
        """Node times [s] (N+1 per phase; shared switch nodes once when phase is None)."""
        out, t0 = [], 0.0
        for i, ph in enumerate(self.phases):
            nodes = t0 + np.linspace(0.0, self.durations[ph], self.grid[ph] + 1)
            if phase is None or ph == phase:
                keep = phase is not None or i == 0 or ph in self.restarts
                out.append(nodes if keep else nodes[1:])
            t0 += self.durations[ph]
        return np.concatenate(out)

    def t_intervals(self, phase: str | None = None) -> np.ndarray:
        """Times [s] of the interval ends, where controls and algebraic values are sampled."""
        out, t0 = [], 0.0
        for ph in self.phases:
            nodes = t0 + np.linspace(0.0, self.durations[ph], self.grid[ph] + 1)
            if phase is None or ph == phase:
                out.append(nodes[1:])
            t0 += self.durations[ph]
        return np.concatenate(out)

    def _get(self, name: str, kind: str, phase: str | None) -> np.ndarray:
        if self.kinds.get(name) != kind:
            known = sorted(n for n, k in self.kinds.items() if k == kind)
            raise ProblemError(f"plan has no {kind} named '{name}'; {kind}s: {known}")
        parts = [
            self.arrays[f"{ph}/{name}"]
            for ph in self._phases(phase)
            if f"{ph}/{name}" in self.arrays
        ]
        if not parts:
            raise ProblemError(f"'{name}' does not exist in phase {phase!r}")
        if kind == "state" and phase is None:
            names = [ph for ph in self.phases if f"{ph}/{name}" in self.arrays]
            parts = [
                p if (i == 0 or ph in self.restarts) else p[1:]
                for i, (ph, p) in enumerate(zip(names, parts, strict=True))
            ]
        return np.vstack(parts)

    def x(self, name: str, phase: str | None = None) -> np.ndarray:
        """State trajectory (K, n) at the nodes."""
        return self._get(name, "state", phase)

    def u(self, name: str, phase: str | None = None) -> np.ndarray:
        """Control trajectory (K, n) at the interval ends."""
        return self._get(name, "control", phase)

    def y(self, name: str, phase: str | None = None) -> np.ndarray:
        """Algebraic trajectory (K, n) at the interval ends."""
        return self._get(name, "algebraic", phase)

    def p(self, name: str) -> np.ndarray:
        """Parameter values (n,)."""
        key = f"p/{name}"
        if key not in self.arrays:
            known = sorted(k[2:] for k in self.arrays if k.startswith("p/"))
            raise ProblemError(f"plan has no parameter '{name}'; parameters: {known}")
        return self.arrays[key]

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(sum(self.durations.values()))

    def summary(self) -> str:
        """One line: status, objective, iterations, residuals, time."""
        s = self.stats
        return (
            f"{self.problem}: {self.status}, J={s.get('objective', float('nan')):.6g}, "
            f"{s.get('iterations', 0)} it, {s.get('homotopy_steps', 0)} homotopy steps, "
            f"defect {s.get('max_dynamics_defect', float('nan')):.1e}, "
            f"compl {s.get('max_complementarity_residual', float('nan')):.1e}, "
            f"{s.get('solve_time_s', float('nan')):.3f} s"
        )

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | os.PathLike) -> Path:
        """Write the plan to ``path`` (.npz with JSON metadata), atomically.

        Returns:
            The path written.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {
            "format_version": FORMAT_VERSION,
            "problem": self.problem,
            "status": self.status,
            "phases": self.phases,
            "grid": self.grid,
            "durations": self.durations,
            "kinds": self.kinds,
            "stats": self.stats,
            "signature": self.signature,
            "meta": self.meta,
            "restarts": list(self.restarts),
        }
        arrays = {f"a:{k}": np.asarray(v, dtype=float) for k, v in self.arrays.items()}
        for key in ("w", "lam_x", "lam_g"):
            val = getattr(self, key)
            if val is not None:
                arrays[f"raw:{key}"] = np.asarray(val, dtype=float)
        arrays["meta_json"] = np.array(json.dumps(meta, default=json_default))
        return atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays))

    @classmethod
    def load(cls, path: str | os.PathLike) -> Plan:
        """Read a plan written by :meth:`save` (never unpickles).

        Raises:
            PlanFileError: The file is missing, empty, truncated, not an .npz archive, or an
                archive without the plan's metadata; the message names the file.
        """
        path = Path(path)
        if not path.exists():
            raise PlanFileError(f"plan file not found: {path}")
        if path.is_dir():
            raise PlanFileError(f"{path} is a folder, not a plan file")
        if path.stat().st_size == 0:
            raise PlanFileError(f"{path} is not a plan file: it is empty")
        if not zipfile.is_zipfile(path):
            raise PlanFileError(
                f"{path} is not a plan file: not an .npz archive (truncated or another format)"
            )
        try:
            with np.load(path, allow_pickle=False) as data:
                if "meta_json" not in data.files:
                    raise PlanFileError(f"{path} is not a plan file: no plan metadata in it")
                meta = json.loads(str(data["meta_json"]))
                arrays = {k[2:]: data[k] for k in data.files if k.startswith("a:")}
                raw = {k[4:]: data[k] for k in data.files if k.startswith("raw:")}
        except PlanFileError:
            raise
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise PlanFileError(f"{path} is not a readable plan file: {exc}") from exc
        if not isinstance(meta, dict):
            raise PlanFileError(f"{path} is not a plan file: its metadata is not a JSON object")
        if meta.get("format_version") != FORMAT_VERSION:
            raise PlanFileError(f"{path}: unknown plan format {meta.get('format_version')!r}")
        try:
            return cls(
                problem=meta["problem"],
                status=meta["status"],
                phases=meta["phases"],
                grid={k: int(v) for k, v in meta["grid"].items()},
                durations={k: float(v) for k, v in meta["durations"].items()},
                kinds=meta["kinds"],
                arrays=arrays,
                stats=meta["stats"],
                w=raw.get("w"),
                lam_x=raw.get("lam_x"),
                lam_g=raw.get("lam_g"),
                signature=meta["signature"],
                meta=meta.get("meta", {}),
                restarts=list(meta.get("restarts", [])),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise PlanFileError(f"{path} is not a plan file: bad metadata ({exc!r})") from exc
