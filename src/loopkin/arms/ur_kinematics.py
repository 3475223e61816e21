"""Kinematics of the Universal Robots UR3/UR5/UR10 for the example-robot-data URDF frames: the DH geometry read from
the model, FK, and the eight closed-form branches of a pose (the arm's own facts, which its registry entry names its
branches by). The IK family that solves paths with them is :class:`loopkin.ik.ur.URClosedForm`.

Frames. The URDFs (``ur_description``) put ``base_link`` z up and ``tool0`` on the flange; every joint zero is the
DH zero of Universal Robots' own parameters (a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6),
α = (π/2, 0, 0, π/2, -π/2, 0)), and

    base_link_T_tool0(q) = Rz(π) · T_DH(q),     q_URDF = q_DH (no offsets, no sign flips),

with ``tool0`` equal to the DH flange frame 6 and ``base_link`` the DH base turned by π about z (the URDF's frame
``base`` is the DH base). The DH lengths are read from the URDF joint placements (:meth:`URGeometry.from_model`):
d1 = z of ``shoulder_pan_joint``, a2 = -(z of ``elbow_joint``), a3 = -(z of ``wrist_1_joint``),
d4 = y of ``shoulder_lift_joint`` + ``elbow_joint`` + ``wrist_2_joint``, d5 = z of ``wrist_3_joint``,
d6 = y of ``tool0`` (UR5: 0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823 m). The tests check the mapping
by FK on random configurations.

The solution (K. Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms", 2013) in DH
frames, for a target T06 = (R, p):

    p05 = p - d6 R e_z,  θ1 = atan2(p05y, p05x) + s·arccos(d4 / ρ05) + π/2                     (shoulder s = ±1)
    θ5 = w·arccos((px sin θ1 - py cos θ1 - d4) / d6)                                              (wrist w = ±1)
    θ6 = atan2((-R01 s1 + R11 c1) / s5, (R00 s1 - R10 c1) / s5)
    T14 = A1⁻¹ T06 A6⁻¹ A5⁻¹,  θ3 = e·arccos((|p14xy|² - a2² - a3²) / (2 a2 a3))                 (elbow e = ±1)
    θ2 = atan2(p14y, p14x) - atan2(a3 sin θ3, a2 + a3 cos θ3),  θ4 = θ234 - θ2 - θ3

(Hawkins writes the planar 2R step in x-z of frame 1; with α1 = +π/2 the joints 2-4 turn about z1, so here it is
x-y of frame 1.) The code writes T14 out component by component instead of multiplying 4×4 matrices: with
R14 = Rz(θ234) Rx(π/2) and p46 = (-d6 s5, d6 c5, d5), the tool z axis in frame 1 is z16 = (-s5 c234, -s5 s234, c5)
(so θ234 = atan2(-z16y, -z16x) for s5 > 0) and

    p14 = p16 - R14 p46 = (c1 p05x + s1 p05y - d5 s234,  p05z - d1 + d5 c234),

which depends on s and w only; the wrist flip w → -w turns θ6 and θ234 by π. So per pose θ1 is computed for 2
sign combinations, θ5, θ6, θ234 and p14 for 4, and only θ2-θ4 for all 8 (cos θ1, sin θ1 and the sines of the
arccos angles algebraically, as √((1 - c)(1 + c))).

Branch names are ``shoulder±_elbow±_wrist±`` after the signs s, e, w. Singular where branches merge: shoulder
(the wrist centre on the cylinder ρ05 = d4 around the base axis), elbow (sin θ3 = 0, arm stretched or folded) and
wrist (sin θ5 = 0, axes 4 and 6 parallel: only θ4 + θ6 is defined there, and exactly at sin θ5 = 0 the branch's
angles are NaN, reachable and merged).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.errors import InvalidInput, UnknownBranch
from loopkin.inputs import FloatArray

#: Relative tolerance on the reach (as in the paper arms' closed forms): arguments of arccos up to this far outside
#: [-1, 1] are clipped, farther points are unreachable.
REACH_TOL = 1e-12
#: Branches count as merged where |sin φ| (shoulder), |sin θ3| (elbow) or |sin θ5| (wrist) is at most this. The sines
#: come from arccos of cosines that carry ~1e-15 round-off, so near ±1 they are resolved only to ~sqrt(2e-15) ≈ 5e-8.
MERGE_TOL = 1e-6

#: The eight branches, in the order (shoulder, elbow, wrist) signs.
BRANCHES = tuple(
    f"shoulder{'+' if s > 0 else '-'}_elbow{'+' if e > 0 else '-'}_wrist{'+' if w > 0 else '-'}"
    for s, e, w in itertools.product((1, -1), repeat=3)
)
_SIGNS = np.array(list(itertools.product((1.0, -1.0), repeat=3)))  # (8, 3): s, e, w per branch
_PAIR = np.array([1.0, -1.0])

#: The URDF's joints and their axes (in the joint frame), as the mapping above assumes.
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
_AXES = ("RZ", "RY", "RY", "RY", "RZ", "RY")


@dataclass(frozen=True)
class URGeometry:
    """UR DH lengths [m] (a2, a3 negative as Universal Robots publish them)."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float

    @classmethod
    def from_model(cls, model: pin.Model, tool_frame: str = "tool0") -> URGeometry:
        """Read the DH lengths from an example-robot-data UR model; :class:`InvalidInput` if it is not one."""
        names = tuple(model.names[j] for j in range(1, model.njoints))
        kinds = tuple(model.joints[j].shortname().removeprefix("JointModel") for j in range(1, model.njoints))
        if names != JOINTS or kinds != _AXES or not model.existFrame(tool_frame):
            raise InvalidInput("arm", f"joints {names} with axes {kinds}", f"the UR joints {JOINTS}, axes {_AXES}")
        t = [np.asarray(model.jointPlacements[j].translation) for j in range(1, 7)]
        tool = np.asarray(model.frames[model.getFrameId(tool_frame)].placement.translation)
        return cls(
            d1=float(t[0][2]),
            a2=-float(t[2][2]),
            a3=-float(t[3][2]),
            d4=float(t[1][1] + t[2][1] + t[4][1]),
            d5=float(t[5][2]),
            d6=float(tool[1]),
        )

    def dh(self) -> tuple[tuple[float, float, float], ...]:
        """(d, a, α) per joint."""
        h = np.pi / 2
        return (
            (self.d1, 0.0, h),
            (0.0, self.a2, 0.0),
            (0.0, self.a3, 0.0),
            (self.d4, 0.0, h),
            (self.d5, 0.0, -h),
            (self.d6, 0.0, 0.0),
        )


