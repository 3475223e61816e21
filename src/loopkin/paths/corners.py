"""Corner strategies: how the path gets from one straight leg to the next at a waypoint M.

- ``loop`` — the paper's loop (§2.2, Eqs. 4-12): on along the incoming leg's extension past M to T1, round an arc
  of angle β = π + ∠(BME) to T2, back through M onto the outgoing leg. Passes through M twice, at v_max.
- ``blend`` — the circular fillet tangent to both legs, at v_max; misses M by the tolerance ε.
- ``stop`` — the tool comes to rest at M (the legs brake to it and start up from it).

With ``transition="clothoid"`` every junction of a straight and the arc of a loop or blend gets a clothoid of
length L (curvature 0 → 1/R), so the acceleration is continuous. Both are one construction, :func:`turn`: the
symmetric clothoid–arc–clothoid curve between two straights through M that turns the heading by Θ (Θ = π − ∠BME
for a blend, Θ = β = π + ∠BME the long way round for a loop). In the entry frame (origin at the first tangent point,
x along the incoming direction, y towards the centre), with a = √(π R L), θ_L = L/a, τ = L/(2R) the heading
change of one clothoid and (C, S) the Fresnel integrals:

    clothoid end   (a C(θ_L), a S(θ_L))
    centre         x_c = a C(θ_L) − R sin τ,   y_c = a S(θ_L) + R cos τ
    vertex M       x_M = x_c + y_c tan(Θ/2)          (where the two straights meet)
    |M centre|     y_c / |cos(Θ/2)|

so the tangent points lie x_M before M on each straight (a blend, x_M > 0) or −x_M beyond M on each straight's
extension (a loop, x_M < 0), the blend misses M by y_c/cos(Θ/2) − R, the arc spans Θ − L/R ≥ 0 (L ≤ R Θ).
With L = 0 these are the paper's: x_c = 0, y_c = R, |M O1| = Δ = R / sin(∠BME/2), |M T1| = Δ cos(∠BME/2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.special import fresnel

from loopkin.errors import DegenerateCorner, InvalidInput
from loopkin.geometry import CornerGeometry, check_frame
from loopkin.inputs import MAX_MAGNITUDE, FloatArray
from loopkin.paths.path import Piece
from loopkin.paths.segments import Arc, Clothoid, Line, Segment
from loopkin.paths.timing import Constant

TRANSITIONS = ("none", "clothoid")
#: |â × ê| below this: the legs are (anti)parallel and a loop or blend cannot be fitted.
MIN_CORNER_SINE = 1e-9


def unit(v: FloatArray) -> FloatArray:
    """``v`` (3,) divided by its length (not checked for zero: the callers pass directions of checked legs)."""
    out: FloatArray = v / np.linalg.norm(v)
    return out


@dataclass(frozen=True)
class Turn:
    """The clothoid–arc–clothoid curve (L = 0: a plain arc) turning from direction ``a_hat`` to ``e_hat`` (unit,
    (3,)) between two straights through ``M`` (3,) [m]. ``R`` [m] arc radius, ``L`` [m] each clothoid's length,
    ``angle`` Θ [rad] the total heading change, ``x_M`` [m] the vertex abscissa in the entry frame (see the module
    docstring); ``centre``, ``TS`` (entry tangent point), ``ST`` (exit tangent point), ``SC``/``CS`` (clothoid–arc
    junctions) (3,) [m]."""

    M: FloatArray
    a_hat: FloatArray
    e_hat: FloatArray
    n_in: FloatArray
    n_out: FloatArray
    R: float
    L: float
    angle: float
    x_M: float
    centre: FloatArray
    TS: FloatArray
    ST: FloatArray
    SC: FloatArray
    CS: FloatArray

    @property
    def arc_angle(self) -> float:
        """Angle of the circular part, Θ − L/R [rad]."""
        return self.angle - self.L / self.R

    @property
    def centre_distance(self) -> float:
        """|M centre| [m] (Δ of a loop)."""
        return float(np.linalg.norm(self.centre - self.M))

    @property
    def miss(self) -> float:
        """Distance from M to the curve's midpoint [m] (a blend's tolerance)."""
        return abs(self.centre_distance - self.R)

    @property
    def length(self) -> float:
        """Length of the curved part TS → ST [m]."""
        return 2.0 * self.L + self.R * self.arc_angle

    def segments(self) -> list[tuple[str, Segment]]:
        """The curved part as named segments: [clothoid1,] arc[, clothoid2]."""
        zeta = np.cross(self.a_hat, self.n_in)
        frame_in = np.column_stack([self.a_hat, self.n_in, zeta])
        tau = 0.5 * self.L / self.R
        arc = Arc(
            length=self.R * self.arc_angle,
            origin=self.centre,
            rotation=frame_in,
            rho=self.R,
            theta_start=tau - 0.5 * math.pi,
        )
        if self.L == 0.0:
            return [("arc", arc)]
        a, theta_L = Clothoid.canonical_parameter(self.R, self.L)
        entry = Clothoid(length=self.L, origin=self.TS, rotation=frame_in, rho=a, theta_start=0.0)
        back = -self.e_hat
        frame_out = np.column_stack([back, self.n_out, np.cross(back, self.n_out)])
        leave = Clothoid(length=self.L, origin=self.ST, rotation=frame_out, rho=a, theta_start=theta_L, sense=-1.0)
        return [("clothoid1", entry), ("arc", arc), ("clothoid2", leave)]

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "R": self.R,
            "angle": self.angle,
            "centre": self.centre.tolist(),
            "TS": self.TS.tolist(),
            "ST": self.ST.tolist(),
        }
        if self.L:
            out |= {"clothoid_length": self.L, "SC": self.SC.tolist(), "CS": self.CS.tolist()}
        return out


def clothoid_offsets(R: float, L: float) -> tuple[float, float, float]:
    """(x_c, y_c, τ): the arc centre in the entry frame [m] and one clothoid's heading change [rad]."""
    if L == 0.0:
        return 0.0, R, 0.0
    a, theta_L = Clothoid.canonical_parameter(R, L)
    s, c = fresnel(theta_L)
    tau = 0.5 * L / R
    return float(a * c - R * math.sin(tau)), float(a * s + R * math.cos(tau)), tau


