"""Time-optimal x = ṡ² on a grid by reachability (controllable sets backward, greedy forward), exact per interval.

The law is piecewise (:mod:`loopkin.speedlaw.law`): on inner interval i, [s_i, s_{i+1}] of length Δ_i, s̈ = u_i is
constant, so x(s) is linear, x(σ) = (1 − w) x_i + w x_{i+1} with w = (σ − s_i)/Δ_i and u_i = (x_{i+1} − x_i)/(2 Δ_i)
(the two end ramps have other coefficients, also linear in the nodes). A constraint
lo ≤ A(σ) u + B(σ) x(σ) + C(σ) ≤ hi at ANY point σ of the interval is then a linear inequality in the two node
values, α x_i + β x_{i+1} ≤ γ, with α = −A/(2Δ) + B (1 − w), β = A/(2Δ) + B w (and the mirrored row for lo).
Both ends of every interval are constrained with that interval's s̈ (the acceleration steps at every node, and both
one-sided values must hold, unlike TOPP-RA's collocation which checks s_i only), and the caller adds interior points
where a dense check finds a violation (:mod:`loopkin.speedlaw.solver`).

Why reachability (Pham & Pham, T-RO 2018) rather than one LP: the problem is a chain of 2-variable LPs, and the
time-optimal profile is the pointwise largest feasible x, which the two passes find exactly:

- backward: K_N = {0} (rest at the end), K_i = {x_i : ∃ x_{i+1} ∈ K_{i+1} satisfying interval i's rows}, an interval
  [lo_i, hi_i]: the x-extent of interval i's feasible polygon in (x_i, x_{i+1}) cut by K_{i+1}. The polygons (the
  rows' half-plane intersection) are built once, compiled, and rebuilt only for the intervals whose rows a
  refinement round changes (:class:`IntervalProblem`, :mod:`loopkin.speedlaw.kernels`); the sequential pass clips
  each by four half-planes (K_{i+1}, the node's fix);
- forward: x_0 = 0, then x_{i+1} the largest value in K_{i+1} compatible with x_i (one min over the polygon's
  upper edges per interval).

(Until session 9 the projection was a vectorised Fourier–Motzkin elimination of x_{i+1} with per-interval
envelope columns for the sequential pass, in numpy and Python: the same sets to ≤ 3e-13 relative in every round
of the solver on the paper's corner for the four benchmark arms, 2–3 × slower than TOPP-RA in all.)

tests/test_speed_law.py solves the same rows with HiGHS (maximise Σ x) and compares.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.speedlaw import kernels
from loopkin.speedlaw.law import Coefficients


class Unreachable(Exception):
    """No feasible x on interval ``interval`` (internal: the caller turns it into a :class:`LoopkinError`)."""

    def __init__(self, interval: int) -> None:
        super().__init__(interval)
        self.interval = interval


@dataclass(frozen=True)
class Inequalities:
    """Rows γ_lo′ ≤ … per interval, as pairs: α x_i + β x_{i+1} ≤ γ_hi and −(α x_i + β x_{i+1}) ≤ γ_lo;
    ``alpha``, ``beta``, ``hi``, ``lo`` (I, K) with γ = inf for a missing side or padding; ``kind`` (I, K) the
    row kind index (for reporting what binds)."""

    alpha: FloatArray
    beta: FloatArray
    hi: FloatArray
    lo: FloatArray
    kind: NDArray[np.intp]

    def subset(self, index: NDArray[np.intp]) -> Inequalities:
        """The rows of the intervals ``index``."""
        return Inequalities(self.alpha[index], self.beta[index], self.hi[index], self.lo[index], self.kind[index])


def inequalities(
    law: Coefficients,
    A: FloatArray,
    B: FloatArray,
    C: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    use: NDArray[np.bool_] | None = None,
) -> Inequalities:
    """The rows of I intervals whose s̈ and x at the constraint points are ``law`` (I, P) in the node values, from
    coefficients ``A``, ``B``, ``C`` (I, P, R) (NaN for padding points) and kind bounds ``lo``, ``hi`` (R,); only
    the (point, kind) entries where ``use`` (I, P, R) is true (default all), packed to the left of each row."""
    alpha = A * law.u0[:, :, None] + B * law.x0[:, :, None]
    beta = A * law.u1[:, :, None] + B * law.x1[:, :, None]
    with np.errstate(invalid="ignore"):
        g_hi = np.where(np.isnan(C), np.inf, hi - C)
        g_lo = np.where(np.isnan(C), np.inf, C - lo)
    n = A.shape[0]
    keep = ~np.isnan(alpha) & (True if use is None else use)
    kinds = np.broadcast_to(np.arange(A.shape[2]), A.shape)
    flat = keep.reshape(n, -1)
    width = max(1, int(flat.sum(axis=1).max(initial=0)))
    order = np.argsort(~flat, axis=1, kind="stable")[:, :width]
    live = np.take_along_axis(flat, order, axis=1)

    def pack(values: FloatArray, fill: float) -> FloatArray:
        return np.where(live, np.take_along_axis(values.reshape(n, -1), order, axis=1), fill)

    return Inequalities(
        alpha=pack(alpha, 0.0),
        beta=pack(beta, 0.0),
        hi=pack(g_hi, np.inf),
        lo=pack(g_lo, np.inf),
        kind=np.take_along_axis(kinds.reshape(n, -1), order, axis=1),
    )


Polygons = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, NDArray[np.intp]]


#: Room for 2 WIDTH + 4 edges per polygon to start with (a polygon has one per side of a row that bounds it, and
#: most rows do not: the arrays double when one outgrows them).
WIDTH = 6


def _alloc(n: int, k: int) -> Polygons:
    """Room for n polygons of up to 2 k + 4 edges."""
    width = 2 * k + 4
    return (
        np.zeros((n, width)),
        np.zeros((n, width)),
        np.zeros((n, width)),
        np.zeros((n, width)),
        np.zeros((n, width)),
        np.zeros(n, dtype=np.intp),
    )


class IntervalProblem:
    """Every interval's feasible polygon in (x_i, x_{i+1}) (:mod:`loopkin.speedlaw.kernels`), ready for
    :meth:`solve`. Built from packed rows (``IntervalProblem(rows)``, :meth:`update`) or straight from the
    constraint points (:meth:`from_points`, :meth:`update_points`: the solver's path, no packing); an update
    rebuilds only the polygons of the intervals it names, so a refinement round costs in proportion to what it
    changed plus one backward pass (four clips per interval) and one forward pass."""

    def __init__(self, rows: Inequalities) -> None:
        n = rows.alpha.shape[0]
        self._poly = _alloc(n, WIDTH)
        self._bounds: tuple[FloatArray, FloatArray] | None = None
        self.update(np.arange(n), rows)

    @classmethod
    def from_points(
        cls,
        law: Coefficients,
        A: FloatArray,
        B: FloatArray,
        C: FloatArray,
        use: NDArray[np.bool_],
        lo: FloatArray,
        hi: FloatArray,
    ) -> IntervalProblem:
        """The problem of the rows ``inequalities(law, A, B, C, lo, hi, use)`` would pack (every interval)."""
        self = cls.__new__(cls)
        self._poly = _alloc(A.shape[0], WIDTH)
        self._bounds = (np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
        self.update_points(np.arange(A.shape[0]), law, A, B, C, use)
        return self

    def update_points(
        self,
        index: NDArray[np.intp],
        law: Coefficients,
        A: FloatArray,
        B: FloatArray,
        C: FloatArray,
        use: NDArray[np.bool_],
    ) -> None:
        """Replace the rows of the intervals ``index`` (K,) by those of their points: ``law`` (K, P), ``A``, ``B``,
        ``C``, ``use`` (K, P, R), with the kind bounds :meth:`from_points` was given."""
        assert self._bounds is not None, "from_points builds the problems update_points updates"
        lo, hi = self._bounds
        at = np.ascontiguousarray(index, dtype=np.intp)
        while (
            j := kernels.polygons_points(law.u0, law.u1, law.x0, law.x1, A, B, C, use, lo, hi, at, *self._poly)
        ) >= 0:
            self._grow(2 * self._poly[0].shape[1])
            law = Coefficients(law.u0[j:], law.u1[j:], law.x0[j:], law.x1[j:])
            A, B, C, use, at = A[j:], B[j:], C[j:], use[j:], at[j:]

    def update(self, index: NDArray[np.intp], rows: Inequalities) -> None:
        """Replace the rows of the intervals ``index`` by ``rows`` (all the points of those intervals)."""
        a, b, hi, lo = (np.ascontiguousarray(m, dtype=float) for m in (rows.alpha, rows.beta, rows.hi, rows.lo))
        at = np.ascontiguousarray(index, dtype=np.intp)
        while (j := kernels.polygons(a, b, hi, lo, at, *self._poly)) >= 0:
            self._grow(2 * self._poly[0].shape[1])
            a, b, hi, lo, at = a[j:], b[j:], hi[j:], lo[j:], at[j:]

    def _grow(self, need: int) -> None:
        have = self._poly[0].shape[1]
        if need > have:
            grown = _alloc(self.intervals, (need - 3) // 2)
            for old, new in zip(self._poly[:5], grown[:5], strict=True):
                new[:, :have] = old
            self._poly = (*grown[:5], self._poly[5])

    @property
    def intervals(self) -> int:
        return int(self._poly[5].shape[0])

    def controllable(self, fix_lo: FloatArray, fix_hi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(I + 1,) lower and upper bounds of the controllable sets K_i, with each node's x also kept within
        [``fix_lo``, ``fix_hi``] (I + 1,); raises :class:`Unreachable` at the first interval (from the end) where
        K_i is empty."""
        n = self.intervals
        lo, hi = np.zeros(n + 1), np.zeros(n + 1)
        fl, fh = (np.ascontiguousarray(f, dtype=float) for f in (fix_lo, fix_hi))
        empty = kernels.backward(*self._poly, fl, fh, lo, hi)
        if empty >= 0:
            raise Unreachable(int(empty))
        return lo, hi

    def solve(self, fix_lo: FloatArray, fix_hi: FloatArray) -> FloatArray:
        """(I + 1,) the largest feasible x at every node (x_0 within its fix, rest at the end by ``fix_*[-1]``)."""
        lo, hi = self.controllable(fix_lo, fix_hi)
        x = np.zeros(lo.size)
        PA, PB, PC, _, _, PN = self._poly
        kernels.forward(PA, PB, PC, PN, lo, hi, x)
        return x
