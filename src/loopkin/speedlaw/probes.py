"""The refinement's probes (:mod:`loopkin.speedlaw.solver`): how far the rows at a probe point exceed their bounds
under the solved nodes (:func:`violation`), and the burst of further points around a peak probed before
(:func:`burst`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.speedlaw.constraints import Kinds
from loopkin.speedlaw.law import coefficients

#: Extra probe points on each side of the vertex for an (interval, kind) probed before (:func:`burst`).
BURST = 2


def violation(
    A: FloatArray,
    B: FloatArray,
    C: FloatArray,
    w: FloatArray,
    s: FloatArray,
    x: FloatArray,
    kind: Kinds,
    index: NDArray[np.intp] | None = None,
) -> FloatArray:
    """(I, P, R) how far each row exceeds its bound at the points, relative to the bound (≤ 0 when within); with
    ``index``, the points are those of the intervals ``index`` (one row each)."""
    at = np.arange(s.size - 1) if index is None else index
    c = coefficients(np.diff(s), w, at)
    u = c.u0 * x[at, None] + c.u1 * x[at + 1, None]
    xs = c.x0 * x[at, None] + c.x1 * x[at + 1, None]
    value = A * u[:, :, None] + B * xs[:, :, None] + C
    scale = np.maximum(np.abs(kind.hi), np.where(np.isfinite(kind.lo), np.abs(kind.lo), 0.0))
    with np.errstate(invalid="ignore"):
        over = np.maximum(value - kind.hi, kind.lo - value) / scale
    return np.asarray(np.nan_to_num(over, nan=-np.inf))


def burst(
    w: FloatArray, at_i: NDArray[np.intp], at_w: FloatArray, at_r: NDArray[np.intp], probed: NDArray[np.intp]
) -> tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]:
    """The probes (interval, w, kind) with, for each (interval, kind) probed before (a peak the parabolas approach
    slowly, as next to a node, or one that moves as x changes between rounds), :data:`BURST` more points on each
    side of the vertex, between it and the nearest existing point there, at 1/4, 1/16… of that distance from the
    point: one round instead of as many halvings, whichever way the peak moves. Every point is a true constraint
    point (the limits hold everywhere), so the answer is the one the halvings approach."""
    again = probed[at_i, at_r] > 0
    if not again.any():
        return at_i, at_w, at_r
    ii, ww, rr = at_i[again], at_w[again], at_r[again]
    wi = w[ii]
    with np.errstate(invalid="ignore"):  # NaN: unused columns
        below = np.nanmax(np.where(wi < ww[:, None], wi, -np.inf), axis=1)  # w = 0 is always a point
        above = np.nanmin(np.where(wi > ww[:, None], wi, np.inf), axis=1)  # and w = 1
    steps = 0.25 ** np.arange(1, BURST + 1)
    extra = np.concatenate(
        [
            below[:, None] + (ww - below)[:, None] * steps[None, :],
            above[:, None] + (ww - above)[:, None] * steps[None, :],
        ],
        axis=1,
    )
    return (
        np.concatenate([at_i, np.repeat(ii, 2 * BURST)]),
        np.concatenate([at_w, extra.ravel()]),
        np.concatenate([at_r, np.repeat(rr, 2 * BURST)]),
    )
