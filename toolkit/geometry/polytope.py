"""Polytope separation through the KKT conditions of the minimum-distance QP (PyRoboCOP style).

For convex polytopes with vertex matrices V1 (n1 x dim) and V2 (n2 x dim), the squared distance
is the QP ``min ½‖V1ᵀa1 − V2ᵀa2‖²`` over the simplices ``a_i >= 0, 1ᵀa_i = 1``. The QP is
convex, so its KKT conditions characterise the minimum exactly:

    V1 w + λ1 1 − ν1 = 0,   −V2 w + λ2 1 − ν2 = 0,   w = V1ᵀa1 − V2ᵀa2      (n1 + n2 rows)
    1ᵀa1 = 1,   1ᵀa2 = 1,   D = wᵀw                                          (3 rows)
    0 <= a ⊥ ν >= 0                                                          (n1 + n2 pairs)

with 2(n1 + n2) + 3 variables (a, ν, λ1, λ2, D). A lower bound ``D >= d_min²`` keeps the
polytopes apart. The QP distance is 0 for touching *and* overlapping polytopes (no penetration
depth), so ``d_min`` must be > 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.errors import GeometryError


@dataclass
class PolytopeKKT:
    """The KKT system of one polytope pair.

    Attributes:
        variables: name -> symbol: ``a`` (n1+n2 weights, a1 then a2), ``nu`` (n1+n2
            multipliers of a >= 0), ``lam`` (2 multipliers of the simplex rows), ``dsq``
            (squared distance [m²]).
        equations: the n1+n2+3 residual rows (= 0 at a KKT point).
        pairs: complementarity pairs (a_i, ν_i), n1+n2 of them, each ``0 <= a_i ⊥ ν_i >= 0``.
        bounds: name -> (lb, ub) arrays of the variables.
        n1, n2: vertex counts.
        scale: length scale L [m] of the rows (``nu`` and ``lam`` are in units of L²).
    """

    variables: dict
    equations: ca.SX
    pairs: list
    bounds: dict
    n1: int
    n2: int
    scale: float = 1.0

    @property
    def n_variables(self) -> int:
        """Number of scalar variables, 2(n1 + n2) + 3."""
        return sum(int(v.numel()) for v in self.variables.values())

    @property
    def distance_sq(self):
        """Squared distance variable D [m²]."""
        return self.variables["dsq"]


def _vertex_matrix(V, what: str):
    if isinstance(V, ca.SX | ca.MX):
        M = V
    else:
        try:
            M = ca.DM(np.asarray(V, dtype=float))
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"{what}: not a numeric vertex array") from exc
        if not np.all(np.isfinite(np.asarray(M))):
            raise GeometryError(f"{what}: non-finite vertices")
    if M.shape[1] not in (2, 3):
        raise GeometryError(f"{what}: expected shape (n, 2) or (n, 3), got {M.shape}")
    if M.shape[0] < 1:
        raise GeometryError(f"{what}: no vertices")
    return M


def transform_vertices(local_vertices, p, R):
    """World vertices (n, dim) of a polytope at pose (p, R): rows ``R v + p`` (casadi).

    Args:
        local_vertices: (n, dim) vertices [m] in the body frame (numbers).
        p: position (dim,) [m] (casadi or numbers).
        R: rotation (dim, dim) (casadi).
    """
    V = np.asarray(local_vertices, dtype=float)
    if V.ndim != 2 or V.shape[1] not in (2, 3):
        raise GeometryError(f"local vertices: expected shape (n, 2|3), got {V.shape}")
    p = ca.reshape(p if isinstance(p, ca.SX | ca.MX) else ca.DM(np.asarray(p, float)), 1, -1)
    if p.numel() != V.shape[1] or R.shape != (V.shape[1], V.shape[1]):
        raise GeometryError(f"pose does not match {V.shape[1]}D vertices")
    return ca.DM(V) @ R.T + ca.repmat(p, V.shape[0], 1)


def polytope_kkt(
    V1, V2, name: str = "poly", symbols: dict | None = None, scale: float = 1.0
) -> PolytopeKKT:
    """KKT system of the distance QP between two polytopes, as equations and pairs.

    Args:
        V1: (n1, dim) world vertices of polytope 1 [m] (casadi expression or numbers).
        V2: (n2, dim) world vertices of polytope 2 [m], same dim (2 or 3).
        name: prefix of the created symbols.
        symbols: optional existing symbols ``a, nu, lam, dsq`` (e.g. Phase algebraic variables);
            new SX symbols are created when None.
        scale: length scale L [m]; the stationarity and distance rows are divided by L², so
            ``nu`` and ``lam`` are in units of L² (O(1) when L is the polytopes' size). ``dsq``
            stays in m².

    Returns:
        The :class:`PolytopeKKT` (n1+n2+3 equations, n1+n2 pairs, 2(n1+n2)+3 variables).

    Raises:
        GeometryError: wrong vertex array shapes or mismatched dimensions.
    """
    V1, V2 = _vertex_matrix(V1, "V1"), _vertex_matrix(V2, "V2")
    if V1.shape[1] != V2.shape[1]:
        raise GeometryError(f"V1 is {V1.shape[1]}D but V2 is {V2.shape[1]}D")
    n1, n2 = V1.shape[0], V2.shape[0]
    n = n1 + n2
    sizes = _sizes(n)
    if symbols is None:
        symbols = {k: ca.SX.sym(f"{name}_{k}", s) for k, s in sizes.items()}
    for k, s in sizes.items():
        if k not in symbols or symbols[k].numel() != s:
            raise GeometryError(f"polytope_kkt: symbol '{k}' must have {s} entries")
    a, nu, lam, dsq = (symbols[k] for k in ("a", "nu", "lam", "dsq"))
    a1, a2, nu1, nu2 = a[:n1], a[n1:], nu[:n1], nu[n1:]
    if not np.isfinite(scale) or scale <= 0:
        raise GeometryError(f"polytope_kkt: scale must be > 0 [m], got {scale}")
    w = V1.T @ a1 - V2.T @ a2
    s2 = 1.0 / float(scale) ** 2
    eqs = ca.vertcat(
        s2 * (V1 @ w) + lam[0] - nu1,
        -s2 * (V2 @ w) + lam[1] - nu2,
        ca.sum1(a1) - 1,
        ca.sum1(a2) - 1,
        s2 * (dsq - ca.dot(w, w)),
    )
    pairs = [(a[i], nu[i]) for i in range(n)]
    return PolytopeKKT(dict(symbols), eqs, pairs, _bounds(n), n1, n2, float(scale))


def _sizes(n: int) -> dict[str, int]:
    """Variable sizes of the KKT system of two polytopes with n vertices in all."""
    return {"a": n, "nu": n, "lam": 2, "dsq": 1}


def _bounds(n: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Variable bounds of the KKT system: simplex weights, multipliers, squared distance."""
    return {
        "a": (np.zeros(n), np.ones(n)),
        "nu": (np.zeros(n), np.full(n, np.inf)),
        "lam": (np.full(2, -np.inf), np.full(2, np.inf)),
        "dsq": (np.zeros(1), np.full(1, np.inf)),
    }


def kkt_point(V1, V2, scale: float = 1.0) -> dict:
    """Numeric KKT point (a, nu, lam, dsq) of the distance QP for fixed vertices (warm start).

    Solves the QP with casadi's ``qrqp`` and recovers the multipliers in closed form:
    ``λ1 = −min(V1 w)``, ``ν1 = V1 w + λ1`` (and the same with −V2 w for polytope 2).

    Args:
        V1: (n1, dim) numeric world vertices [m] of polytope 1.
        V2: (n2, dim) numeric world vertices [m] of polytope 2.
        scale: length scale L [m] of :func:`polytope_kkt` (``nu``, ``lam`` are divided by L²).
    """
    V1 = np.asarray(_vertex_matrix(V1, "V1"))
    V2 = np.asarray(_vertex_matrix(V2, "V2"))
    if V1.shape[1] != V2.shape[1]:
        raise GeometryError(f"V1 is {V1.shape[1]}D but V2 is {V2.shape[1]}D")
    n1, n2 = len(V1), len(V2)
    M = np.hstack([V1.T, -V2.T])
    A = np.zeros((2, n1 + n2))
    A[0, :n1], A[1, n1:] = 1.0, 1.0
    H = M.T @ M + 1e-12 * np.eye(n1 + n2)
    qp = {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}
    solver = ca.conic("kkt_qp", "qrqp", qp, {"print_iter": False, "print_header": False})
    x0 = np.r_[np.full(n1, 1 / n1), np.full(n2, 1 / n2)]
    sol = solver(h=H, g=np.zeros(n1 + n2), a=A, lba=1, uba=1, lbx=0, ubx=1, x0=x0)
    a = np.clip(np.asarray(sol["x"]).ravel(), 0.0, 1.0)
    a[:n1] /= a[:n1].sum()
    a[n1:] /= a[n1:].sum()
    w = M @ a
    g1, g2 = V1 @ w, -V2 @ w
    lam = np.array([-g1.min(), -g2.min()])
    nu = np.r_[g1 + lam[0], g2 + lam[1]]
    s2 = 1.0 / float(scale) ** 2
    return {"a": a, "nu": s2 * nu, "lam": s2 * lam, "dsq": np.array([w @ w])}


def default_scale(V1, V2) -> float:
    """Length scale [m]: bounding-box diagonal of the first numeric vertex set, else 1."""
    for V in (V1, V2):
        if isinstance(V, ca.DM) or not isinstance(V, ca.SX | ca.MX):
            v = np.asarray(V, dtype=float)
            size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
            if size > 0:
                return size
    return 1.0


def add_polytope_separation(
    phase, V1, V2, d_min: float, name: str = "sep", guess=None, scale: float | None = None
):
    """Add polytope separation ``dist(P1, P2) >= d_min`` to a Phase as KKT + complementarity.

    Declares phase-local algebraic variables ``<phase>_<name>_{a,nu,lam,dsq}``, adds the
    n1+n2+3 KKT equations, the n1+n2 pairs ``0 <= a ⊥ ν >= 0`` (by bound, eq. 1c semantics)
    and the path constraint ``d_min² − D <= 0``.

    Args:
        phase: a ``toolkit.problem.Phase``.
        V1: (n1, dim) world vertices [m] of polytope 1, SX in the phase's variables or numbers.
        V2: (n2, dim) world vertices [m] of polytope 2.
        d_min: minimum distance [m], > 0 (the QP distance is 0 in contact and in overlap).
        name: name of this separation constraint.
        guess: optional dict of guesses for ``a, nu, lam, dsq`` (e.g. from :func:`kkt_point`
            with the same ``scale``).
        scale: length scale [m] of the KKT rows (see :func:`polytope_kkt`); default: the size
            (bounding-box diagonal) of whichever vertex set is numeric, else 1.

    Returns:
        The :class:`PolytopeKKT` with the phase's symbols.
    """
    if not np.isfinite(d_min) or d_min <= 0:
        raise GeometryError(f"{name}: d_min must be > 0 [m] (got {d_min}); see module docs")
    V1, V2 = _vertex_matrix(V1, "V1"), _vertex_matrix(V2, "V2")
    if scale is None:
        scale = default_scale(V1, V2)
    n = V1.shape[0] + V2.shape[0]
    bounds = _bounds(n)
    guess = guess or {}
    default = {
        "a": np.r_[np.full(V1.shape[0], 1 / V1.shape[0]), np.full(V2.shape[0], 1 / V2.shape[0])],
        "nu": np.zeros(n),
        "lam": np.zeros(2),
        "dsq": np.full(1, d_min**2),
    }
    base = f"{phase.name}_{name}"
    syms = {}
    for k, s in _sizes(n).items():
        lb, ub = bounds[k]
        g = guess.get(k, default[k])
        syms[k] = phase.algebraic(f"{base}_{k}", s, lb=lb, ub=ub, guess=np.asarray(g, float))
    kkt = polytope_kkt(V1, V2, name, syms, scale)
    phase.equation(kkt.equations)
    phase.complementarity((f"{base}_a", "lower"), (f"{base}_nu", "lower"))
    phase.path(d_min**2 - kkt.distance_sq)
    return kkt
