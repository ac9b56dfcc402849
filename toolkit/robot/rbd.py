"""Rigid-body kinematics and dynamics of a pin.Model as cached casadi SX functions.

Convention (identical to Pinocchio's, plus joint damping):

    tau = M(q) a + C(q, v) v + g(q) + armature * a + damping * v

where M, C, g come from the links' spatial inertias and ``model.gravity``, ``armature`` is
``model.armature`` (rotor inertia added to the diagonal of M, as pin.crba/pin.rnea/pin.aba do)
and ``damping`` is ``model.damping`` (viscous joint friction [N m s/rad] or [N s/m], which
Pinocchio's own algorithms ignore; MuJoCo's dof_damping). ``mass_matrix`` includes the armature,
``forward_dynamics`` solves the equation above for a. Spatial vectors are 6D with the linear part
first, expressed in each link's local frame (Featherstone / Pinocchio).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from toolkit.robot.joints import JointSpec, flatten_joint, joint_difference, joint_integrate, skew
from toolkit.robot.joints import joint_transform as _jcalc


@dataclass
class Link:
    """One elementary joint and the rigid body it moves (composite joints give several links).

    Attributes:
        parent: index of the parent link, -1 for the world.
        R0: fixed rotation from the parent link frame to this joint's frame.
        p0: fixed translation [m] of this joint's frame in the parent link frame.
        spec: the elementary joint.
        mass: mass [kg] carried by the link (zero for the inner links of a composite joint).
        h: first moment of mass [kg m] in the link frame (mass times centre of mass).
        Io: rotational inertia [kg m^2] about the link frame origin.
        joint_id: index of the Pinocchio joint this link belongs to.
    """

    parent: int
    R0: np.ndarray
    p0: np.ndarray
    spec: JointSpec
    mass: float
    h: np.ndarray
    Io: np.ndarray
    joint_id: int


def _inertia_arrays(inertia: pin.Inertia) -> tuple[float, np.ndarray, np.ndarray]:
    m, c, Ic = float(inertia.mass), np.asarray(inertia.lever), np.asarray(inertia.inertia)
    return m, m * c, Ic + m * (c @ c * np.eye(3) - np.outer(c, c))


def _snap(x: np.ndarray, tol: float) -> np.ndarray:
    x = np.array(x, dtype=float)
    x[np.abs(x) < tol] = 0.0
    return x


def build_links(model: pin.Model, snap: float = 1e-10) -> tuple[list[Link], dict[int, int]]:
    """Flatten a pin.Model into links (raises ModelError for unsupported joint types).

    Args:
        model: the Pinocchio model.
        snap: entries of the fixed joint placements smaller than this are set to zero, so that
            casadi drops the products with them (URDF angles of pi/2 written to 11 digits leave
            residues of 5e-12; the effect on positions is below snap [m]). 0 keeps them.

    Returns:
        The links (parents before children) and a map from Pinocchio joint id to the index of
        the last link of that joint (the link whose frame is the joint frame).
    """
    links: list[Link] = []
    last: dict[int, int] = {0: -1}
    for j in range(1, model.njoints):
        chain = flatten_joint(model.joints[j], model.names[j])
        parent = last[model.parents[j]]
        for k, (placement, spec) in enumerate(chain):
            X = model.jointPlacements[j] * placement if k == 0 else placement
            final = k == len(chain) - 1
            zero = (0.0, np.zeros(3), np.zeros((3, 3)))
            m, h, Io = _inertia_arrays(model.inertias[j]) if final else zero
            R0, p0 = _snap(X.rotation, snap), _snap(X.translation, snap)
            links.append(Link(parent, R0, p0, spec, m, h, Io, j))
            parent = len(links) - 1
        last[j] = parent
    return links, last


# ----------------------------------------------------------------------------- spatial algebra
# Motion (v, w) and force (f, n) pairs of 3 x k casadi matrices; (R, p) maps child to parent.


def _cross_cols(a: ca.SX, B: ca.SX) -> ca.SX:
    """A x B column by column (a: 3-vector, B: 3 x k)."""
    return ca.mtimes(skew(a), B)


def _motion_to_child(R: ca.SX, p: ca.SX, v: ca.SX, w: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Express a parent-frame twist in the child frame."""
    return ca.mtimes(R.T, v - _cross_cols(p, w)), ca.mtimes(R.T, w)


