"""A path: a sequence of pieces (a segment and the speed law along it), sampled by one chain rule.

``path.sample(t)`` finds each sample's piece, asks the piece's law for the canonical coordinate θ(t) and its rates,
the segment for U^(k)(θ), and composes them (:func:`chain`). Nothing in the sampler knows which kind of segment or
law a piece is; where the acceleration jumps is read off the pieces (:attr:`Path.acceleration_jumps`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput, TooManySamples
from loopkin.inputs import FloatArray, as_positive, as_times, require_shape
from loopkin.paths.segments import Line, Segment
from loopkin.paths.timing import SpeedLaw

#: The most samples one call may produce (10 million, ≈ 1.2 GB of float64 samples).
MAX_SAMPLES = 10_000_000
#: An acceleration step between two pieces larger than this, relative to the path's acceleration scale, is a jump.
JUMP_TOLERANCE = 1e-9


@dataclass(frozen=True)
class CartesianSamples:
    """Tool motion at N sample times, in the world frame.

    ``t``: (N,) [s]; ``segment``: (N,) index into ``names``; ``position``: (N, 3) [m]; ``velocity``: (N, 3) [m/s];
    ``acceleration``: (N, 3) [m/s²]; ``jerk``: (N, 3) [m/s³]; ``distance``: (N,) path length travelled since the
    start [m]; ``names``: the path's segment names. A sample on a join belongs to the segment that ends there
    (t = 0 belongs to the first).
    """

    t: FloatArray
    segment: NDArray[np.int16]
    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    distance: FloatArray
    names: tuple[str, ...] = ("BM", "MT1", "arc", "T2M", "ME")

    def __post_init__(self) -> None:
        require_shape("CartesianSamples.t", self.t, (None,))
        n = self.t.shape[0]
        for name in ("segment", "distance"):
            require_shape(f"CartesianSamples.{name}", getattr(self, name), (n,))
        for name in ("position", "velocity", "acceleration", "jerk"):
            require_shape(f"CartesianSamples.{name}", getattr(self, name), (n, 3))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def segment_names(self) -> list[str]:
        return [self.names[i] for i in self.segment]


@dataclass(frozen=True, eq=False)
class Piece:
    """One named segment with the speed law along it (compared by identity: it holds arrays)."""

    name: str
    segment: Segment
    law: SpeedLaw

    @property
    def duration(self) -> float:
        return self.law.duration


def chain(segment: Segment, law: SpeedLaw, elapsed: FloatArray, remaining: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The chain rule, written once: ``(4, n, 3)`` position [m], velocity, acceleration, jerk in the world frame,
    and the (n,) distance from the law's anchor [m], at times ``elapsed`` since the piece's start and ``remaining``
    until its end (n,) [s].

    With p = origin + Rot ρ U(θ(t)) and θ̇, θ̈, θ⃛ the law's rates in canonical units (Faà di Bruno):
    ṗ = ρ θ̇ U′, p̈ = ρ θ̈ U′ + ρ θ̇² U″, p⃛ = ρ θ⃛ U′ + 3 ρ θ̇ θ̈ U″ + ρ θ̇³ U‴ (all rotated). On a straight U″ = 0.
    """
    origin, theta_ref = segment.anchor(law.from_end)
    at = law.sample(elapsed, remaining, segment.rho)
    k, rho = segment.sense, segment.rho
    step = -(k * at.coordinate) if law.from_end else k * at.coordinate
    theta = theta_ref + step if theta_ref else step  # adding a zero reference would turn −0 into +0
    r1, r2, r3 = k * at.rate1, k * at.rate2, k * at.rate3
    u = segment.canonicals(theta)

    def term(coefficient: Any, vectors: FloatArray) -> FloatArray:
        c = np.asarray(coefficient)
        return (c[:, None] if c.ndim else c) * vectors

    local = np.empty((4, theta.size, 3))
    local[0] = rho * u[0]
    local[1] = term(rho * r1, u[1])
    local[2] = term(rho * r2, u[1])
    local[3] = term(rho * r3, u[1])
    if not segment.straight:
        local[2] = term(rho * r1**2, u[2]) + local[2]
        local[3] = term(rho * r1**3, u[3]) + term(3 * rho * r1 * r2, u[2]) + local[3]
    world = segment.to_world(local)
    world[0] += origin
    return world, at.distance


def _plain_line(segment: Segment) -> TypeGuard[Line]:
    """Whether ``segment`` is a :class:`Line` in world coordinates with unit scale and sense (every line the plans
    build), for which :func:`_line_into` gives :func:`chain`'s numbers."""
    return type(segment) is Line and segment.rho == 1.0 and segment.sense == 1.0 and segment.rotation is None