def turn(M: FloatArray, a_hat: FloatArray, e_hat: FloatArray, R: float, L: float, *, long_way: bool) -> Turn:
    """The turn at ``M`` from ``a_hat`` to ``e_hat``: a blend (``long_way`` False, Θ = angle between them) or a
    loop (True, Θ = 2π − that: round the far side, through M twice). Raises :class:`InvalidInput` when L > R Θ."""
    cosine = float(np.clip(a_hat @ e_hat, -1.0, 1.0))
    deflection = math.acos(cosine)  # heading change of the short way [rad]
    angle = 2.0 * math.pi - deflection if long_way else deflection
    if R * angle * (1 + 1e-12) < L:
        limit = f"R Θ = {R * angle:.6g} m"
        raise InvalidInput(
            "clothoid_length",
            f"L={L:.6g} m exceeds {limit} at this corner",
            f"a clothoid length <= {limit} (R = {R:.6g} m, Θ = {angle:.6g} rad)",
        )
    L = min(L, R * angle)
    side = unit(e_hat - cosine * a_hat)  # in the plane, perpendicular to â, towards ê
    back = unit(-a_hat + cosine * e_hat)  # perpendicular to ê, towards −â
    n_in, n_out = (-side, -back) if long_way else (side, back)
    for frame in (
        np.column_stack([a_hat, n_in, np.cross(a_hat, n_in)]),
        np.column_stack([-e_hat, n_out, np.cross(-e_hat, n_out)]),
    ):
        check_frame("corners", frame)
    xc, yc, tau = clothoid_offsets(R, L)
    x_M = xc + yc * math.tan(0.5 * angle)
    TS = M - x_M * a_hat
    ST = M + x_M * e_hat
    centre = TS + xc * a_hat + yc * n_in
    SC = centre + R * (math.sin(tau) * a_hat - math.cos(tau) * n_in)
    heading = angle - tau  # at CS, measured from â towards n_in
    CS = centre + R * (math.sin(heading) * a_hat - math.cos(heading) * n_in)
    return Turn(
        M=M,
        a_hat=a_hat,
        e_hat=e_hat,
        n_in=n_in,
        n_out=n_out,
        R=R,
        L=L,
        angle=angle,
        x_M=x_M,
        centre=centre,
        TS=TS,
        ST=ST,
        SC=SC,
        CS=CS,
    )


