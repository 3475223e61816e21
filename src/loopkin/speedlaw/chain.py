"""Compiled kernels of a serial chain for the joint path (:mod:`loopkin.speedlaw.joint_path`): its tool Jacobians,
J̇ q̇ and RNEA (:func:`chain_jacobians`, :func:`chain_drifts`, :func:`chain_rnea`), over a chain of revolute or
prismatic joints described by plain arrays (numba, cached on disk; checked against Pinocchio in
tests/test_speed_law_chain.py)."""

from __future__ import annotations

from typing import Any

import numpy as np

from loopkin.speedlaw.jit import njit


@njit
def _rotation(kind: int, ux: float, uy: float, uz: float, q: float, out: Any) -> None:
    """The joint's own rotation into ``out`` (3, 3): about the unit axis u by q (Rodrigues) for a revolute joint
    (``kind`` 0), the identity for a prismatic one."""
    if kind != 0:
        for r in range(3):
            for k in range(3):
                out[r, k] = 1.0 if r == k else 0.0
        return
    c, s = np.cos(q), np.sin(q)
    t = 1.0 - c
    out[0, 0], out[0, 1], out[0, 2] = c + ux * ux * t, ux * uy * t - uz * s, ux * uz * t + uy * s
    out[1, 0], out[1, 1], out[1, 2] = uy * ux * t + uz * s, c + uy * uy * t, uy * uz * t - ux * s
    out[2, 0], out[2, 1], out[2, 2] = uz * ux * t - uy * s, uz * uy * t + ux * s, c + uz * uz * t


