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
  [lo_i, hi_i] found by Fourier–Motzkin elimination of x_{i+1}. The pairs of rows that do not involve K_{i+1} are
  eliminated once for all intervals, vectorised (:class:`IntervalProblem`); only the pairs with K_{i+1}'s two bounds
  are left to the sequential pass (a few vector operations per interval);
- forward: x_0 = 0, then x_{i+1} the largest value in K_{i+1} compatible with x_i (one min per interval).

tests/test_speed_law.py solves the same rows with HiGHS (maximise Σ x) and compares.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.speedlaw.law import Coefficients

#: Relative slack when comparing a controllable set's bounds (round-off of the elimination).
SLACK = 1e-12
#: Intervals per chunk of the vectorised elimination (bounds memory: chunk × rows² floats).
CHUNK = 256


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
    law: Coefficients, A: FloatArray, B: FloatArray, C: FloatArray, lo: FloatArray, hi: FloatArray,
    use: NDArray[np.bool_] | None = None,
) -> Inequalities:  # fmt: skip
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

    return Inequalities(alpha=pack(alpha, 0.0), beta=pack(beta, 0.0), hi=pack(g_hi, np.inf), lo=pack(g_lo, np.inf),
                        kind=np.take_along_axis(kinds.reshape(n, -1), order, axis=1))  # fmt: skip


def _ratio(num: FloatArray, den: FloatArray, where: NDArray[np.bool_], fill: float) -> FloatArray:
    out = np.full(np.broadcast(num, den).shape, fill)
    np.divide(num, den, out=out, where=where)
    return out


@dataclass
class Elimination:
    """Per interval (I,) the bounds on x_i that hold whatever K_{i+1} is (``upper``, ``lower``), and the rows left
    for the sequential pass: x_{i+1} ≤ gp − ap x_i and x_{i+1} ≥ −gn + ap x_i (I, K), inf where absent."""

    upper: FloatArray
    lower: FloatArray
    gp: FloatArray
    gn: FloatArray
    ap: FloatArray


def eliminate(rows: Inequalities) -> Elimination:
    """Fourier–Motzkin elimination of x_{i+1} from each interval's rows, less the two bounds of K_{i+1}.

    Each pair of rows (α, β, γ_hi, γ_lo) gives, with ap = α/β: an upper bound x_{i+1} ≤ gp − ap x_i and a lower
    bound x_{i+1} ≥ −gn + ap x_i (gp, gn = γ_hi/|β|, γ_lo/|β| as the sign of β sorts them); rows with β = 0 bound
    x_i alone. Pairing the upper bound of row p with the lower of row n: (ap_p − ap_n) x_i ≤ gp_p + gn_n.
    """
    a, b = rows.alpha, rows.beta
    flat = b == 0.0
    mag = np.abs(b)
    up_gamma = np.where(b > 0.0, rows.hi, rows.lo)
    down_gamma = np.where(b > 0.0, rows.lo, rows.hi)
    gp = _ratio(up_gamma, mag, ~flat, np.inf)
    gn = _ratio(down_gamma, mag, ~flat, np.inf)
    ap = _ratio(a, b, ~flat, 0.0)
    with np.errstate(invalid="ignore"):
        upper = np.minimum(np.min(_ratio(rows.hi, a, flat & (a > 0.0), np.inf), axis=1),
                           np.min(_ratio(rows.lo, -a, flat & (a < 0.0), np.inf), axis=1))  # fmt: skip
        lower = np.maximum(np.max(_ratio(rows.hi, a, flat & (a < 0.0), -np.inf), axis=1),
                           np.max(_ratio(-rows.lo, a, flat & (a > 0.0), -np.inf), axis=1))  # fmt: skip
    broken = np.any(flat & (a == 0.0) & ((rows.hi < 0.0) | (rows.lo < 0.0)), axis=1)
    for start in range(0, a.shape[0], CHUNK):
        part = slice(start, start + CHUNK)
        coef = ap[part, :, None] - ap[part, None, :]
        rhs = gp[part, :, None] + gn[part, None, :]
        finite = np.isfinite(rhs)
        pos, neg = finite & (coef > 0.0), finite & (coef < 0.0)
        upper[part] = np.minimum(upper[part], np.min(_ratio(rhs, coef, pos, np.inf), axis=(1, 2)))
        lower[part] = np.maximum(lower[part], np.max(_ratio(rhs, coef, neg, -np.inf), axis=(1, 2)))
        broken[part] |= np.any(finite & (coef == 0.0) & (rhs < 0.0), axis=(1, 2))
    return Elimination(upper=np.where(broken, -np.inf, upper), lower=np.maximum(lower, 0.0), gp=gp, gn=gn, ap=ap)