def corner_sine(a_hat: FloatArray, e_hat: FloatArray) -> float:
    return float(np.linalg.norm(np.cross(a_hat, e_hat)))


def check_bounded(where: str, points: dict[str, FloatArray], valid: str) -> None:
    """Refuse derived points beyond ±MAX_MAGNITUDE (a near-straight or near-reversal corner sends them far)."""
    for name, point in points.items():
        if not np.all(np.isfinite(point)) or np.abs(point).max() > MAX_MAGNITUDE:
            raise DegenerateCorner(
                where, f"the derived {name} {np.asarray(point).tolist()} is out of range (±{MAX_MAGNITUDE:g} m)", valid
            )


def size_for(
    target: float, measure: str, a_hat: FloatArray, e_hat: FloatArray, L_of_R: Any, long_way: bool, R_min: float = 0.0
) -> float:
    """The radius R > ``R_min`` [m] whose turn has ``measure`` ("miss": distance from M, "delta": |M centre|)
    equal to ``target`` [m], with clothoid length ``L_of_R(R)``; by bracketing (the measure grows with R)."""
    M = np.zeros(3)

    deflection = math.acos(float(np.clip(a_hat @ e_hat, -1.0, 1.0)))
    angle = 2.0 * math.pi - deflection if long_way else deflection

    def f(R: float) -> float:  # L clipped to R Θ while bracketing; the caller's turn() refuses an L that is too long
        t = turn(M, a_hat, e_hat, R, min(L_of_R(R), R * angle), long_way=long_way)
        return (t.miss if measure == "miss" else t.centre_distance) - target

    lo = max(target * 1e-9, R_min * (1 + 1e-9))
    hi = max(target, 2 * lo)
    if f(lo) > 0.0:
        raise InvalidInput(
            measure,
            f"no radius gives {measure} {target:g} m (the smallest, {lo:.3g} m, gives more)",
            f"a larger {measure}",
        )
    while f(hi) < 0.0:
        hi *= 2.0
        if hi > MAX_MAGNITUDE:
            raise InvalidInput(measure, f"no radius gives {measure} {target:g} m", "a smaller size")
    from scipy.optimize import brentq  # here: importing scipy.optimize takes ~0.3 s, and only sizing needs it

    return float(brentq(f, lo, hi, xtol=1e-15 * hi, rtol=1e-15, maxiter=200))


def as_line(start: FloatArray, end: FloatArray) -> Line:
    d = end - start
    length = float(np.linalg.norm(d))
    return Line.between(start, end, d / length, length)


def loop_pieces(g: CornerGeometry, v_max: float, prefix: str = "") -> list[Piece]:
    """The paper's loop M→T1→T2→M at ``v_max`` [m/s] as three pieces named ``prefix`` + MT1, arc, T2M: on past M
    along â to T1 (Eq. 8), round the arc of radius R about O1 from β_b (Eqs. 10-12), back from T2 to M along −d̂."""
    arc = Arc(length=g.arc, origin=g.O1, rotation=g.rotation, rho=g.R, theta_start=g.beta_b)  # Eqs. (11)-(12)
    return [
        Piece(f"{prefix}MT1", Line.between(g.M, g.T1, g.a_hat, g.ds_MT1), Constant(v_max, g.ds_MT1)),  # Eq. (8)
        Piece(f"{prefix}arc", arc, Constant(v_max, g.arc)),  # Eq. (10)
        Piece(f"{prefix}T2M", Line.between(g.T2, g.M, -g.d_hat, g.ds_T2M), Constant(v_max, g.ds_T2M)),
    ]