@njit
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@njit
def chain_rnea(
    q: Any,
    dq: Any,
    ddq: Any,
    parent: Any,
    kind: Any,
    axis: Any,
    Rp: Any,
    pp: Any,
    mass: Any,
    com: Any,
    inertia: Any,
    armature: Any,
    gravity: Any,
    g_out: Any,
    a_out: Any,
    b_out: Any,
) -> None:
    """The effort coefficients of a serial chain of one-coordinate joints at N samples, one pass per sample:
    ``g_out`` = RNEA(q, 0, 0) (gravity), ``a_out`` = RNEA(q, 0, q′) − g = M q′ and ``b_out`` = RNEA(q, q′, q″) − g
    (all (N, nv)).

    Pinocchio's recursive Newton–Euler algorithm in the joints' local frames (the recursion and frames of
    ``pin.rnea``; the sums run in another order, so equal to round-off): joint j ≥ 1 (coordinate j − 1) has parent
    ``parent[j]`` (0: the base), ``kind[j]`` 0 revolute about / 1 prismatic along the unit ``axis[j]`` (3,), its
    placement (``Rp[j]`` (3, 3), ``pp[j]`` (3,)) in the parent's frame; its body has ``mass[j]``, centre of mass
    ``com[j]`` (3,) and rotational inertia about it ``inertia[j]`` (3, 3) in the joint's frame; ``armature`` (nv,)
    times q̈ is added as Pinocchio does; ``gravity`` (3,) is the model's (the base accelerates by −g). The three
    share the kinematics and are carried as separate linear parts: gravity alone, q′ as acceleration at rest
    without gravity (M q′), the full motion without gravity — so a and b need no subtraction of g.
    """
    nj = parent.size
    R = np.empty((nj, 3, 3))  # rotation of joint j's frame in its parent's
    P = np.empty((nj, 3))  # origin of joint j's frame in its parent's
    Rj = np.empty((3, 3))
    M = np.zeros((4, nj, 6))  # (linear, angular) motions: velocity; accelerations from g, from q′, of the motion
    F = np.zeros((3, nj, 6))  # (linear, angular) forces of the three accelerations
    n = q.shape[0]
    for i in range(n):
        for j in range(1, nj):
            k = j - 1
            ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
            _rotation(kind[j], ux, uy, uz, q[i, k], Rj)
            for r in range(3):
                for c in range(3):
                    R[j, r, c] = Rp[j, r, 0] * Rj[0, c] + Rp[j, r, 1] * Rj[1, c] + Rp[j, r, 2] * Rj[2, c]
                P[j, r] = pp[j, r]
                if kind[j] != 0:
                    P[j, r] += (Rp[j, r, 0] * ux + Rp[j, r, 1] * uy + Rp[j, r, 2] * uz) * q[i, k]
            # the parent's motions in this frame: linear' = Rᵀ (linear − p × angular), angular' = Rᵀ angular
            lam = parent[j]
            for m in range(4):
                if lam == 0:
                    w0, w1, w2 = 0.0, 0.0, 0.0
                    l0, l1, l2 = (-gravity[0], -gravity[1], -gravity[2]) if m == 1 else (0.0, 0.0, 0.0)
                else:
                    l0, l1, l2 = M[m, lam, 0], M[m, lam, 1], M[m, lam, 2]
                    w0, w1, w2 = M[m, lam, 3], M[m, lam, 4], M[m, lam, 5]
                c0, c1, c2 = _cross(P[j, 0], P[j, 1], P[j, 2], w0, w1, w2)
                l0, l1, l2 = l0 - c0, l1 - c1, l2 - c2
                for r in range(3):
                    M[m, j, r] = R[j, 0, r] * l0 + R[j, 1, r] * l1 + R[j, 2, r] * l2
                    M[m, j, 3 + r] = R[j, 0, r] * w0 + R[j, 1, r] * w1 + R[j, 2, r] * w2
            # the joint's own terms: S q̇ in the velocity, S q′ at rest, S q″ + v × S q̇ in the motion's acceleration
            off = 3 if kind[j] == 0 else 0  # S = (0, u) revolute, (u, 0) prismatic
            v, w = dq[i, k], ddq[i, k]
            s0, s1, s2 = ux * v, uy * v, uz * v
            M[0, j, off] += s0
            M[0, j, off + 1] += s1
            M[0, j, off + 2] += s2
            M[2, j, off] += s0
            M[2, j, off + 1] += s1
            M[2, j, off + 2] += s2
            # v × (m_lin, m_ang) = (ω × m_lin + v_lin × m_ang, ω × m_ang) with m = S q̇
            vl0, vl1, vl2 = M[0, j, 0], M[0, j, 1], M[0, j, 2]
            vw0, vw1, vw2 = M[0, j, 3], M[0, j, 4], M[0, j, 5]
            t0, t1, t2 = _cross(vw0, vw1, vw2, s0, s1, s2)
            if off == 3:
                r0, r1, r2 = _cross(vl0, vl1, vl2, s0, s1, s2)
                M[3, j, 0] += r0
                M[3, j, 1] += r1
                M[3, j, 2] += r2
                M[3, j, 3] += t0 + ux * w
                M[3, j, 4] += t1 + uy * w
                M[3, j, 5] += t2 + uz * w
            else:
                M[3, j, 0] += t0 + ux * w
                M[3, j, 1] += t1 + uy * w
                M[3, j, 2] += t2 + uz * w
            # f = I a: I (l, ω) = (m (l − c × ω), I_c ω + c × f_lin)
            mj = mass[j]
            g0, g1, g2 = com[j, 0], com[j, 1], com[j, 2]
            for m in range(4):
                e0, e1, e2 = _cross(g0, g1, g2, M[m, j, 3], M[m, j, 4], M[m, j, 5])
                f0, f1, f2 = mj * (M[m, j, 0] - e0), mj * (M[m, j, 1] - e1), mj * (M[m, j, 2] - e2)
                h0, h1, h2 = _cross(g0, g1, g2, f0, f1, f2)
                o0, o1, o2 = M[m, j, 3], M[m, j, 4], M[m, j, 5]
                n0 = inertia[j, 0, 0] * o0 + inertia[j, 0, 1] * o1 + inertia[j, 0, 2] * o2 + h0
                n1 = inertia[j, 1, 0] * o0 + inertia[j, 1, 1] * o1 + inertia[j, 1, 2] * o2 + h1
                n2 = inertia[j, 2, 0] * o0 + inertia[j, 2, 1] * o1 + inertia[j, 2, 2] * o2 + h2
                if m == 0:  # the motion's bias v ×* I v = (ω × f, ω × n + v_lin × f), kept for row 3
                    c0, c1, c2 = _cross(vw0, vw1, vw2, f0, f1, f2)
                    d0, d1, d2 = _cross(vw0, vw1, vw2, n0, n1, n2)
                    e0, e1, e2 = _cross(vl0, vl1, vl2, f0, f1, f2)
                    b0, b1, b2, b3, b4, b5 = c0, c1, c2, d0 + e0, d1 + e1, d2 + e2
                    continue
                F[m - 1, j, 0], F[m - 1, j, 1], F[m - 1, j, 2] = f0, f1, f2
                F[m - 1, j, 3], F[m - 1, j, 4], F[m - 1, j, 5] = n0, n1, n2
            F[2, j, 0] += b0
            F[2, j, 1] += b1
            F[2, j, 2] += b2
            F[2, j, 3] += b3
            F[2, j, 4] += b4
            F[2, j, 5] += b5
        # backward: τ = Sᵀ f; the parent's f += the placement's action (R f_lin, R f_ang + p × R f_lin)
        for j in range(nj - 1, 0, -1):
            k = j - 1
            off = 3 if kind[j] == 0 else 0
            ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
            g_out[i, k] = ux * F[0, j, off] + uy * F[0, j, off + 1] + uz * F[0, j, off + 2]
            a_out[i, k] = ux * F[1, j, off] + uy * F[1, j, off + 1] + uz * F[1, j, off + 2] + armature[k] * dq[i, k]
            b_out[i, k] = ux * F[2, j, off] + uy * F[2, j, off + 1] + uz * F[2, j, off + 2] + armature[k] * ddq[i, k]
            lam = parent[j]
            if lam == 0:
                continue
            for m in range(3):
                l0 = R[j, 0, 0] * F[m, j, 0] + R[j, 0, 1] * F[m, j, 1] + R[j, 0, 2] * F[m, j, 2]
                l1 = R[j, 1, 0] * F[m, j, 0] + R[j, 1, 1] * F[m, j, 1] + R[j, 1, 2] * F[m, j, 2]
                l2 = R[j, 2, 0] * F[m, j, 0] + R[j, 2, 1] * F[m, j, 1] + R[j, 2, 2] * F[m, j, 2]
                a0 = R[j, 0, 0] * F[m, j, 3] + R[j, 0, 1] * F[m, j, 4] + R[j, 0, 2] * F[m, j, 5]
                a1 = R[j, 1, 0] * F[m, j, 3] + R[j, 1, 1] * F[m, j, 4] + R[j, 1, 2] * F[m, j, 5]
                a2 = R[j, 2, 0] * F[m, j, 3] + R[j, 2, 1] * F[m, j, 4] + R[j, 2, 2] * F[m, j, 5]
                c0, c1, c2 = _cross(P[j, 0], P[j, 1], P[j, 2], l0, l1, l2)
                F[m, lam, 0] += l0
                F[m, lam, 1] += l1
                F[m, lam, 2] += l2
                F[m, lam, 3] += a0 + c0
                F[m, lam, 4] += a1 + c1
                F[m, lam, 5] += a2 + c2