def envelope(E: FloatArray, F: FloatArray, H: FloatArray, reach: FloatArray, sign: float) -> NDArray[np.bool_]:
    """Per row i, the columns of E + F y + H y′ that can be the envelope — the min (``sign`` = −1) or the max
    (+1) over the columns — for some y, y′ in [0, ``reach``_i]: a column whose best value over that box is worse
    than another column's worst never is. A larger ``reach`` keeps more columns (a superset: the same envelope)."""
    r = np.where(np.isfinite(reach), reach, np.inf)[:, None]
    with np.errstate(invalid="ignore"):
        big = E + np.where(F > 0.0, F * r, 0.0) + np.where(H > 0.0, H * r, 0.0)
        small = E + np.where(F < 0.0, F * r, 0.0) + np.where(H < 0.0, H * r, 0.0)
    big, small = np.nan_to_num(big, nan=np.inf), np.nan_to_num(small, nan=-np.inf)
    if sign < 0.0:
        keep = np.isfinite(E) & (small <= np.min(big, axis=1, keepdims=True))
    else:
        keep = np.isfinite(E) & (big >= np.max(small, axis=1, keepdims=True))
    return np.asarray(keep, dtype=bool)


class Columns:
    """Per interval, its envelope columns (E, F, H) as the span ``start[i]:stop[i]`` of flat Python lists, for
    the sequential passes; :meth:`put` appends an interval's new columns (the old span is left unused)."""

    def __init__(self, n: int) -> None:
        self.E: list[float] = []
        self.F: list[float] = []
        self.H: list[float] = []
        self.start: list[int] = [0] * n
        self.stop: list[int] = [0] * n

    def put(self, index: NDArray[np.intp], keep: NDArray[np.bool_], E: FloatArray, F: FloatArray,
            H: FloatArray) -> None:  # fmt: skip
        """Set the columns of the intervals ``index`` (K,) to those of ``E``, ``F``, ``H`` (K, C) where ``keep``."""
        if index.size == len(self.start):
            self.E, self.F, self.H = [], [], []
        base = len(self.E)
        self.E += E[keep].tolist()
        self.F += F[keep].tolist()
        self.H += H[keep].tolist()
        stop = base + np.cumsum(keep.sum(axis=1))
        start = np.concatenate([[base], stop[:-1]])
        for i, lo, hi in zip(index.tolist(), start.tolist(), stop.tolist(), strict=True):
            self.start[i], self.stop[i] = lo, hi


def _pad(a: FloatArray, width: int, fill: float) -> FloatArray:
    return a if a.shape[1] >= width else np.pad(a, ((0, 0), (0, width - a.shape[1])), constant_values=fill)


