"""The cold-seed table: random configurations with their tool poses, ranked by pose distance to a target, so that the
cold solver (:mod:`loopkin.ik.cold`) starts near a solution instead of at a fixed home."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.errors import InvalidInput
from loopkin.ik.kinematics import is_plain
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

#: Random configurations in a cold seed table (:class:`ColdSeeds`) and the starts taken from it, nearest first,
#: before random restarts.
SEED_COUNT = 8192
SEED_STARTS = 16
#: Length [m] that weighs like 1 rad in the pose distance of :class:`ColdSeeds`. 0.25 m: the nearest seed so weighed
#: needs fewer Newton steps than with 0.5 m (UR5, 2 × 1500 random poses: mean 10.9 / 11.8 against 12.2 / 12.4
#: steps, ≤ 6 steps for 49.1 / 48.8 % against 45.0 / 46.6 %; 0.1 m and 1 m were worse).
SEED_LENGTH = 0.25
#: Cells of a seed table (:meth:`ColdSeeds._cells`) and how many cells each seed is in (its nearest centres).
SEED_CELLS = 64
SEED_CELL_OVERLAP = 3
_SEED_RNG = 20261213  # the table's own stream: not the seed of any caller's poses


def wrap_into_limits(q: FloatArray, revolute: NDArray[np.bool_], lower: FloatArray, upper: FloatArray) -> bool:
    """Move revolute joints of ``q`` (in place) by multiples of 2π into [lower, upper] where they are outside;
    True if ``q`` then lies within all the limits."""
    if all(lo <= x <= hi for x, lo, hi in zip(q.tolist(), lower.tolist(), upper.tolist(), strict=True)):
        return True  # on Python floats: cheaper than the arrays below for a handful of joints
    outside = (q < lower) | (q > upper)
    if not outside.any():
        return True
    fix = outside & revolute
    turns = np.ceil((lower[fix] - q[fix]) / (2.0 * np.pi))
    q[fix] += 2.0 * np.pi * turns
    return bool(np.all((q >= lower) & (q <= upper)))


class ColdSeeds:
    """Starts for the cold solver: :data:`SEED_COUNT` random configurations (uniform in each moving joint's
    position range clipped to ±π, held joints at home; a fixed random stream) with their tool poses
    (``features`` (count, 12), see :func:`pose_feature`), ranked for a target by the pose distance |Δp|²/L² + |ΔR|²_F/2
    (L = :data:`SEED_LENGTH`; |ΔR|²_F/2 ≈ θ² for a small rotation angle θ), so the solver starts near a solution
    instead of at a fixed home. Build it once per model and task (0.13 s of CPU for the UR5 under load, 0.07 s
    of it the cells): :func:`cold_seeds` caches it."""

    def __init__(self, model: pin.Model, frame_id: int, task: ToolTask, count: int = SEED_COUNT) -> None:
        if not is_plain(model):
            raise InvalidInput("model", "seed tables need joints with nq = nv", "solve_task_cold without seeds")
        rng = np.random.default_rng(_SEED_RNG)
        lower = np.maximum(np.asarray(model.lowerPositionLimit, dtype=float), -np.pi)
        upper = np.minimum(np.asarray(model.upperPositionLimit, dtype=float), np.pi)
        q = rng.uniform(lower, upper, (count, model.nq))
        held = list(task.held_q)
        if held:
            q[:, held] = np.asarray(task.home, dtype=float)[held]
        data = model.createData()
        features = np.empty((count, 12))
        for k in range(count):
            pin.framesForwardKinematics(model, data, q[k])
            features[k] = pose_feature(data.oMf[frame_id].translation, data.oMf[frame_id].rotation, task.mode)[:12]
        self.q = q
        self.features = features
        #: (13, count) [-2 f_i, |f_i|²] as columns: ``[f, 1] @ ranking`` is |f_i - f|² - |f|² in one product
        #: (float32: it only orders the seeds, and half the bytes is a quarter less time; one row per feature
        #: component, so the product runs along contiguous rows, 2-3x faster than (count, 13) rows).
        self.ranking = np.ascontiguousarray(
            np.hstack([-2.0 * features, np.einsum("ij,ij->i", features, features)[:, None]]).T, dtype=np.float32
        )
        self._cells(features)
        #: Features [f0, 0] (13,) of the solver's start configurations and |f0|², by the starts' bytes (filled by the
        #: cold solver).
        self.start_features: dict[bytes, tuple[FloatArray, float]] = {}

    def _cells(self, features: FloatArray) -> None:
        """The table cut into :data:`SEED_CELLS` cells around centres in feature space (Lloyd's k-means, 8 rounds
        from the first seeds), each seed in the cells of its :data:`SEED_CELL_OVERLAP` nearest centres, so that the
        nearest seed of a target is found, nearly always, in its nearest centre's cell: a product over ~1/20 of the
        table, which also stays in cache between solves. ``center_ranking`` (13, cells) and ``cell_ranking[c]``
        (13, n_c) are laid out as :attr:`ranking`; ``cell_index[c]`` (n_c,) are the cell's rows of the table."""
        cells = min(SEED_CELLS, len(features))
        centers = features[:cells].copy()
        for _ in range(8):
            d = np.einsum("ij,ij->i", features, features)[:, None] - 2.0 * features @ centers.T
            d += np.einsum("ij,ij->i", centers, centers)[None, :]
            owner = np.argmin(d, axis=1)
            for c in range(cells):
                members = features[owner == c]
                if len(members):
                    centers[c] = members.mean(axis=0)
        d = -2.0 * features @ centers.T + np.einsum("ij,ij->i", centers, centers)[None, :]
        near = np.argsort(d, axis=1)[:, : min(SEED_CELL_OVERLAP, cells)]

        def ranking_of(f: FloatArray) -> NDArray[np.float32]:
            return np.ascontiguousarray(np.hstack([-2.0 * f, np.einsum("ij,ij->i", f, f)[:, None]]).T, dtype=np.float32)

        index = [np.flatnonzero((near == c).any(axis=1)) for c in range(cells)]
        kept = [c for c in range(cells) if index[c].size]  # a centre no seed has among its nearest: no cell
        self.center_ranking = ranking_of(centers[kept])
        self.cell_index = [index[c] for c in kept]
        self.cell_ranking = [ranking_of(features[i]) for i in self.cell_index]