@njit
def _placements(
    q: Any, i: int, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, oR: Any, o: Any, z: Any, Rj: Any, PR: Any
) -> None:
    """Sample ``i``'s joint frames in the world: rotations ``oR`` (nj, 3, 3), origins ``o`` (nj, 3) and joint axes
    ``z`` (nj, 3) in world axes (frame 0, the base, is the identity at the origin); ``Rj``, ``PR`` (3, 3) work."""
    for r in range(3):
        for c in range(3):
            oR[0, r, c] = 1.0 if r == c else 0.0
        o[0, r] = 0.0
    for j in range(1, parent.size):
        lam, k = parent[j], j - 1
        ux, uy, uz = axis[j, 0], axis[j, 1], axis[j, 2]
        _rotation(kind[j], ux, uy, uz, q[i, k], Rj)
        for r in range(3):  # PR = oR_λ Rp_j
            for c in range(3):
                PR[r, c] = oR[lam, r, 0] * Rp[j, 0, c] + oR[lam, r, 1] * Rp[j, 1, c] + oR[lam, r, 2] * Rp[j, 2, c]
        for r in range(3):
            o[j, r] = o[lam, r] + oR[lam, r, 0] * pp[j, 0] + oR[lam, r, 1] * pp[j, 1] + oR[lam, r, 2] * pp[j, 2]
            if kind[j] != 0:  # the slide u q along the placed axis
                o[j, r] += (PR[r, 0] * ux + PR[r, 1] * uy + PR[r, 2] * uz) * q[i, k]
            for c in range(3):
                oR[j, r, c] = PR[r, 0] * Rj[0, c] + PR[r, 1] * Rj[1, c] + PR[r, 2] * Rj[2, c]
            z[j, r] = oR[j, r, 0] * ux + oR[j, r, 1] * uy + oR[j, r, 2] * uz