def _line_into(line: Line, law: SpeedLaw, elapsed: FloatArray, remaining: FloatArray, out: FloatArray) -> FloatArray:
    """:func:`chain` on a plain line (see :func:`_plain_line`), written into ``out`` (4, n, 3); returns the
    distance (n,) [m].

    The same floating-point operations as :func:`chain`, less those that are exact identities there (ρ = sense =
    1, no rotation, θ_ref = 0, U″ = U‴ = 0): p = θ û + anchor and d^k p/dt^k = θ^(k) û, so the samples are
    bit for bit :func:`chain`'s (tests/test_segments.py compares them), at a fraction of the numpy calls.
    """
    at = law.sample(elapsed, remaining, 1.0)
    direction = line.direction
    anchor = line.end if law.from_end else line.origin
    step = -at.coordinate if law.from_end else at.coordinate
    np.multiply(step[:, None], direction, out=out[0])
    out[0] += anchor
    for order, rate in ((1, at.rate1), (2, at.rate2), (3, at.rate3)):
        if isinstance(rate, np.ndarray) and rate.ndim:
            np.multiply(rate[:, None], direction, out=out[order])
        else:  # a constant rate (a float): one row, broadcast
            out[order] = rate * direction
    return at.distance


@dataclass(frozen=True)
class CornerMark:
    """What figures mark of one corner: ``label``, the ``span`` (start, end) [s] it runs at v_max (None for a
    stop) and its ``passages``: (label, time [s]) of every pass through (or closest to) the corner point."""

    label: str
    span: tuple[float, float] | None
    passages: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class PathTiming:
    """Times of a path [s]: ``t_e`` the duration, ``boundaries`` (P + 1,) the start of each piece and the end."""

    boundaries: FloatArray
    shortest_segment: float

    @property
    def t_e(self) -> float:
        return float(self.boundaries[-1])