class IntervalProblem:
    """The eliminated rows of every interval, ready for :meth:`solve`; :meth:`update` replaces some intervals'.

    The sequential passes read per-interval Python lists (the envelope columns of :func:`envelope`), built once
    and rebuilt by :meth:`update` only for the intervals it replaces: a refinement round costs in proportion to
    what it changed, plus one skip test per unchanged interval.
    """

    def __init__(self, rows: Inequalities) -> None:
        self.rows = rows
        self.e = eliminate(rows)
        n = self.intervals
        # The last pass's answers, reused where an interval's rows and its neighbour's set did not change.
        self._dirty = np.ones(n, dtype=bool)
        self._last: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray] | None = None
        # Per interval: the backward pass's upper and lower columns, the forward pass's, and the flat rows' bounds.
        self._up, self._low, self._cand = Columns(n), Columns(n), Columns(n)
        self._gp0: list[float] = [0.0] * n
        self._gn0: list[float] = [0.0] * n
        self._fix: tuple[FloatArray, FloatArray] | None = None

    def update(self, index: NDArray[np.intp], rows: Inequalities) -> None:
        """Replace the rows of the intervals ``index`` by ``rows`` (all the points of those intervals)."""
        width = max(self.rows.alpha.shape[1], rows.alpha.shape[1])
        old, new = self.rows, rows

        def merge(a: Any, b: Any, fill: float) -> Any:
            out = _pad(a, width, fill).copy()
            out[index] = _pad(b, width, fill)
            return out

        self.rows = Inequalities(alpha=merge(old.alpha, new.alpha, 0.0), beta=merge(old.beta, new.beta, 0.0),
                                 hi=merge(old.hi, new.hi, np.inf), lo=merge(old.lo, new.lo, np.inf),
                                 kind=merge(old.kind, new.kind, 0))  # fmt: skip
        part = eliminate(rows)
        e = self.e
        k = max(e.gp.shape[1], part.gp.shape[1])
        gp, gn, ap = _pad(e.gp, k, np.inf).copy(), _pad(e.gn, k, np.inf).copy(), _pad(e.ap, k, 0.0).copy()
        gp[index], gn[index], ap[index] = _pad(part.gp, k, np.inf), _pad(part.gn, k, np.inf), _pad(part.ap, k, 0.0)
        e.upper[index], e.lower[index] = part.upper, part.lower
        self.e = Elimination(upper=e.upper, lower=e.lower, gp=gp, gn=gn, ap=ap)
        self._dirty[index] = True
        if self._fix is not None:
            self._columns(index, *self._fix)

    @property
    def intervals(self) -> int:
        return int(self.e.gp.shape[0])

    def _columns(self, index: NDArray[np.intp], fix_lo: FloatArray, fix_hi: FloatArray) -> None:
        """Rebuild the per-interval lists of the intervals ``index`` (sorted) for the fixes ``fix_lo``, ``fix_hi``.

        Against K_{i+1} = [lo′, hi′]: an upper-bound row x_{i+1} ≤ gp − ap x_i needs ap x_i ≤ gp − lo′, a
        lower-bound row x_{i+1} ≥ −gn − ap x_i needs −ap x_i ≤ gn + hi′; each is a bound on x_i of the form
        E + F lo′ + H hi′ (an upper one where the coefficient of x_i is positive, else a lower one). hi′ (and
        lo′ ≤ hi′) lies in [0, reach], reach = min(upper_{i+1}, fix_hi_{i+1}) at the time of the build: later
        updates only lower upper_{i+1}, so the columns kept stay a superset of the ones that can bind.
        """
        e = self.e
        gp, gn, ap = e.gp[index], e.gn[index], e.ap[index]
        nz = ap != 0.0
        inv = _ratio(np.ones_like(ap), ap, nz, 0.0)
        with np.errstate(invalid="ignore"):
            E = np.concatenate([gp * inv, -gn * inv], axis=1)
        F = np.concatenate([-inv, np.zeros_like(inv)], axis=1)
        H = np.concatenate([np.zeros_like(inv), -inv], axis=1)
        coef = np.concatenate([ap, -ap], axis=1)
        present = np.concatenate([np.isfinite(gp), np.isfinite(gn)], axis=1) & (coef != 0.0)
        up, down = present & (coef > 0.0), present & (coef < 0.0)
        U, UF, UH = np.where(up, E, np.inf), np.where(up, F, 0.0), np.where(up, H, 0.0)
        L, LF, LH = np.where(down, E, -np.inf), np.where(down, F, 0.0), np.where(down, H, 0.0)
        flat = ap == 0.0
        gp0 = np.min(np.where(flat, gp, np.inf), axis=1).tolist()  # needs gp ≥ lo′
        gn0 = np.min(np.where(flat, gn, np.inf), axis=1).tolist()  # needs gn ≥ −hi′
        upper_all = np.append(np.minimum(e.upper[1:], fix_hi[1:-1]), fix_hi[-1])
        reach = upper_all[index]
        self._up.put(index, envelope(U, UF, UH, reach, -1.0), U, UF, UH)
        self._low.put(index, envelope(L, LF, LH, reach, 1.0), L, LF, LH)
        # The forward pass: x_i ∈ [0, hi_i] with hi_i ≤ min(upper_i, fix_hi_i), the rows that can attain
        # min_p (gp − ap x_i) there.
        cE, zero, cap = (
            np.where(np.isfinite(gp), gp, np.inf),
            np.zeros_like(ap),
            np.minimum(e.upper[index], fix_hi[index]),
        )
        self._cand.put(index, envelope(cE, -ap, zero, cap, -1.0), cE, -ap, zero)
        for j, i in enumerate(index.tolist()):
            self._gp0[i], self._gn0[i] = gp0[j], gn0[j]

    def _prepare(self, fix_lo: FloatArray, fix_hi: FloatArray) -> bool:
        """Build every interval's lists if the fixes changed; whether the last pass's answers can be reused."""
        fix, last = self._fix, self._last
        if fix is None or not (np.array_equal(fix[0], fix_lo) and np.array_equal(fix[1], fix_hi)):
            self._fix = (fix_lo.copy(), fix_hi.copy())
            self._columns(np.arange(self.intervals), fix_lo, fix_hi)
        return last is not None and np.array_equal(last[3], fix_lo) and np.array_equal(last[4], fix_hi)

    def controllable(self, fix_lo: FloatArray, fix_hi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(I + 1,) lower and upper bounds of the controllable sets K_i, with each node's x also kept within
        [``fix_lo``, ``fix_hi``] (I + 1,); raises :class:`Unreachable` at the first interval (from the end) where
        K_i is empty (the bounds on x_i against K_{i+1}: :meth:`_columns`)."""
        reuse = self._prepare(fix_lo, fix_hi)
        e = self.e
        n = self.intervals
        lo: list[float] = [0.0] * (n + 1)
        hi: list[float] = [0.0] * (n + 1)
        lo[n], hi[n] = float(fix_lo[n]), float(fix_hi[n])
        gp0, gn0 = self._gp0, self._gn0
        uE, uF, uH, us, ue = self._up.E, self._up.F, self._up.H, self._up.start, self._up.stop
        lE, lF, lH, ls, le = self._low.E, self._low.F, self._low.H, self._low.start, self._low.stop
        upper_s, lower_s = e.upper.tolist(), e.lower.tolist()
        fl, fh = fix_lo.tolist(), fix_hi.tolist()
        lo_next, hi_next = lo[n], hi[n]
        last = self._last
        dirty = self._dirty if reuse else np.ones(n, dtype=bool)
        dirty_l = dirty.tolist()
        # The last dirty interval at or before each: an unchanged stretch between two is copied whole.
        before = np.maximum.accumulate(np.where(dirty, np.arange(n), -1)).tolist()
        old_lo, old_hi = (last[0].tolist(), last[1].tolist()) if last is not None and reuse else ([], [])
        i = n - 1
        while i >= 0:
            if not dirty_l[i] and lo_next == old_lo[i + 1] and hi_next == old_hi[i + 1]:
                # Same rows, same K_{i+1}: the same K_i, and so on down to the next dirty interval.
                j = before[i]
                lo[j + 1 : i + 1] = old_lo[j + 1 : i + 1]
                hi[j + 1 : i + 1] = old_hi[j + 1 : i + 1]
                lo_next, hi_next = lo[j + 1], hi[j + 1]
                i = j
                continue
            # (Comparisons inline, not abs/min/max calls: this loop is the solver's hot path.)
            if gp0[i] < lo_next - SLACK * (lo_next if lo_next >= 0.0 else -lo_next) or \
                    gn0[i] < -hi_next - SLACK * (hi_next if hi_next >= 0.0 else -hi_next):  # fmt: skip
                raise Unreachable(i)
            upper, v = upper_s[i], fh[i]
            if v < upper:
                upper = v
            for k in range(us[i], ue[i]):
                v = uE[k] + uF[k] * lo_next + uH[k] * hi_next
                if v < upper:
                    upper = v
            lower, v = lower_s[i], fl[i]
            if v > lower:
                lower = v
            for k in range(ls[i], le[i]):
                v = lE[k] + lF[k] * lo_next + lH[k] * hi_next
                if v > lower:
                    lower = v
            if not lower <= upper:
                if not lower - upper <= SLACK * max(abs(upper), abs(lower), 1e-300):
                    raise Unreachable(i)
                lower = upper
            lo[i] = lo_next = lower
            hi[i] = hi_next = upper
            i -= 1
        return np.array(lo), np.array(hi)

    def solve(self, fix_lo: FloatArray, fix_hi: FloatArray) -> FloatArray:
        """(I + 1,) the largest feasible x at every node (x_0 within its fix, rest at the end by ``fix_*[-1]``)."""
        lo, hi = self.controllable(fix_lo, fix_hi)
        last = self._last
        n = self.intervals
        reuse = last is not None and np.array_equal(last[3], fix_lo) and np.array_equal(last[4], fix_hi)
        x: list[float] = [0.0] * (n + 1)
        x[0] = xi = float(lo[0])
        cE, cF, cs, ce = self._cand.E, self._cand.F, self._cand.start, self._cand.stop
        lo_l, hi_l = lo.tolist(), hi.tolist()
        if last is not None and reuse:
            old_x = last[2].tolist()
            changed = self._dirty | (lo[1:] != last[0][1:]) | (hi[1:] != last[1][1:])
        else:
            old_x = []
            changed = np.ones(n, dtype=bool)
        changed_l = changed.tolist()
        # The first changed interval at or after each (n past the last).
        after = np.minimum.accumulate(np.where(changed, np.arange(n), n)[::-1])[::-1].tolist()
        i = 0
        while i < n:
            if not changed_l[i] and xi == old_x[i]:
                # Same rows, same K_{i+1}, same x_i: the same x_{i+1}, and so on up to the next changed interval.
                j = after[i]
                x[i + 1 : j + 1] = old_x[i + 1 : j + 1]
                xi = x[j]
                i = j
                continue
            reach = hi_l[i + 1]
            for k in range(cs[i], ce[i]):
                v = cE[k] + cF[k] * xi
                if v < reach:
                    reach = v
            v = lo_l[i + 1]
            x[i + 1] = xi = v if v > reach else reach
            i += 1
        out = np.array(x)
        self._last = (lo, hi, out.copy(), fix_lo.copy(), fix_hi.copy())
        self._dirty[:] = False
        return out