@njit
def _tool(oR: Any, o: Any, joint: int, tool_p: Any) -> tuple[float, float, float]:
    """The tool frame's origin in the world: joint ``joint``'s frame plus the frame's placement ``tool_p`` (3,)."""
    p0, p1, p2 = tool_p[0], tool_p[1], tool_p[2]
    return (
        o[joint, 0] + oR[joint, 0, 0] * p0 + oR[joint, 0, 1] * p1 + oR[joint, 0, 2] * p2,
        o[joint, 1] + oR[joint, 1, 0] * p0 + oR[joint, 1, 1] * p1 + oR[joint, 1, 2] * p2,
        o[joint, 2] + oR[joint, 2, 0] * p0 + oR[joint, 2, 1] * p1 + oR[joint, 2, 2] * p2,
    )


@njit
def chain_jacobians(
    q: Any, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, joint: int, tool_p: Any, support: Any, out: Any
) -> None:
    """``out`` (N, 6, nv): the tool frame's Jacobian [v; ω] in world axes at its origin (Pinocchio's
    LOCAL_WORLD_ALIGNED) at each q (N, nq) of the chain of :func:`chain_rnea`; the frame is fixed to joint
    ``joint`` at ``tool_p`` (3,) in its frame; ``support[j]`` whether joint j moves it (an ancestor or itself).
    Column of joint j: (z_j × (p − o_j), z_j) revolute, (z_j, 0) prismatic; zero where it does not move the tool."""
    nj = parent.size
    oR, o, z = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 3))
    Rj, PR = np.empty((3, 3)), np.empty((3, 3))
    out[:] = 0.0
    for i in range(q.shape[0]):
        _placements(q, i, parent, kind, axis, Rp, pp, oR, o, z, Rj, PR)
        t0, t1, t2 = _tool(oR, o, joint, tool_p)
        for j in range(1, nj):
            if not support[j]:
                continue
            k = j - 1
            if kind[j] == 0:
                c0, c1, c2 = _cross(z[j, 0], z[j, 1], z[j, 2], t0 - o[j, 0], t1 - o[j, 1], t2 - o[j, 2])
                out[i, 0, k], out[i, 1, k], out[i, 2, k] = c0, c1, c2
                out[i, 3, k], out[i, 4, k], out[i, 5, k] = z[j, 0], z[j, 1], z[j, 2]
            else:
                out[i, 0, k], out[i, 1, k], out[i, 2, k] = z[j, 0], z[j, 1], z[j, 2]