@dataclass(frozen=True)
class Path:
    """Pieces in travel order, tool speed ``v_max`` [m/s] on loops, blends and constant legs."""

    pieces: tuple[Piece, ...]
    v_max: float

    def __post_init__(self) -> None:
        if not self.pieces:
            raise InvalidInput("path", "no segments", "at least one segment")
        if len(self.pieces) > np.iinfo(np.int16).max:
            raise InvalidInput("path", f"{len(self.pieces)} segments", f"at most {np.iinfo(np.int16).max}")

    @functools.cached_property
    def boundaries(self) -> FloatArray:
        """``(P + 1,)`` start time of each piece and the end time [s]."""
        return np.cumsum([0.0, *(p.duration for p in self.pieces)])

    @functools.cached_property
    def starts(self) -> FloatArray:
        """``(P + 1,)`` path length at the start of each piece and the total [m]."""
        return np.cumsum([0.0, *(p.segment.length for p in self.pieces)])

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.boundaries[-1])

    @property
    def length(self) -> float:
        """Total path length [m]."""
        return float(self.starts[-1])

    @property
    def shortest_segment(self) -> float:
        """Duration of the shortest piece [s]."""
        return min(p.duration for p in self.pieces)

    @property
    def timing(self) -> PathTiming:
        return PathTiming(boundaries=self.boundaries, shortest_segment=self.shortest_segment)

    @property
    def segment_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.pieces)

    @functools.cached_property
    def acceleration_jumps(self) -> FloatArray:
        """Times [s] of the joins where the acceleration steps (a constant-speed straight meeting an arc: v²/R
        switches on or off), found by evaluating both sides of every join."""
        bounds = self.boundaries
        left, right = [], []
        for k in range(1, len(self.pieces)):
            a, b = self.pieces[k - 1], self.pieces[k]
            end = chain(a.segment, a.law, np.array([a.duration]), np.array([0.0]))[0][2, 0]
            start = chain(b.segment, b.law, np.array([0.0]), np.array([b.duration]))[0][2, 0]
            left.append(end)
            right.append(start)
        if not left:
            return np.zeros(0)
        steps = np.linalg.norm(np.array(left) - np.array(right), axis=1)
        scale = max(float(np.abs(np.concatenate([left, right])).max()), self.v_max / self.duration)
        return np.asarray(bounds[1:-1][steps > JUMP_TOLERANCE * scale])

    def sample(self, t: Any) -> CartesianSamples:
        """Sample position, velocity, acceleration and jerk at times ``t`` (N,) in [0, duration] [s]."""
        return self._sample(as_times("t", t, within=(0.0, self.duration)), None)

    def _sample(self, t: FloatArray, ordered: bool | None) -> CartesianSamples:
        """:meth:`sample` at checked times ``t``; ``ordered``: whether ``t`` is known to be sorted (None: look)."""
        bounds = self.boundaries
        count = bounds.size - 1
        if ordered is None:
            ordered = t.size < 2 or bool(np.all(t[1:] >= t[:-1]))
        out = np.empty((4, t.size, 3))  # position, velocity, acceleration, jerk stacked on the first axis
        distance = np.empty(t.size)
        starts = self.starts
        parts: list[Any]
        if ordered:  # slices: much cheaper to index with than masks, and the piece indices follow from them
            edges = [0, *np.searchsorted(t, bounds[1:-1], side="right").tolist(), t.size]
            parts = [slice(edges[k], edges[k + 1]) for k in range(count)]
            segment = np.empty(t.size, dtype=np.int16)
            for k, part in enumerate(parts):
                segment[part] = k
        else:
            segment = np.searchsorted(bounds[1:-1], t, side="left").astype(np.int16)
            parts = [segment == k for k in range(count)]
        for k, part in enumerate(parts):
            tk = t[part]
            if tk.size == 0:
                continue
            piece = self.pieces[k]
            elapsed, remaining = tk - bounds[k], bounds[k + 1] - tk
            if ordered and _plain_line(piece.segment):
                along = _line_into(piece.segment, piece.law, elapsed, remaining, out[:, part])
            else:
                out[:, part], along = chain(piece.segment, piece.law, elapsed, remaining)
            if not ordered:
                distance[part] = starts[k + 1] - along if piece.law.from_end else starts[k] + along
            elif piece.law.from_end:  # into the slice itself, no temporary
                np.subtract(starts[k + 1], along, out=distance[part])
            else:
                np.add(starts[k], along, out=distance[part])
        return CartesianSamples(
            t=t,
            segment=segment,
            position=out[0],
            velocity=out[1],
            acceleration=out[2],
            jerk=out[3],
            distance=distance,
            names=self.segment_names,
        )

    def times(self, dt: Any) -> FloatArray:
        """Uniform sample times 0, dt, 2 dt, … ending exactly at the end [s]."""
        dt = as_positive("dt", dt, "s")
        t_e = self.duration
        steps = t_e / dt
        if steps + 2 > MAX_SAMPLES:
            raise TooManySamples(
                "dt",
                f"dt={dt:g} s gives {steps + 1:.3g} samples over {t_e:.6g} s",
                f"dt >= {t_e / (MAX_SAMPLES - 2):.3g} s (at most {MAX_SAMPLES} samples)",
            )
        n = math.floor(steps + 1e-9)
        t: FloatArray = np.arange(n + 1) * dt
        if t_e - t[-1] > 1e-9 * dt:
            t = np.append(t, t_e)
        t[-1] = t_e
        return t

    def sample_uniform(self, dt: Any) -> CartesianSamples:
        """:meth:`sample` at :meth:`times` ``(dt)`` (finite, sorted and within the plan by construction)."""
        return self._sample(self.times(dt), True)


class OnPath:
    """The calls of a plan built on one :class:`Path` (its ``path``), answered by the path: sampling, the sample
    times, duration, length, shortest piece and acceleration jumps."""

    path: Path

    def sample(self, t: Any) -> CartesianSamples:
        """Sample position, velocity, acceleration and jerk at times ``t`` (N,) in [0, duration] [s]."""
        return self.path.sample(t)

    def times(self, dt: Any) -> FloatArray:
        """Uniform sample times 0, dt, 2 dt, … ending exactly at the end [s]."""
        return self.path.times(dt)

    def sample_uniform(self, dt: Any) -> CartesianSamples:
        """:meth:`sample` at :meth:`times` ``(dt)``."""
        return self.path.sample_uniform(dt)

    @property
    def duration(self) -> float:
        """Total time [s] (t_e of the paper's plan)."""
        return self.path.duration

    @property
    def length(self) -> float:
        """Total path length [m]."""
        return self.path.length

    @property
    def shortest_segment(self) -> float:
        """Duration of the shortest piece [s]."""
        return self.path.shortest_segment

    @property
    def acceleration_jumps(self) -> FloatArray:
        """Times [s] where the acceleration steps (T1 and T2 of a loop: v²/R switches on and off)."""
        return self.path.acceleration_jumps
