"""Closed-form inverse kinematics of the Universal Robots UR3/UR5/UR10 for the example-robot-data URDF frames.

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
    θ2 = atan2(p14y, p14x) - atan2(a3 sin θ3, a2 + a3 cos θ3),  θ4 = atan2 of (A2 A3)⁻¹ T14

(Hawkins writes the planar 2R step in x-z of frame 1; with α1 = +π/2 the joints 2-4 turn about z1, so here it is
x-y of frame 1.)

Branch names are ``shoulder±_elbow±_wrist±`` after the signs s, e, w. Singular where branches merge: shoulder
(the wrist centre on the cylinder ρ05 = d4 around the base axis), elbow (sin θ3 = 0, arm stretched or folded) and
wrist (sin θ5 = 0, axes 4 and 6 parallel: θ6 is then undefined).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.errors import BranchLost, InvalidInput, UnknownBranch, UnreachablePoint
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

#: The URDF's joints and their axes (in the joint frame), as the mapping above assumes.
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint")  # fmt: skip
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
        return cls(d1=float(t[0][2]), a2=-float(t[2][2]), a3=-float(t[3][2]), d4=float(t[1][1] + t[2][1] + t[4][1]),
                   d5=float(t[5][2]), d6=float(tool[1]))  # fmt: skip

    def dh(self) -> tuple[tuple[float, float, float], ...]:
        """(d, a, α) per joint."""
        h = np.pi / 2
        return ((self.d1, 0.0, h), (0.0, self.a2, 0.0), (0.0, self.a3, 0.0), (self.d4, 0.0, h), (self.d5, 0.0, -h),
                (self.d6, 0.0, 0.0))  # fmt: skip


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


def _inv(T: FloatArray) -> FloatArray:
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = R
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", R, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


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
    where unreachable; ``margin`` (N,) [m] reach margin (negative: how far out); ``merge`` (3, 8, N) the shoulder,
    elbow and wrist merge quantities |sin φ|, |sin θ3|, |sin θ5| per branch."""

    q: FloatArray
    margin: FloatArray
    merge: FloatArray

    def branch(self, name: str) -> FloatArray:
        if name not in BRANCHES:
            raise UnknownBranch("branch", name, BRANCHES)
        return np.asarray(self.q[BRANCHES.index(name)], dtype=float)


def _wrap(angle: FloatArray) -> FloatArray:
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi, dtype=float)


#: Poses per chunk of the batched solution: the (8, chunk, 4, 4) temporaries stay in cache (measured: 10 000 poses
#: in one go cost several times more per pose than in chunks of a few hundred).
CHUNK = 256


def ur_branches(geometry: URGeometry, rotation: Any, position: Any, only: str | None = None) -> URBranches:
    """Every branch for tool0 poses ``rotation`` (N, 3, 3) or (3, 3) and ``position`` (N, 3) [m] in base_link;
    with ``only`` a branch name, just that one (the arrays' branch axis then has length 1)."""
    p = np.atleast_2d(np.asarray(position, dtype=float))
    R = np.broadcast_to(np.asarray(rotation, dtype=float), (p.shape[0], 3, 3))
    if p.shape[0] <= CHUNK:
        return _branches(geometry, R, p, only)
    parts = [_branches(geometry, R[i : i + CHUNK], p[i : i + CHUNK], only) for i in range(0, p.shape[0], CHUNK)]
    return URBranches(q=np.concatenate([b.q for b in parts], axis=1),
                      margin=np.concatenate([b.margin for b in parts]),
                      merge=np.concatenate([b.merge for b in parts], axis=2))  # fmt: skip