@njit
def chain_drifts(
    q: Any, dq: Any, parent: Any, kind: Any, axis: Any, Rp: Any, pp: Any, joint: int, tool_p: Any, out: Any
) -> None:
    """``out`` (N, 6): J̇ q̇ of :func:`chain_jacobians`' Jacobian, the tool origin's classical linear and the
    frame's angular acceleration (world axes) at (q, q̇) with q̈ = 0, by the forward recursion over the joint frames
    (origin o_j and its classical acceleration a_j, angular ω_j and α_j; r = o_j − o_λ): revolute
    ω_j = ω_λ + z_j q̇_j, α_j = α_λ + ω_λ × z_j q̇_j, a_j = a_λ + α_λ × r + ω_λ × (ω_λ × r); prismatic ω_j = ω_λ,
    α_j = α_λ, a_j = a_λ + α_λ × r + ω_λ × (ω_λ × r) + 2 ω_λ × z_j q̇_j; then the tool point, fixed to joint
    ``joint``'s frame, as a point of that body."""
    nj = parent.size
    oR, o, z = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 3))
    Rj, PR = np.empty((3, 3)), np.empty((3, 3))
    w, a, al = np.zeros((nj, 3)), np.zeros((nj, 3)), np.zeros((nj, 3))
    for i in range(q.shape[0]):
        _placements(q, i, parent, kind, axis, Rp, pp, oR, o, z, Rj, PR)
        for j in range(1, nj):
            lam, qd = parent[j], dq[i, j - 1]
            r0, r1, r2 = o[j, 0] - o[lam, 0], o[j, 1] - o[lam, 1], o[j, 2] - o[lam, 2]
            w0, w1, w2 = w[lam, 0], w[lam, 1], w[lam, 2]
            c0, c1, c2 = _cross(w0, w1, w2, r0, r1, r2)
            d0, d1, d2 = _cross(al[lam, 0], al[lam, 1], al[lam, 2], r0, r1, r2)
            e0, e1, e2 = _cross(w0, w1, w2, c0, c1, c2)
            s0, s1, s2 = z[j, 0] * qd, z[j, 1] * qd, z[j, 2] * qd
            f0, f1, f2 = _cross(w0, w1, w2, s0, s1, s2)
            a[j, 0], a[j, 1], a[j, 2] = a[lam, 0] + d0 + e0, a[lam, 1] + d1 + e1, a[lam, 2] + d2 + e2
            if kind[j] == 0:
                w[j, 0], w[j, 1], w[j, 2] = w0 + s0, w1 + s1, w2 + s2
                al[j, 0], al[j, 1], al[j, 2] = al[lam, 0] + f0, al[lam, 1] + f1, al[lam, 2] + f2
            else:
                w[j, 0], w[j, 1], w[j, 2] = w0, w1, w2
                al[j, 0], al[j, 1], al[j, 2] = al[lam, 0], al[lam, 1], al[lam, 2]
                a[j, 0], a[j, 1], a[j, 2] = a[j, 0] + 2.0 * f0, a[j, 1] + 2.0 * f1, a[j, 2] + 2.0 * f2
        t0, t1, t2 = _tool(oR, o, joint, tool_p)
        r0, r1, r2 = t0 - o[joint, 0], t1 - o[joint, 1], t2 - o[joint, 2]
        w0, w1, w2 = w[joint, 0], w[joint, 1], w[joint, 2]
        c0, c1, c2 = _cross(w0, w1, w2, r0, r1, r2)
        d0, d1, d2 = _cross(al[joint, 0], al[joint, 1], al[joint, 2], r0, r1, r2)
        e0, e1, e2 = _cross(w0, w1, w2, c0, c1, c2)
        out[i, 0], out[i, 1], out[i, 2] = a[joint, 0] + d0 + e0, a[joint, 1] + d1 + e1, a[joint, 2] + d2 + e2
        out[i, 3], out[i, 4], out[i, 5] = al[joint, 0], al[joint, 1], al[joint, 2]
