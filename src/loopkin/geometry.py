"""Geometry of the loop corner (paper §2.2, Fig. 3).

Given B, M, E and either Δ (distance from M to the loop centre O1) or R (loop radius), compute O1, R, T1, T2, the
loop angle β, its start angle β_b, the local frame ξηζ of Eq. (12) and the lengths of the five path pieces.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from loopkin.errors import DegenerateCorner, InvalidInput
from loopkin.inputs import MAX_MAGNITUDE, FloatArray, as_point, as_positive, require_shape

#: Two points closer than this [m] count as coincident.
MIN_SEGMENT_LENGTH = 1e-9
#: A corner whose |â × d̂| (sine of the angle BME) is below this counts as collinear.
MIN_CORNER_SINE = 1e-9


#: Largest |RᵀR − I| of a loop frame (ξ̂ η̂ ζ̂): beyond it the arc leaves its circle by more than 1e-12 R. Near-reversal
#: corners (angle BME → 0) lose orthogonality of ξ̂, η̂ as ~1e-16 / angle.
TOL_FRAME = 1e-12
#: Largest relative deviation of the loop speed |R ω (−sin φ ξ̂ + cos φ η̂)| from v_max along the arc.
TOL_LOOP_SPEED = 1e-9


def check_derived(parameter: str, points: dict[str, FloatArray]) -> None:
    """Refuse derived lengths or points as the inputs are: Δ (one value) beyond :data:`MAX_MAGNITUDE`, like
    ``delta``; O1, T1, T2 beyond ±2 MAX_MAGNITUDE (M within the input bound plus at most Δ). A corner that is nearly
    a reversal sends the loop centre far away for a given radius."""
    for name, value in points.items():
        bound = MAX_MAGNITUDE if value.size == 1 else 2.0 * MAX_MAGNITUDE
        if not np.all(np.isfinite(value)) or np.abs(value).max() > bound:
            shown = float(value[0]) if value.size == 1 else value.tolist()
            raise DegenerateCorner(
                parameter,
                f"the corner gives {name} = {shown:.3g} m, out of range"
                if value.size == 1
                else f"the corner gives {name} = {shown}, out of range",
                f"Δ within {MAX_MAGNITUDE:g} m and O1, T1, T2 within ±{2 * MAX_MAGNITUDE:g} m: a "
                f"smaller {parameter} or a wider corner angle BME",
            )


def check_frame(parameter: str, rotation: FloatArray) -> None:
    """Refuse a loop frame that is not orthonormal to :data:`TOL_FRAME` (a near-reversal corner)."""
    error = float(np.abs(rotation.T @ rotation - np.eye(3)).max())
    if not error <= TOL_FRAME:
        problem = f"the corner is so near a reversal that the loop frame is off orthonormal by {error:.2g}"
        raise DegenerateCorner(parameter, problem, f"frames orthonormal to {TOL_FRAME:g}: a wider corner angle BME")


def check_loop_speed(parameter: str, rotation: FloatArray, beta_b: float, beta: float) -> None:
    """Refuse a loop whose speed along the arc (Eqs. 11-12: v_max times the world length of the local unit
    tangent) would leave v_max by more than :data:`TOL_LOOP_SPEED` relative, checked at 65 angles."""
    phi = beta_b + beta * np.linspace(0.0, 1.0, 65)
    local = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=1)
    deviation = float(np.abs(np.linalg.norm(local @ rotation.T, axis=1) - 1.0).max())
    if not deviation <= TOL_LOOP_SPEED:
        problem = f"the corner is so near a reversal that the loop speed would leave v_max by {deviation:.2g} relative"
        raise DegenerateCorner(parameter, problem, f"at most {TOL_LOOP_SPEED:g}: a wider corner angle BME")


@dataclass(frozen=True)
class CornerGeometry:
    """The loop corner in the world frame. Points are ``(3,)`` arrays [m], angles [rad], lengths [m].

    ``a_hat`` is the unit vector from B to M, ``d_hat`` from E to M, ``b_hat`` the unit bisector (O1 = M + Δ b̂).
    ``T`` is the ``(4, 4)`` transform from the local frame ξηζ to the world frame (Eq. 12): origin O1, ξ̂ = −b̂
    (towards M), η̂ in the corner plane on T1's side, ζ̂ = ξ̂ × η̂. In it the loop is
    Ξ(φ) = (R cos φ, R sin φ, 0) for φ from β_b (T1) to β_b + β (T2).
    """

    B: FloatArray
    M: FloatArray
    E: FloatArray
    O1: FloatArray
    T1: FloatArray
    T2: FloatArray
    a_hat: FloatArray
    d_hat: FloatArray
    b_hat: FloatArray
    T: FloatArray
    R: float
    delta: float
    beta: float
    beta_b: float
    corner_angle: float
    ds_BM: float
    ds_MT1: float
    ds_ME: float

    def __post_init__(self) -> None:
        for name in ("B", "M", "E", "O1", "T1", "T2", "a_hat", "d_hat", "b_hat"):
            require_shape(f"CornerGeometry.{name}", getattr(self, name), (3,))
        require_shape("CornerGeometry.T", self.T, (4, 4))

    @property
    def ds_T2M(self) -> float:
        """Length of T2→M [m]; equals Δs_MT1 by symmetry."""
        return self.ds_MT1

    @property
    def arc(self) -> float:
        """Arc length T1→T2, βR [m]."""
        return self.beta * self.R

    @property
    def total(self) -> float:
        """Length of the whole path B→M→T1→T2→M→E [m]."""
        return self.ds_BM + self.ds_MT1 + self.arc + self.ds_T2M + self.ds_ME

    @property
    def rotation(self) -> FloatArray:
        """``(3, 3)`` rotation of the local frame: columns ξ̂, η̂, ζ̂ in world coordinates."""
        return self.T[:3, :3]


def corner_geometry(
    B: Any, M: Any, E: Any, *, delta: float | None = None, radius: float | None = None
) -> CornerGeometry:
    """Fit the loop to the corner B→M→E (paper §2.2): its centre, radius, tangent points and local frame.

    Parameters
    ----------
    B, M, E : array_like, shape (3,)
        Start, corner and end point [m], world frame.
    delta : float, optional
        Distance |MO1| from M to the loop centre [m], > 0. Give exactly one of ``delta`` and ``radius``.
    radius : float, optional
        Loop radius R [m], > 0; then Δ = R / sin(φ/2) with φ the angle BME.

    Returns
    -------
    CornerGeometry
        Points O1, T1, T2 (3,) [m], R, Δ, β, β_b, the segment lengths [m] and the transform ``T`` (4, 4) of Eq. (12).

    Raises
    ------
    DegenerateCorner
        For coincident or collinear points.
    InvalidInput
        For anything that is not three finite numbers or a finite positive length, or both or neither of
        ``delta`` and ``radius``.

    Examples
    --------
    >>> from loopkin import corner_geometry
    >>> g = corner_geometry((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), delta=0.02)
    >>> g.O1.round(6).tolist(), round(g.R, 8)
    ([0.548944, 0.547889, 1.0], 0.00894427)
    """
    B, M, E = as_point("B", B), as_point("M", M), as_point("E", E)
    if (delta is None) == (radius is None):
        raise InvalidInput(
            "delta", "give exactly one of delta and radius", "either delta or radius [m]", related=("delta", "radius")
        )
    a, d = M - B, M - E
    len_a, len_d = float(np.linalg.norm(a)), float(np.linalg.norm(d))
    if len_a < MIN_SEGMENT_LENGTH:
        raise DegenerateCorner("B", "B and M coincide", f"B at least {MIN_SEGMENT_LENGTH:g} m from M")
    if len_d < MIN_SEGMENT_LENGTH:
        raise DegenerateCorner("E", "E and M coincide", f"E at least {MIN_SEGMENT_LENGTH:g} m from M")
    a_hat, d_hat = a / len_a, d / len_d
    sine = float(np.linalg.norm(np.cross(a_hat, d_hat)))
    cosine = float(a_hat @ d_hat)
    if sine < MIN_CORNER_SINE:
        problem = (
            "B, M, E are collinear and the path runs straight through M (no corner)"
            if cosine < 0
            else "B, M, E are collinear and E lies back on the line BM (a full reversal)"
        )
        raise DegenerateCorner("E", problem, "E off the line BM, so that B, M, E make a corner")
    corner_angle = math.atan2(sine, cosine)  # angle BME = angle between â and d̂
    half_sine = math.sin(corner_angle / 2)
    if radius is not None:
        R = as_positive("radius", radius, "m")
        delta = R / half_sine
    else:
        delta = as_positive("delta", delta, "m")
        R = delta * half_sine  # distance from O1 to the line BM
    b = a_hat + d_hat
    b_hat = b / np.linalg.norm(b)
    O1 = M + delta * b_hat
    ds_MT1 = delta * math.cos(corner_angle / 2)  # Pythagoras: sqrt(Δ² − R²)
    T1, T2 = M + ds_MT1 * a_hat, M + ds_MT1 * d_hat
    beta = math.pi + corner_angle
    beta_b = math.pi - beta / 2  # Eq. (11)
    xi = -b_hat
    eta = a_hat - (a_hat @ b_hat) * b_hat
    eta /= np.linalg.norm(eta)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = xi, eta, np.cross(xi, eta), O1
    size = "radius" if radius is not None else "delta"
    check_derived(size, {"Δ": np.array([delta]), "O1": O1, "T1": T1, "T2": T2})
    check_loop_speed(size, T[:3, :3], beta_b, beta)
    check_frame(size, T[:3, :3])
    return CornerGeometry(
        B=B,
        M=M,
        E=E,
        O1=O1,
        T1=T1,
        T2=T2,
        a_hat=a_hat,
        d_hat=d_hat,
        b_hat=b_hat,
        T=T,
        R=R,
        delta=float(delta),
        beta=beta,
        beta_b=beta_b,
        corner_angle=corner_angle,
        ds_BM=len_a,
        ds_MT1=ds_MT1,
        ds_ME=len_d,
    )


def polyline_distance(points: FloatArray, vertices: FloatArray, *, near: int | None = None) -> FloatArray:
    """(N,) distance [m] from each of ``points`` (N, 3) to the polyline through ``vertices`` (V, 3), by exact
    projection onto its segments.

    ``near`` None searches every segment (a sharp-cornered polyline of a few waypoints); ``near=k`` only the
    segments next to the k nearest vertices (k-d tree), for a densely sampled path: with the path sampled at
    spacing s, that polyline is within s²/(8 R) of a circle of radius R (2·10⁻⁹ m at s = 12.5 µm, R = 9 mm).

    Examples
    --------
    >>> polyline_distance(np.array([[0.5, 1.0, 0.0]]), np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])).tolist()
    [0.5]
    """
    if vertices.shape[0] < 2:
        return np.asarray(np.linalg.norm(points - vertices[0], axis=1), dtype=float)
    best = np.full(points.shape[0], np.inf)
    if near is None:
        for a, b in itertools.pairwise(vertices):
            d = b - a
            s = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * d), axis=1))
        return best
    from scipy.spatial import cKDTree  # here: only the densely sampled search needs it

    _, idx = cKDTree(vertices).query(points, k=min(near, vertices.shape[0]))
    idx = np.atleast_2d(idx.T).T if idx.ndim == 1 else idx
    last = vertices.shape[0] - 1
    for col in range(idx.shape[1]):
        for offset in (-1, 0):  # segment (i-1, i) and (i, i+1)
            a_i = np.clip(idx[:, col] + offset, 0, last - 1)
            a, b = vertices[a_i], vertices[a_i + 1]
            ab = b - a
            length2 = np.einsum("ij,ij->i", ab, ab)
            s = np.einsum("ij,ij->i", points - a, ab) / np.where(length2 > 0.0, length2, 1.0)
            s = np.clip(np.where(length2 > 0.0, s, 0.0), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(points - (a + s[:, None] * ab), axis=1))
    return best


def plane_corner(points: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A corner B, M, E (3,) [m] in the best-fit plane of ``points`` (N, 3) [m] along a path, turning left about its
    normal (the least principal axis; a straight path counts as horizontal): B the first point, M one step along the
    first displacement (projected into the plane). The default tool frame of any path is the one of this corner
    (:func:`loopkin.ik.tasks.corner_orientation`); :class:`InvalidInput` for a path that does not move."""
    p = np.asarray(points, dtype=float)
    centred = p - p.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    # 1e-9 of the path's extent: below it the points are collinear and define no plane.
    n = vt[2] if s[1] > 1e-9 * max(s[0], 1e-300) else np.array([0.0, 0.0, 1.0])
    first = p[np.argmax(np.linalg.norm(p - p[0], axis=1) > 1e-9 * max(float(s[0]), 1e-300))]
    x = first - p[0]
    x = x - (x @ n) * n
    if np.linalg.norm(x) == 0.0:
        raise InvalidInput("path", "the path does not move", "a path with some length")
    M = p[0] + x
    E = M + np.cross(n, x)  # B, M, E in the plane, turning left about n
    return p[0], M, E