def _branches(geometry: URGeometry, R: FloatArray, p: FloatArray, only: str | None) -> URBranches:
    g = geometry
    # Into the DH base: Rz(π)ᵀ flips x and y.
    flip = np.array([-1.0, -1.0, 1.0])
    p = p * flip
    R = R * flip[None, :, None]
    signs = _SIGNS if only is None else _SIGNS[[BRANCHES.index(only)]]
    s, e, w = (signs[:, k][:, None] for k in range(3))  # (B, 1) each
    p05 = p - g.d6 * R[:, :, 2]
    rho = np.hypot(p05[:, 0], p05[:, 1])
    size = abs(g.a2) + abs(g.a3) + abs(g.d4)
    margin_shoulder = rho - abs(g.d4)
    ok = margin_shoulder >= -REACH_TOL * size
    cphi = np.clip(g.d4 / np.where(rho > 0, rho, np.nan), -1.0, 1.0)
    phi = np.arccos(cphi)
    theta1 = np.arctan2(p05[:, 1], p05[:, 0]) + s * phi + np.pi / 2  # (8, N)
    s1, c1 = np.sin(theta1), np.cos(theta1)
    c5_raw = (p[:, 0] * s1 - p[:, 1] * c1 - g.d4) / g.d6
    margin_wrist = (1.0 - np.abs(c5_raw)) * abs(g.d6)
    c5 = np.clip(c5_raw, -1.0, 1.0)
    theta5 = w * np.arccos(c5)
    s5 = np.sin(theta5)
    safe5 = np.where(np.abs(s5) > 0, s5, np.nan)
    theta6 = np.arctan2((-R[:, 0, 1] * s1 + R[:, 1, 1] * c1) / safe5, (R[:, 0, 0] * s1 - R[:, 1, 0] * c1) / safe5)
    T06 = np.zeros((p.shape[0], 4, 4))
    T06[:, :3, :3], T06[:, :3, 3], T06[:, 3, 3] = R, p, 1.0
    dh = g.dh()
    T14 = _inv(_dh(theta1, *dh[0])) @ T06[None] @ _inv(_dh(theta6, *dh[5])) @ _inv(_dh(theta5, *dh[4]))
    px, py = T14[..., 0, 3], T14[..., 1, 3]  # joints 2-4 turn about z1: a planar 2R arm in x1-y1
    r = np.hypot(px, py)
    margin_elbow = np.minimum(r - abs(abs(g.a2) - abs(g.a3)), abs(g.a2) + abs(g.a3) - r)
    c3 = np.clip((r**2 - g.a2**2 - g.a3**2) / (2 * g.a2 * g.a3), -1.0, 1.0)
    theta3 = e * np.arccos(c3)
    s3 = np.sin(theta3)
    theta2 = np.arctan2(py, px) - np.arctan2(g.a3 * s3, g.a2 + g.a3 * np.cos(theta3))
    T34 = _inv(_dh(theta2, *dh[1]) @ _dh(theta3, *dh[2])) @ T14
    theta4 = np.arctan2(T34[..., 1, 0], T34[..., 0, 0])
    q = _wrap(np.stack([theta1, theta2, theta3, theta4, theta5, theta6], axis=-1))
    # The reach margin of a pose is that of its best branch (a branch can fail the wrist or elbow test alone).
    branch_margin = np.minimum(np.minimum(margin_wrist, margin_elbow), margin_shoulder[None, :])
    bad = ~(branch_margin >= -REACH_TOL * size) | ~ok[None, :] | ~np.isfinite(q).all(axis=-1)
    q[bad] = np.nan
    margin = np.asarray(np.where(ok, branch_margin.max(axis=0), margin_shoulder), dtype=float)
    merge = np.stack([np.broadcast_to(np.sqrt(1.0 - cphi**2), s3.shape), np.abs(s3), np.abs(s5)])
    return URBranches(q=q, margin=margin, merge=merge)


def branch_of(geometry: URGeometry, q: Any) -> str:
    """The name of the branch that configuration ``q`` (6,) [rad] lies on (its own FK solved back, nearest)."""
    q = np.asarray(q, dtype=float)
    T = fk(geometry, q)[0]
    sol = ur_branches(geometry, T[:3, :3], T[:3, 3])
    d = np.abs(_wrap(sol.q[:, 0] - q)).max(axis=1)
    return BRANCHES[int(np.nanargmin(d))]


_MERGE_NAMES = ("shoulder", "elbow", "wrist")
_MERGE_DETAIL = (
    "wrist centre on the shoulder cylinder ρ = d4, |sin φ| = {:.3g}",
    "elbow stretched or folded, |sin θ3| = {:.3g}",
    "wrist axes 4 and 6 aligned, |sin θ5| = {:.3g}",
)


def solve_path_ur(
    arm_name: str,
    geometry: URGeometry,
    rotation: Any,
    points_base: FloatArray,
    t: FloatArray,
    branch: str,
    points_world: FloatArray | None = None,
) -> FloatArray:
    """Joint positions (N, 6) [rad] of one ``branch`` along tool0 poses (``rotation`` (3, 3) or (N, 3, 3),
    ``points_base`` (N, 3) [m], both in base_link), angles continuous along the path, the first in [-π, π).

    Raises :class:`UnreachablePoint` or :class:`BranchLost` (the shoulder, elbow or wrist singularity) at the first
    sample where the branch fails. ``points_world`` only words the error.
    """
    if branch not in BRANCHES:
        raise UnknownBranch("branch", branch, BRANCHES)
    sol = ur_branches(geometry, rotation, points_base, only=branch)
    k_branch = 0
    q = sol.q[k_branch]
    unreachable: NDArray[np.bool_] = ~np.isfinite(q).all(axis=1)
    merged = sol.merge[:, k_branch] <= MERGE_TOL  # (3, N)
    bad = unreachable | merged.any(axis=0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        if unreachable[k]:
            point = (points_base if points_world is None else points_world)[k]
            distance = float(max(-sol.margin[k], 0.0))
            raise UnreachablePoint(arm=arm_name, sample=k, t=float(t[k]), point=point, distance=distance)
        which = int(np.flatnonzero(merged[:, k])[0])
        detail = f"{_MERGE_NAMES[which]} singularity: " + _MERGE_DETAIL[which].format(sol.merge[which, k_branch, k])
        raise BranchLost(arm=arm_name, branch=branch, sample=k, t=float(t[k]), detail=detail)
    angles = np.unwrap(q, axis=0)
    return np.asarray(angles - 2.0 * np.pi * np.floor((angles[0] + np.pi) / (2.0 * np.pi)), dtype=float)
