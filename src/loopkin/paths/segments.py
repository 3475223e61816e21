"""Path segments: the straight line, the circular arc and the clothoid, each answering ``segment(s, order)``.

Every segment is a canonical unit-speed curve U(θ), scaled by ρ [m] and placed by an origin and a rotation:

    p(s) = origin + Rot · ρ · U(θ(s)),   θ(s) = θ_start + sense · s / ρ,   s ∈ [0, length] [m],

so that d^k p/ds^k = Rot · ρ (sense/ρ)^k U^(k)(θ). The canonical curves are the line U(θ) = θ û (in world
coordinates: no rotation), the unit circle U(θ) = (cos θ, sin θ, 0) and the Fresnel clothoid U(θ) = (C(θ), S(θ), 0)
with C, S the normalised Fresnel integrals (``scipy.special.fresnel``), whose curvature is π θ. Traversing a
canonical curve backwards (sense = −1) is what the exit clothoid of a transition does.

The sampler (:mod:`loopkin.paths.path`) composes ``canonical(θ, order)`` with a speed law in one chain rule; the
``segment(s, order)`` call, the tangent, curvature and curvature rate are what geometry checks read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from scipy.special import fresnel

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray


def _column(s: Any) -> FloatArray:
    return np.atleast_1d(np.asarray(s, dtype=float))


@dataclass(frozen=True, eq=False)
class Segment:
    """A piece of path geometry (base class). ``origin``: (3,) [m]; ``rotation``: (3, 3) local → world, or None
    when the canonical curve is written in world coordinates; ``rho`` [m] the scale; ``theta_start`` and ``sense``
    (±1) map arc length to the canonical parameter; ``length`` [m]."""

    length: float
    origin: FloatArray
    rotation: FloatArray | None
    rho: float
    theta_start: float
    sense: float = 1.0
    kind: ClassVar[str] = "segment"
    #: Whether U'' ≡ 0 (the chain rule then leaves out the curvature terms).
    straight: ClassVar[bool] = False
    #: The highest canonical derivative that is not identically zero (all orders up to 3 for curves).
    orders: ClassVar[int] = 3

    def __post_init__(self) -> None:
        if self.origin.shape != (3,):
            raise InvalidInput("origin", f"shape {self.origin.shape}", "a (3,) point [m]")
        if self.rotation is not None and self.rotation.shape != (3, 3):
            raise InvalidInput("rotation", f"shape {self.rotation.shape}", "a (3, 3) rotation")
        if not (math.isfinite(self.length) and self.length >= 0.0):
            raise InvalidInput("length", f"{self.length!r}", "a finite length >= 0 [m]")

    def canonical(self, theta: FloatArray, order: int) -> FloatArray:
        """``(n, 3)`` U^(order)(θ) of the canonical curve, in the local frame."""
        raise NotImplementedError

    def canonicals(self, theta: FloatArray) -> list[FloatArray]:
        """``[U(θ), U′(θ), …]`` up to :attr:`orders`: :meth:`canonical` of each order (a curve may share work)."""
        return [self.canonical(theta, order) for order in range(self.orders + 1)]

    @property
    def theta_end(self) -> float:
        return self.theta_start + self.sense * self.length / self.rho

    def anchor(self, from_end: bool) -> tuple[FloatArray, float]:
        """The origin and canonical parameter that positions are measured from: the start (θ_start) or, for a law
        that counts the distance still to go, the end (θ_end)."""
        return self.origin, self.theta_end if from_end else self.theta_start

    def to_world(self, local: FloatArray) -> FloatArray:
        """Rotate ``(…, n, 3)`` local vectors into the world frame (no translation)."""
        return local if self.rotation is None else np.asarray(local @ self.rotation.T)

    def __call__(self, s: Any, order: int = 0) -> FloatArray:
        """``(n, 3)`` d^order p / ds^order at arc lengths ``s`` (n,) [m], in the world frame (toppra's
        ``path(s, order)``): position [m], unit tangent, curvature vector κ n̂ [1/m], its derivative [1/m²]."""
        s = _column(s)
        theta = self.theta_start + self.sense * s / self.rho
        scale = self.rho * (self.sense / self.rho) ** order
        out = self.to_world(scale * self.canonical(theta, order))
        return out + self.origin if order == 0 else out

    def point(self, s: float) -> FloatArray:
        """(3,) position at arc length ``s`` [m]."""
        point: FloatArray = self(np.array([s]))[0]
        return point

    def tangent(self, s: Any) -> FloatArray:
        """``(n, 3)`` unit tangent."""
        return self(s, 1)

    def curvature(self, s: Any) -> FloatArray:
        """``(n,)`` curvature κ [1/m] (≥ 0)."""
        return np.asarray(np.linalg.norm(self(s, 2), axis=1))

    def curvature_rate(self, s: Any) -> FloatArray:
        """``(n,)`` dκ/ds [1/m²]."""
        raise NotImplementedError

    def record(self) -> dict[str, Any]:
        """Plain data for JSON: kind, length, end points."""
        return {
            "kind": self.kind,
            "length": self.length,
            "start": self.point(0.0).tolist(),
            "end": self.point(self.length).tolist(),
        }


@dataclass(frozen=True, eq=False)
class Line(Segment):
    """The straight segment from ``origin`` along ``direction`` (unit, (3,)) over ``length`` [m]: U(θ) = θ û."""

    direction: FloatArray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    end: FloatArray = field(default_factory=lambda: np.zeros(3))
    kind: ClassVar[str] = "line"
    straight: ClassVar[bool] = True
    orders: ClassVar[int] = 1

    @classmethod
    def between(cls, start: FloatArray, end: FloatArray, direction: FloatArray, length: float) -> Line:
        """The line from ``start`` to ``end`` (both (3,)), ``direction`` the unit vector and ``length`` [m] between
        them as the caller computed them (so that the same numbers give the same samples)."""
        return cls(length=length, origin=start, rotation=None, rho=1.0, theta_start=0.0, direction=direction, end=end)

    def anchor(self, from_end: bool) -> tuple[FloatArray, float]:
        # Distances still to go are measured back from the end point itself: exact at the end (a stop, E).
        return (self.end, 0.0) if from_end else (self.origin, 0.0)

    def canonical(self, theta: FloatArray, order: int) -> FloatArray:
        if order == 0:
            return theta[:, None] * self.direction
        if order == 1:
            return np.broadcast_to(self.direction, (theta.size, 3))
        return np.zeros((theta.size, 3))

    def curvature_rate(self, s: Any) -> FloatArray:
        return np.zeros(_column(s).size)


@dataclass(frozen=True, eq=False)
class Arc(Segment):
    """A circular arc of radius ``rho`` = R [m] about ``origin`` (the centre) in the plane of the first two columns
    of ``rotation``, from angle ``theta_start`` [rad] through ``length`` / R [rad]: U(θ) = (cos θ, sin θ, 0)."""

    kind: ClassVar[str] = "arc"

    def canonical(self, theta: FloatArray, order: int) -> FloatArray:
        return self._unit_circle(np.cos(theta), np.sin(theta), (order,))[0]

    def canonicals(self, theta: FloatArray) -> list[FloatArray]:
        return self._unit_circle(np.cos(theta), np.sin(theta), range(self.orders + 1))

    @staticmethod
    def _unit_circle(c: FloatArray, s: FloatArray, orders: Any) -> list[FloatArray]:
        """d^k/dθ^k (cos θ, sin θ, 0) for each k in ``orders``, from c = cos θ and s = sin θ (n,)."""
        minus_c, minus_s = -c, -s
        table = [(c, s), (minus_s, c), (minus_c, minus_s), (s, minus_c)]
        out = []
        for order in orders:
            x, y = table[order]
            u = np.zeros((c.size, 3))
            u[:, 0], u[:, 1] = x, y
            out.append(u)
        return out

    @property
    def radius(self) -> float:
        return self.rho

    @property
    def angle(self) -> float:
        """Angle swept [rad]."""
        return self.length / self.rho

    def curvature_rate(self, s: Any) -> FloatArray:
        return np.zeros(_column(s).size)


@dataclass(frozen=True, eq=False)
class Clothoid(Segment):
    """A clothoid (Euler spiral): curvature linear in arc length. Canonical U(θ) = (C(θ), S(θ), 0) with curvature
    π θ; scaled by ``rho`` = a = √(π R L) it reaches 1/R after L. ``sense`` = +1 runs from the straight (κ = 0,
    at θ = 0, ``origin``) into the arc; −1 runs from the arc back out to the straight, ending at ``origin``."""

    kind: ClassVar[str] = "clothoid"

    def canonical(self, theta: FloatArray, order: int) -> FloatArray:
        out = np.zeros((theta.size, 3))
        if order == 0:
            s, c = fresnel(theta)
            out[:, 0], out[:, 1] = c, s
            return out
        phi = 0.5 * math.pi * theta**2  # heading of the canonical curve [rad]
        c, s = np.cos(phi), np.sin(phi)
        if order == 1:
            out[:, 0], out[:, 1] = c, s
        elif order == 2:  # π θ n̂
            out[:, 0], out[:, 1] = -math.pi * theta * s, math.pi * theta * c
        else:  # π n̂ − (π θ)² t̂
            k2 = (math.pi * theta) ** 2
            out[:, 0], out[:, 1] = -math.pi * s - k2 * c, math.pi * c - k2 * s
        return out

    @classmethod
    def canonical_parameter(cls, radius: float, length: float) -> tuple[float, float]:
        """(a [m], θ_L): the scale a = √(π R L) and the canonical parameter L / a where curvature reaches 1/R."""
        a = math.sqrt(math.pi * radius * length)
        return a, length / a

    def curvature_rate(self, s: Any) -> FloatArray:
        # κ(s) = π θ(s) / a with θ(s) = θ_start + sense s / a (θ ≥ 0), so dκ/ds = π sense / a².
        return np.full(_column(s).size, math.pi * self.sense / self.rho**2)
