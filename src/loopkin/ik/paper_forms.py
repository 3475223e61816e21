"""The paper's closed forms per arm (Eqs. 18-20, 24-26, 30-32), vectorised over points in the base frame: every
branch (computed on first access), the signed distance from the workspace boundary, and where branches merge.
:mod:`loopkin.ik.analytic` solves paths with them.

Cosines and sines that the formulas feed to arccos/arcsin are clipped to [-1, 1] only for points at most
:data:`REACH_TOL` outside the workspace; farther points get NaN joints and a negative reach margin.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from loopkin.inputs import FloatArray

#: Relative tolerance on the reach: a point up to REACH_TOL × (arm size) [m] outside the workspace is taken as on
#: its boundary (its arccos/arcsin argument is clipped); round-off in the inputs is ~1e-16 relative.
REACH_TOL = 1e-12
#: Two branches count as merged (the branch cannot be told apart, so not kept) where the quantity separating them —
#: |sin θ3|, the wrist's distance from the shoulder axis over the reach, |sin θ2| — is at most this.
MERGE_TOL = 1e-9


@dataclass(frozen=True)
class Merge:
    """Where branches merge: ``value`` (N,) is the separating quantity, ``detail`` formats one sample's reason."""

    value: FloatArray
    detail: Callable[[float], str]


class LazyBranches(Mapping[str, FloatArray]):
    """Branch name → (N, nq) joint positions, each computed on first access from its maker (a path keeps one
    branch: the others are never computed)."""

    def __init__(self, makers: dict[str, Callable[[], FloatArray]]) -> None:
        self._makers = makers
        self._made: dict[str, FloatArray] = {}

    def __getitem__(self, name: str) -> FloatArray:
        if name not in self._made:
            self._made[name] = self._makers[name]()
        return self._made[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)


@dataclass(frozen=True)
class ClosedForm:
    """One closed form at N points: ``q`` branch name → (N, nq), ``margin`` (N,) [m] signed distance from the
    workspace boundary, ``merges`` where branches merge."""

    q: Mapping[str, FloatArray]
    margin: FloatArray
    merges: tuple[Merge, ...]


def clip1(x: FloatArray) -> FloatArray:
    """``np.clip(x, -1, 1)``: the same numbers (NaN kept), without np.clip's Python wrapper."""
    return np.asarray(np.minimum(np.maximum(x, -1.0), 1.0), dtype=float)


def signed_distance(parts: list[FloatArray]) -> FloatArray:
    """Signed distance [m] to a product of sets along orthogonal directions, from the per-direction margins.

    Inside every factor it is the smallest margin; outside it is minus the Euclidean norm of the violations.
    """
    d = np.stack(parts)
    smallest: FloatArray = d.min(axis=0)
    if bool(np.all(smallest >= 0.0)):  # inside everywhere: no violation to measure (the same numbers)
        return smallest
    outside = np.sqrt(np.sum(np.minimum(d, 0.0) ** 2, axis=0))
    return np.asarray(np.where(outside > 0.0, -outside, smallest), dtype=float)


def stroke_margin(value: FloatArray, lower: float, upper: float) -> FloatArray:
    return np.minimum(value - lower, upper - value)


