"""The second-order law's grid and its points: the nodes over the path's arc length (:func:`grid`: about
``gridpoints`` intervals, nodes at every piece join and at the ends of held stretches, short intervals at both ends),
and the constraint rows A, B, C of the joint path at fractions w of every interval (:func:`evaluate`, :func:`room`:
(I, P, R) arrays with room for the refinement's further points)."""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.speedlaw.constraints import Kinds, rows
from loopkin.speedlaw.hold import CornerHold
from loopkin.speedlaw.joint_path import JointPathSolver, PathPlan

#: The first and last intervals are this fraction of the grid's spacing, reached in RAMP_STEPS geometric steps.
RAMP = 1e-4
RAMP_STEPS = 4


def grid(plan: PathPlan, gridpoints: int, held: CornerHold | None) -> tuple[FloatArray, NDArray[np.intp]]:
    """(I + 1,) nodes [m] and (I,) the piece of each interval: about ``gridpoints`` intervals, uniform in s
    between the breaks (piece joins and held-stretch ends)."""
    starts = plan.path.starts
    length = float(starts[-1])
    extra = [v for st in (held.stretches if held else ()) for v in st]
    breaks = np.unique(np.clip(np.concatenate([starts, extra]), 0.0, length))
    nodes: list[FloatArray] = [np.array([0.0])]
    pieces: list[NDArray[np.intp]] = []
    for lo, hi in itertools.pairwise(breaks):
        if hi - lo <= 1e-12 * length:
            continue
        count = max(2, math.ceil(gridpoints * (hi - lo) / length))
        nodes.append(np.linspace(lo, hi, count + 1)[1:])
        k = int(np.clip(np.searchsorted(starts, 0.5 * (lo + hi), side="right") - 1, 0, len(starts) - 2))
        pieces.append(np.full(count, k))
    s = np.concatenate(nodes)
    s[-1] = length
    piece = np.concatenate(pieces)
    # Short intervals at both ends (RAMP × the first interval, then ×10 up to it): the constant-jerk ramps from and
    # to rest cost time ∝ √Δ, so they are made short.
    d0, d1 = s[1] - s[0], s[-1] - s[-2]
    head = d0 * RAMP ** (np.arange(RAMP_STEPS, 0, -1) / RAMP_STEPS)
    tail = length - d1 * RAMP ** (np.arange(1, RAMP_STEPS + 1) / RAMP_STEPS)
    s = np.concatenate([[0.0], head, s[1:-1], tail, [length]])
    piece = np.concatenate([np.full(RAMP_STEPS, piece[0]), piece, np.full(RAMP_STEPS, piece[-1])])
    return s, piece


def evaluate(
    solve: JointPathSolver,
    s: FloatArray,
    piece: NDArray[np.intp],
    w: FloatArray,
    limits: JointLimits,
    kind: Kinds,
    width: int = 0,
) -> tuple[FloatArray, ...]:
    """(I, P, R) A, B, C at fractions ``w`` (P,) of every interval; with ``width`` > P, (I, width, R) arrays whose
    further columns are left unwritten (room for more points)."""
    delta = np.diff(s)
    sigma = (s[:-1, None] + w[None, :] * delta[:, None]).ravel()
    pieces = np.repeat(piece, w.size)
    # A node shared by two intervals of one piece is solved once (the IK is pointwise), in order of arc length.
    order = np.lexsort((sigma, pieces))
    first = np.ones(sigma.size, dtype=bool)
    first[1:] = (np.diff(sigma[order]) != 0.0) | (np.diff(pieces[order]) != 0)
    unique = order[first]
    back = np.empty(sigma.size, dtype=np.intp)
    back[order] = np.cumsum(first) - 1
    samples = solve(pieces[unique], sigma[unique])
    r = rows(samples, limits, kind)
    shape = (s.size - 1, w.size, len(kind))
    if width <= w.size:
        return r.A[back].reshape(shape), r.B[back].reshape(shape), r.C[back].reshape(shape)
    out = []
    for m in (r.A, r.B, r.C):
        room = np.empty((shape[0], width, shape[2]))
        np.take(m, back.reshape(shape[:2]), axis=0, out=room[:, : w.size])
        out.append(room)
    return tuple(out)


def room(arrays: tuple[FloatArray, ...], width: int) -> tuple[FloatArray, ...]:
    """The (I, P, R) ``arrays`` copied into (I, ``width``, R) ones whose further columns are left unwritten."""
    out = []
    for m in arrays:
        room = np.empty((m.shape[0], width, m.shape[2]))
        room[:, : m.shape[1]] = m
        out.append(room)
    return tuple(out)