def pose_feature(position: Any, rotation: Any, mode: str) -> FloatArray:
    """(13,) pose feature: position / L, the rotation's columns / √2 (only z for ``axis``, none for ``free``), 1."""
    scaled = np.multiply(position, 1.0 / SEED_LENGTH)
    if mode == "fixed":
        return np.concatenate((scaled, np.multiply(np.asarray(rotation).T.ravel(), _INV_SQRT2), _ONE))
    if mode == "axis":
        return np.concatenate((scaled, np.multiply(np.asarray(rotation)[:, 2], _INV_SQRT2), _ZEROS_6, _ONE))
    return np.concatenate((scaled, _ZEROS_9, _ONE))


_ONE, _ZEROS_6, _ZEROS_9 = np.ones(1), np.zeros(6), np.zeros(9)
_INV_SQRT2 = 1.0 / math.sqrt(2.0)


_SEED_CACHE: dict[tuple[Any, ...], tuple[pin.Model, ColdSeeds]] = {}


def cold_seeds(model: pin.Model, frame_id: int, task: ToolTask) -> ColdSeeds | None:
    """The cached :class:`ColdSeeds` of ``model``, ``frame_id`` and the task's held joints (None for models with
    continuous joints)."""
    if not is_plain(model):
        return None
    held = task.held_q
    key = (id(model), frame_id, task.mode, held, tuple(float(task.home[j]) for j in held))
    hit = _SEED_CACHE.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    if len(_SEED_CACHE) >= 16:
        _SEED_CACHE.clear()
    seeds = ColdSeeds(model, frame_id, task)
    _SEED_CACHE[key] = (model, seeds)  # the model is kept alive with its table, so the id stays its own
    return seeds