def anthropomorphic(L: Mapping[str, float], p: FloatArray, lower: FloatArray, upper: FloatArray) -> ClosedForm:
    lam1, l2, l3 = L["lambda1"], L["l2"], L["l3"]
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    A = z - lam1
    B = x**2 + y**2
    rho = np.sqrt(B)
    r = np.sqrt(B + A**2)  # shoulder-wrist distance [m]
    margin = np.minimum(r - abs(l2 - l3), (l2 + l3) - r)
    ok = margin >= -REACH_TOL * (l2 + l3)
    C, D = 2.0 * l2 * l3, l2**2 + l3**2
    c3 = np.where(ok, clip1((B + A**2 - D) / C), np.nan)  # Eq. (20)
    s3 = np.sqrt(1.0 - c3**2)
    theta3 = np.arctan2(s3, c3)  # = arccos(c3) ≥ 0
    phi = np.where(ok, np.arctan2(y, x), np.nan)  # Eq. (18), quadrant-correct
    # Eq. (19) in atan2 form: θ2 = atan2(A, u) - atan2(l3 sin θ3, l2 + l3 cos θ3), u = ±ρ the horizontal reach.
    psi = np.arctan2(l3 * s3, l2 + l3 * c3)
    alpha_front = np.arctan2(A, rho)

    @functools.cache
    def alpha_back() -> FloatArray:
        return np.asarray(np.arctan2(A, -rho))

    q = LazyBranches(
        {
            "front_elbow_down": lambda: np.stack([phi, alpha_front - psi, theta3], axis=1),
            "front_elbow_up": lambda: np.stack([phi, alpha_front + psi, -theta3], axis=1),
            "back_elbow_up": lambda: np.stack([phi + np.pi, alpha_back() - psi, theta3], axis=1),
            "back_elbow_down": lambda: np.stack([phi + np.pi, alpha_back() + psi, -theta3], axis=1),
        }
    )
    merges = (
        Merge(s3, lambda v: f"elbow straight or folded, |sin θ3| = {v:.3g}"),
        Merge(rho / (l2 + l3), lambda v: f"wrist on the shoulder axis, {v * (l2 + l3):.3g} m from it"),
    )
    return ClosedForm(q, margin, merges)


def scara(L: Mapping[str, float], p: FloatArray, lower: FloatArray, upper: FloatArray) -> ClosedForm:
    lam1, lam2, l1, l2 = L["lambda1"], L["lambda2"], L["l1"], L["l2"]
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    B = x**2 + y**2
    rho = np.sqrt(B)
    lam3 = lam1 + lam2 - z  # Eq. (26)
    margin = signed_distance([np.minimum(rho - abs(l1 - l2), (l1 + l2) - rho), stroke_margin(lam3, lower[2], upper[2])])
    ok = margin >= -REACH_TOL * (l1 + l2)
    C, D = 2.0 * l1 * l2, l1**2 + l2**2
    c2 = np.where(ok, clip1((B - D) / C), np.nan)  # Eq. (25)
    s2 = np.sqrt(1.0 - c2**2)
    theta2 = np.arctan2(s2, c2)  # = arccos(c2) ≥ 0
    phi = np.arctan2(y, x)
    # Eq. (24) in atan2 form: θ1 = atan2(y, x) - atan2(l2 sin θ2, l1 + l2 cos θ2). With θ2 = -arccos(...) of
    # Eq. (25) this is atan2(y, x) + arcsin(...): Eq. (24) as printed has the sign of its arcsin term flipped.
    psi = np.arctan2(l2 * s2, l1 + l2 * c2)
    lam3 = np.where(ok, lam3, np.nan)
    q = LazyBranches(
        {
            "elbow_left": lambda: np.stack([phi + psi, -theta2, lam3], axis=1),
            "elbow_right": lambda: np.stack([phi - psi, theta2, lam3], axis=1),
        }
    )
    merges = (Merge(s2, lambda v: f"elbow straight or folded, |sin θ2| = {v:.3g}"),)
    return ClosedForm(q, margin, merges)


def cartesian(L: Mapping[str, float], p: FloatArray, lower: FloatArray, upper: FloatArray) -> ClosedForm:
    q = np.stack([p[:, 2] - L["l2"], p[:, 1], -p[:, 0]], axis=1)  # Eqs. (30)-(32)
    margin = signed_distance([stroke_margin(q[:, k], lower[k], upper[k]) for k in range(3)])
    size = float(np.max(upper - lower))
    q[margin < -REACH_TOL * size] = np.nan
    return ClosedForm(LazyBranches({"only": lambda: q}), margin, ())


CLOSED_FORMS = {"anthropomorphic": anthropomorphic, "scara": scara, "cartesian": cartesian}