def _force_to_parent(R: ca.SX, p: ca.SX, f: ca.SX, n: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Express a child-frame wrench in the parent frame."""
    fp = ca.mtimes(R, f)
    return fp, ca.mtimes(R, n) + _cross_cols(p, fp)


def _inertia_times(link: Link, v: ca.SX, w: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Spatial inertia times a motion: momentum (f, n) about the link origin."""
    h = ca.DM(link.h)
    return link.mass * v - _cross_cols(h, w), ca.mtimes(ca.DM(link.Io), w) + _cross_cols(h, v)


def _inertia6(m: float | ca.SX, h: ca.SX, Io: ca.SX) -> ca.SX:
    Hx = skew(h)
    return ca.vertcat(ca.horzcat(m * ca.DM.eye(3), -Hx), ca.horzcat(Hx, Io))


def _motion_matrix(R: ca.SX, p: ca.SX) -> ca.SX:
    """6 x 6 matrix mapping parent-frame twists to child-frame twists."""
    Rt = R.T
    return ca.vertcat(ca.horzcat(Rt, -ca.mtimes(Rt, skew(p))), ca.horzcat(ca.SX.zeros(3, 3), Rt))


def _ldl_solve(D: ca.SX, B: ca.SX) -> ca.SX:
    """Solve D X = B for a small symmetric positive definite D by an LDL^T factorisation."""
    n = D.shape[0]
    L = [[ca.SX(0)] * n for _ in range(n)]
    d = [ca.SX(0)] * n
    for j in range(n):
        d[j] = D[j, j] - sum((L[j][k] ** 2 * d[k] for k in range(j)), ca.SX(0))
        L[j][j] = ca.SX(1)
        for i in range(j + 1, n):
            L[i][j] = (D[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    X = []
    for c in range(B.shape[1]):
        y = [ca.SX(0)] * n
        for i in range(n):
            y[i] = B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
        x = [ca.SX(0)] * n
        for i in reversed(range(n)):
            x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
        X.append(ca.vertcat(*x))
    return ca.horzcat(*X)


# ----------------------------------------------------------------------------- algorithms


class RigidBodyTree:
    """The flattened kinematic tree with casadi algorithms (inputs are SX column vectors)."""

    def __init__(self, model: pin.Model, snap: float = 1e-10) -> None:
        self.model = model
        self.links, self.last_link = build_links(model, snap)
        self.nq, self.nv = model.nq, model.nv
        self.armature = np.asarray(model.armature, float).copy()
        self.damping = np.asarray(model.damping, float).copy()
        self.gravity = np.asarray(model.gravity.linear, float).copy()

    def _q(self, q: ca.SX, link: Link) -> ca.SX:
        return q[link.spec.iq : link.spec.iq + link.spec.nq]

    def _v(self, v: ca.SX, link: Link) -> ca.SX:
        return v[link.spec.iv : link.spec.iv + link.spec.nv]

    def local_placements(self, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
        """Placement (R, p) of every link frame in its parent link frame."""
        out = []
        for link in self.links:
            Rj, pj = _jcalc(link.spec, self._q(q, link))
            R0, p0 = ca.DM(link.R0), ca.DM(link.p0)
            out.append((ca.mtimes(R0, Rj), p0 + ca.mtimes(R0, pj)))
        return out

    def world_placements(self, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
        """Placement (R, p) of every link frame in the world."""
        world: list[tuple[ca.SX, ca.SX]] = []
        for link, (R, p) in zip(self.links, self.local_placements(q), strict=True):
            if link.parent < 0:
                world.append((R, p))
            else:
                Rp, pp = world[link.parent]
                world.append((ca.mtimes(Rp, R), pp + ca.mtimes(Rp, p)))
        return world

    def frame_placement(self, frame_id: int, q: ca.SX) -> tuple[ca.SX, ca.SX]:
        """World rotation and position [m] of a Pinocchio frame."""
        frame = self.model.frames[frame_id]
        Rf, pf = ca.DM(frame.placement.rotation), ca.DM(frame.placement.translation)
        k = self.last_link[frame.parentJoint]
        if k < 0:
            return Rf, pf
        R, p = self.world_placements(q)[k]
        return ca.mtimes(R, Rf), p + ca.mtimes(R, pf)

    def frame_jacobian(self, frame_id: int, q: ca.SX) -> ca.SX:
        """World-aligned Jacobian (6 x nv, linear rows first) of a frame's origin."""
        frame = self.model.frames[frame_id]
        world = self.world_placements(q)
        k = self.last_link[frame.parentJoint]
        J = ca.SX.zeros(6, self.nv)
        if k < 0:
            return J
        R, p = world[k]
        pf = p + ca.mtimes(R, ca.DM(frame.placement.translation))
        while k >= 0:
            link = self.links[k]
            Rk, pk = world[k]
            S = ca.DM(link.spec.S)
            w = ca.mtimes(Rk, S[3:, :])
            v = ca.mtimes(Rk, S[:3, :]) - _cross_cols(pf - pk, w)
            J[:, link.spec.iv : link.spec.iv + link.spec.nv] = ca.vertcat(v, w)
            k = link.parent
        return J

    def rnea(self, q: ca.SX, v: ca.SX, a: ca.SX) -> ca.SX:
        """Joint forces [N m] or [N] tau(q, v, a) (see the module docstring)."""
        X = self.local_placements(q)
        n = len(self.links)
        vel: list = [None] * n
        acc: list = [None] * n
        frc: list = [None] * n
        g0 = (ca.DM(-self.gravity), ca.DM.zeros(3))
        for i, link in enumerate(self.links):
            R, p = X[i]
            pv, pw = (ca.DM.zeros(3), ca.DM.zeros(3)) if link.parent < 0 else vel[link.parent]
            pa, paw = g0 if link.parent < 0 else acc[link.parent]
            S = ca.DM(link.spec.S)
            vj = ca.mtimes(S, self._v(v, link))
            aj = ca.mtimes(S, self._v(a, link))
            vv, vw = _motion_to_child(R, p, pv, pw)
            vv, vw = vv + vj[:3], vw + vj[3:]
            av, aw = _motion_to_child(R, p, pa, paw)
            av = av + aj[:3] + ca.cross(vw, vj[:3]) + ca.cross(vv, vj[3:])
            aw = aw + aj[3:] + ca.cross(vw, vj[3:])
            vel[i], acc[i] = (vv, vw), (av, aw)
            hv, hw = _inertia_times(link, vv, vw)
            fa, na = _inertia_times(link, av, aw)
            frc[i] = [fa + ca.cross(vw, hv), na + ca.cross(vw, hw) + ca.cross(vv, hv)]
        tau = [None] * self.nv
        for i in reversed(range(n)):
            link = self.links[i]
            S = ca.DM(link.spec.S)
            t = ca.mtimes(S.T, ca.vertcat(*frc[i]))
            for k in range(link.spec.nv):
                tau[link.spec.iv + k] = t[k]
            if link.parent >= 0:
                fp, np_ = _force_to_parent(*X[i], *frc[i])
                frc[link.parent][0] += fp
                frc[link.parent][1] += np_
        tau_v = ca.vertcat(*tau) if tau else ca.SX.zeros(0, 1)
        return tau_v + ca.DM(self.armature) * a + ca.DM(self.damping) * v

    def crba(self, q: ca.SX) -> ca.SX:
        """Joint-space mass matrix M(q) (nv x nv, armature on the diagonal)."""
        X = self.local_placements(q)
        comp = [[ca.SX(link.mass), ca.DM(link.h), ca.DM(link.Io)] for link in self.links]
        for i in reversed(range(len(self.links))):
            par = self.links[i].parent
            if par < 0:
                continue
            m, h, Io = comp[i]
            R, p = X[i]
            hr = ca.mtimes(R, h)
            Px, Hx = skew(p), skew(hr)
            Io_p = ca.mtimes(ca.mtimes(R, Io), R.T) - ca.mtimes(Hx, Px) - ca.mtimes(Px, Hx)
            Io_p -= m * ca.mtimes(Px, Px)
            comp[par][0] += m
            comp[par][1] += hr + m * p
            comp[par][2] += Io_p
        M = ca.SX.zeros(self.nv, self.nv)
        for i, link in enumerate(self.links):
            m, h, Io = comp[i]
            S = ca.DM(link.spec.S)
            f = m * S[:3, :] - _cross_cols(h, S[3:, :])
            n = ca.mtimes(Io, S[3:, :]) + _cross_cols(h, S[:3, :])
            iv, nv = link.spec.iv, link.spec.nv
            M[iv : iv + nv, iv : iv + nv] = ca.mtimes(S.T, ca.vertcat(f, n))
            j = i
            while self.links[j].parent >= 0:
                f, n = _force_to_parent(*X[j], f, n)
                j = self.links[j].parent
                Sj = ca.DM(self.links[j].spec.S)
                jv, jn = self.links[j].spec.iv, self.links[j].spec.nv
                block = ca.mtimes(Sj.T, ca.vertcat(f, n))
                M[jv : jv + jn, iv : iv + nv] = block
                M[iv : iv + nv, jv : jv + jn] = block.T
        return M + ca.diag(ca.DM(self.armature))

    def aba(self, q: ca.SX, v: ca.SX, tau: ca.SX) -> ca.SX:
        """Forward dynamics a(q, v, tau) by the articulated-body algorithm."""
        X = self.local_placements(q)
        n = len(self.links)
        Xm = [_motion_matrix(R, p) for R, p in X]
        vel: list = [None] * n
        c: list = [None] * n
        IA: list = [None] * n
        pA: list = [None] * n
        for i, link in enumerate(self.links):
            S = ca.DM(link.spec.S)
            vj = ca.mtimes(S, self._v(v, link))
            vp = ca.SX.zeros(6) if link.parent < 0 else ca.mtimes(Xm[i], vel[link.parent])
            vi = vp + vj
            vel[i] = vi
            c[i] = ca.vertcat(
                ca.cross(vi[3:], vj[:3]) + ca.cross(vi[:3], vj[3:]), ca.cross(vi[3:], vj[3:])
            )
            hv, hw = _inertia_times(link, vi[:3], vi[3:])
            pA[i] = ca.vertcat(ca.cross(vi[3:], hv), ca.cross(vi[3:], hw) + ca.cross(vi[:3], hv))
            IA[i] = _inertia6(link.mass, ca.DM(link.h), ca.DM(link.Io))
        U: list = [None] * n
        DinvUt: list = [None] * n
        Dinv_u: list = [None] * n
        damp, arm = ca.DM(self.damping), ca.DM(self.armature)
        for i in reversed(range(n)):
            link = self.links[i]
            S = ca.DM(link.spec.S)
            sl = slice(link.spec.iv, link.spec.iv + link.spec.nv)
            U[i] = ca.mtimes(IA[i], S)
            D = ca.mtimes(S.T, U[i]) + ca.diag(arm[sl])
            u = tau[sl] - damp[sl] * v[sl] - ca.mtimes(S.T, pA[i])
            sol = _ldl_solve(D, ca.horzcat(U[i].T, u))
            DinvUt[i], Dinv_u[i] = sol[:, :6], sol[:, 6]
            if link.parent >= 0:
                Ia = IA[i] - ca.mtimes(U[i], DinvUt[i])
                pa = pA[i] + ca.mtimes(Ia, c[i]) + ca.mtimes(U[i], Dinv_u[i])
                IA[link.parent] += ca.mtimes(ca.mtimes(Xm[i].T, Ia), Xm[i])
                pA[link.parent] += ca.mtimes(Xm[i].T, pa)
        acc: list = [None] * n
        qdd = [None] * self.nv
        g0 = ca.vertcat(ca.DM(-self.gravity), ca.DM.zeros(3))
        for i, link in enumerate(self.links):
            S = ca.DM(link.spec.S)
            ap = g0 if link.parent < 0 else acc[link.parent]
            ai = ca.mtimes(Xm[i], ap) + c[i]
            qi = Dinv_u[i] - ca.mtimes(DinvUt[i], ai)
            acc[i] = ai + ca.mtimes(S, qi)
            for k in range(link.spec.nv):
                qdd[link.spec.iv + k] = qi[k]
        return ca.vertcat(*qdd) if qdd else ca.SX.zeros(0, 1)

    def integrate(self, q: ca.SX, v: ca.SX) -> ca.SX:
        """Q (+) v joint by joint (Pinocchio's pin.integrate)."""
        parts = [joint_integrate(k.spec, self._q(q, k), self._v(v, k)) for k in self.links]
        return ca.vertcat(*parts) if parts else ca.SX.zeros(0, 1)

    def difference(self, q0: ca.SX, q1: ca.SX) -> ca.SX:
        """q1 (-) q0 joint by joint (Pinocchio's pin.difference)."""
        parts = [joint_difference(k.spec, self._q(q0, k), self._q(q1, k)) for k in self.links]
        return ca.vertcat(*parts) if parts else ca.SX.zeros(0, 1)