def _dh(theta: FloatArray, d: float, a: float, alpha: float) -> FloatArray:
    """(..., 4, 4) DH transforms Rz(θ) Tz(d) Tx(a) Rx(α)."""
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    T = np.zeros((*np.shape(theta), 4, 4))
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2], T[..., 0, 3] = c, -s * ca, s * sa, a * c
    T[..., 1, 0], T[..., 1, 1], T[..., 1, 2], T[..., 1, 3] = s, c * ca, -c * sa, a * s
    T[..., 2, 1], T[..., 2, 2], T[..., 2, 3] = sa, ca, d
    T[..., 3, 3] = 1.0
    return T


def fk(geometry: URGeometry, q: Any) -> FloatArray:
    """(N, 4, 4) base_link_T_tool0 by the DH chain (for tests and the mapping check)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    T = np.broadcast_to(np.diag([-1.0, -1.0, 1.0, 1.0]), (q.shape[0], 4, 4)).copy()  # Rz(π)
    for k, (d, a, alpha) in enumerate(geometry.dh()):
        T = T @ _dh(q[:, k], d, a, alpha)
    return T


@dataclass(frozen=True)
class URBranches:
    """All eight solutions for N poses: ``q`` (8, N, 6) [rad] in :data:`BRANCHES` order, wrapped to [-π, π), NaN
    where unreachable or undefined (sin θ5 = 0 exactly: θ4 and θ6 only fixed as a sum); ``margin`` (N,) [m] reach
    margin (negative: how far out); ``merge`` (3, 8, N) the shoulder, elbow and wrist merge quantities |sin φ|,
    |sin θ3|, |sin θ5| per branch; ``reachable`` (8, N) whether the branch passes the reach tests."""

    q: FloatArray
    margin: FloatArray
    merge: FloatArray
    reachable: NDArray[np.bool_]

    def branch(self, name: str) -> FloatArray:
        if name not in BRANCHES:
            raise UnknownBranch("branch", name, BRANCHES)
        return np.asarray(self.q[BRANCHES.index(name)], dtype=float)


def _wrap(angle: FloatArray) -> FloatArray:
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi, dtype=float)


#: Poses per chunk of the batched solution: the chunk's (signs…, chunk) temporaries stay in cache (measured on 10 000
#: poses, 8 branches, load average ≈ 5 on 2 cores: 0.95 µs per pose in chunks of 512, 0.68 in chunks of 2048, 1.02 in
#: chunks of 4096, 1.33 in one go).
CHUNK = 2048


def ur_branches(geometry: URGeometry, rotation: Any, position: Any, only: str | None = None) -> URBranches:
    """Every branch for tool0 poses ``rotation`` (N, 3, 3) or (3, 3) and ``position`` (N, 3) [m] in base_link;
    with ``only`` a branch name, just that one (the arrays' branch axis then has length 1)."""
    p = np.atleast_2d(np.asarray(position, dtype=float))
    n = p.shape[0]
    R = np.broadcast_to(np.asarray(rotation, dtype=float), (n, 3, 3))
    signs = (_PAIR, _PAIR, _PAIR) if only is None else _branch_signs(only)
    shape = (*(s.size for s in signs), n)
    q, merge = np.empty((*shape, 6)), np.empty((3, *shape))
    reachable, margin = np.empty(shape, dtype=bool), np.empty(n)
    for i in range(0, n, CHUNK):
        part = slice(i, i + CHUNK)
        _branches(
            geometry, R[part], p[part], signs, q[..., part, :], merge[..., part], reachable[..., part], margin[part]
        )
    b = len(BRANCHES) if only is None else 1
    return URBranches(
        q=q.reshape(b, n, 6), margin=margin, merge=merge.reshape(3, b, n), reachable=reachable.reshape(b, n)
    )


def _branch_signs(name: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    if name not in BRANCHES:
        raise UnknownBranch("branch", name, BRANCHES)
    s, e, w = (_SIGNS[BRANCHES.index(name), k : k + 1] for k in range(3))
    return s, e, w


def _sine(cosine: FloatArray) -> FloatArray:
    """sin(arccos c) = √((1 - c)(1 + c)) ≥ 0, without the cancellation of 1 - c² near c = ±1."""
    return np.sqrt((1.0 - cosine) * (1.0 + cosine))


def _branches(
    geometry: URGeometry,
    R: FloatArray,
    p: FloatArray,
    signs: tuple[FloatArray, FloatArray, FloatArray],
    q: FloatArray,
    merge: FloatArray,
    reachable: NDArray[np.bool_],
    margin: FloatArray,
) -> None:
    """The closed form on one chunk of n poses, written out component by component on (signs…, n) arrays: θ1 has
    one value per shoulder sign s, θ5, θ6, θ234 and the planar 2R target one per (s, w), only θ2-θ4 one per branch
    (see the module docstring). Fills ``q`` (nS, nE, nW, n, 6), ``merge`` (3, nS, nE, nW, n), ``reachable``
    (nS, nE, nW, n) and ``margin`` (n,) for the ``signs`` (S, E, W)."""
    g = geometry
    S, E, W = signs
    n = p.shape[0]
    size = abs(g.a2) + abs(g.a3) + abs(g.d4)
    # Into the DH base: Rz(π)ᵀ flips x and y.
    px, py, pz = -p[:, 0], -p[:, 1], p[:, 2]
    zx, zy, zz = -R[:, 0, 2], -R[:, 1, 2], R[:, 2, 2]  # tool z axis
    # Shoulder (N,): p05 = p - d6 z at angle ψ and distance ρ from the base axis; θ1 = ψ + s φ + π/2 (nS, N).
    p05x, p05y, p05z = px - g.d6 * zx, py - g.d6 * zy, pz - g.d6 * zz
    rho = np.sqrt(p05x * p05x + p05y * p05y)
    margin_shoulder = rho - abs(g.d4)
    ok = margin_shoulder >= -REACH_TOL * size
    cphi = np.clip(np.divide(g.d4, rho, out=np.full(n, np.nan), where=rho > 0), -1.0, 1.0)
    sphi = _sine(cphi)
    theta1 = np.arctan2(p05y, p05x) + S[:, None] * np.arccos(cphi) + np.pi / 2
    # cos θ1 = -sin(ψ + s φ), sin θ1 = cos(ψ + s φ), with cos ψ = p05x / ρ, sin ψ = p05y / ρ.
    with np.errstate(divide="ignore", invalid="ignore"):
        cpsi, spsi = p05x / rho, p05y / rho
    ssphi = S[:, None] * sphi
    c1, s1 = -(spsi * cphi + cpsi * ssphi), cpsi * cphi - spsi * ssphi
    # Wrist (nS, N): θ5 = w a5, |sin θ5| = sin a5.
    c5_raw = (px * s1 - py * c1 - g.d4) / g.d6
    margin_wrist = (1.0 - np.abs(c5_raw)) * abs(g.d6)
    c5 = np.clip(c5_raw, -1.0, 1.0)
    a5, sa5 = np.arccos(c5), _sine(c5)
    # θ6 and θ234 for w = +1 (nS, N); w = -1 turns both by π. z16 = A1⁻¹ z = (-s5 c234, -s5 s234, c5).
    z16x, z16y = zx * c1 + zy * s1, zz
    h = np.sqrt(z16x * z16x + z16y * z16y)  # = sin a5
    defined = (sa5 > 0.0) & (h > 0.0)  # else θ4 and θ6 are fixed only as a sum
    c234 = np.divide(-z16x, h, out=np.full(h.shape, np.nan), where=defined)
    s234 = np.divide(-z16y, h, out=np.full(h.shape, np.nan), where=defined)
    theta234 = np.arctan2(s234, c234)
    num = R[:, 0, 1] * s1 - R[:, 1, 1] * c1  # the DH frame's -R01 s1 + R11 c1 (rows 0, 1 flipped)
    den = R[:, 1, 0] * c1 - R[:, 0, 0] * s1  # R00 s1 - R10 c1
    theta6 = np.where(defined, np.arctan2(num, den), np.nan)
    flip = np.where(W > 0, 0.0, np.pi)[None, :, None]  # (1, nW, 1)
    # Planar 2R target of joints 2-4 in x1-y1 (nS, nW, N): p14 = p16 - R14 p46 = (c1 p05x + s1 p05y, p05z - d1)
    # - d5 (s234, -c234) with (c234, s234) turned by π for w = -1.
    wd5 = (W * g.d5)[None, :, None]
    x14 = (c1 * p05x + s1 * p05y)[:, None] - wd5 * s234[:, None]
    y14 = (p05z - g.d1)[None, None] + wd5 * c234[:, None]
    r = np.sqrt(x14 * x14 + y14 * y14)
    margin_elbow = np.minimum(r - abs(abs(g.a2) - abs(g.a3)), abs(g.a2) + abs(g.a3) - r)
    c3 = np.clip((r * r - (g.a2**2 + g.a3**2)) / (2 * g.a2 * g.a3), -1.0, 1.0)
    a3, sa3 = np.arccos(c3), _sine(c3)
    gamma = np.arctan2(y14, x14)
    beta = np.arctan2(g.a3 * sa3, g.a2 + g.a3 * c3)  # θ2 = γ - e β, θ3 = e a3
    # The eight (nS, nE, nW, N, 6), wrapped to [-π, π) by whole turns.
    e = E[None, :, None, None]
    q[..., 0] = theta1[:, None, None]
    q[..., 2] = e * a3[:, None]
    q[..., 1] = gamma[:, None] - e * beta[:, None]
    q[..., 3] = (theta234[:, None] + flip)[:, None] - q[..., 1] - q[..., 2]
    q[..., 4] = (W[:, None] * a5[:, None])[:, None]
    q[..., 5] = (theta6[:, None] + flip)[:, None]
    q -= (2.0 * np.pi) * np.floor((q + np.pi) * (0.5 / np.pi))
    # Reach per (s, w) (the elbow sign does not change it); a pose's margin is that of its best branch (a branch
    # can fail the wrist or elbow test alone). Where θ234 is undefined (sin θ5 = 0) so is the elbow's margin (NaN):
    # fmin leaves it out, and the branch counts as reachable there, merged at the wrist.
    branch_margin = np.fmin(np.fmin(margin_wrist[:, None], margin_elbow), margin_shoulder)
    reachable_sw = (branch_margin >= -REACH_TOL * size) & ok
    finite_sw = np.isfinite(theta1 + a5 + theta6)[:, None] & np.isfinite(gamma + beta)
    reachable[...] = reachable_sw[:, None]
    np.copyto(q, np.nan, where=~(reachable_sw & finite_sw)[:, None, :, :, None])
    margin[...] = np.where(ok, branch_margin.max(axis=(0, 1)), margin_shoulder)
    merge[0], merge[1], merge[2] = sphi, sa3[:, None], sa5[:, None, None]


def branch_of(geometry: URGeometry, q: Any) -> str:
    """The name of the branch that configuration ``q`` (6,) [rad] lies on (its own FK solved back, nearest)."""
    q = np.asarray(q, dtype=float)
    T = fk(geometry, q)[0]
    sol = ur_branches(geometry, T[:3, :3], T[:3, 3])
    d = np.abs(_wrap(sol.q[:, 0] - q)).max(axis=1)
    return BRANCHES[int(np.nanargmin(d))]


def home_branches(model: pin.Model, tool_frame: str, home: tuple[float, ...]) -> tuple[str, ...]:
    """The eight branch names of a UR ``model``, the one configuration ``home`` (6,) [rad] lies on first (an
    :attr:`~loopkin.arms.base.ArmSpec.branch_namer`)."""
    default = branch_of(URGeometry.from_model(model, tool_frame), home)
    return (default, *(b for b in BRANCHES if b != default))
