"""Joint torques by Pinocchio's recursive Newton-Euler algorithm, and the energies used to check them."""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

from loopkin.inputs import FloatArray

#: From this many samples on, :func:`rnea_torques` runs Pinocchio's batched ``rneaInParallel`` (one C++ call for
#: all samples, OpenMP threads) instead of one ``pin.rnea`` call per sample (~0.9 µs each from Python, against
#: ~0.5 µs per sample on one thread). Building its ``ModelPool`` costs ~20-40 µs, about 30 per-sample calls.
PARALLEL_MIN_SAMPLES = 64


#: Per-thread cache of ModelPools, keyed by (id(model), threads); an entry is used only while its model copy still
#: equals the caller's model (``Model ==`` compares every field, gravity included, ~1 µs), so a changed model gets a
#: fresh pool. Per thread: two threads never share a pool's Data.
_POOLS = threading.local()
_POOL_CACHE_SIZE = 8


def _pool(model: pin.Model, threads: int) -> pin.ModelPool:
    cache: dict[tuple[int, int], pin.ModelPool] = getattr(_POOLS, "cache", None) or {}
    _POOLS.cache = cache
    key = (id(model), threads)
    pool = cache.get(key)
    if pool is None or pool.getModel(0) != model:
        if len(cache) >= _POOL_CACHE_SIZE:
            cache.clear()
        pool = cache[key] = pin.ModelPool(model, threads)
    return pool


def rnea_torques(
    model: pin.Model,
    data: pin.Data,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    *,
    num_threads: int = 1,
) -> FloatArray:
    """``(N, nv)`` τ = RNEA(q, q̇, q̈) [N·m or N] with the model's gravity, at each of N samples.

    With at least :data:`PARALLEL_MIN_SAMPLES` samples, Pinocchio's ``rneaInParallel`` computes them in one C++
    call on ``num_threads`` threads over a ``ModelPool`` copied from ``model`` (cached per thread while the model is
    unchanged); the results are the same numbers as the per-sample loop, bit for bit (same algorithm). Fewer
    samples, or ``num_threads=0``, take the per-sample loop on ``data``.

    The default is one thread: parallelism comes from processes and requests (a service worker per core, a sweep),
    and OpenMP threads competing with them for the same cores run 2-3× slower than one thread, at times 40×
    (measured in ``benchmarks/bench_rnea.py``). Pass ``num_threads=k`` for k threads on an otherwise idle machine.
    """
    n = q.shape[0]
    threads = int(num_threads)
    if n < PARALLEL_MIN_SAMPLES or threads < 1:
        tau = np.empty(qd.shape)
        for i in range(n):
            tau[i] = pin.rnea(model, data, q[i], qd[i], qdd[i])
        return tau
    pool = _pool(model, threads)
    tau = np.empty((n, model.nv))
    # Pinocchio wants (nq, N) columns: the transposes of C-ordered (N, nq) arrays are those, without a copy.
    q_c, qd_c, qdd_c = (np.ascontiguousarray(x, dtype=float) for x in (q, qd, qdd))
    pin.rneaInParallel(threads, pool, q_c.T, qd_c.T, qdd_c.T, tau.T)
    return tau


def energies(model: pin.Model, data: pin.Data, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(N,)`` kinetic and ``(N,)`` potential energy [J] at each sample (potential zero at the base origin)."""
    kinetic = np.empty(q.shape[0])
    potential = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        kinetic[i] = pin.computeKineticEnergy(model, data, q[i], qd[i])
        potential[i] = pin.computePotentialEnergy(model, data, q[i])
    return kinetic, potential


#: Per-thread scratch ``pin.Data``: (model, its structure, data) by id(model). The entry holds the model itself, so
#: its id cannot be reused while cached; two threads never share a Data.
_SCRATCH = threading.local()
_SCRATCH_SIZE = 8


def scratch_data(model: pin.Model) -> pin.Data:
    """This thread's reusable ``pin.Data`` for ``model`` (made on first use, ~45 µs for a paper arm, about 0.05 µs
    per sample of the paper's path). Safe to reuse: every Pinocchio call of the stages and checks recomputes what it
    reads from (q, q̇, q̈) (the CRBA's unfilled lower triangle is not read: the check mirrors the upper one); a
    model whose joint or frame counts changed gets a new Data."""
    cache: dict[int, tuple[pin.Model, tuple[int, ...], pin.Data]] = getattr(_SCRATCH, "cache", None) or {}
    _SCRATCH.cache = cache
    shape = (model.njoints, model.nframes, model.nq, model.nv)
    entry = cache.get(id(model))
    if entry is None or entry[0] is not model or entry[1] != shape:
        if len(cache) >= _SCRATCH_SIZE:
            cache.clear()
        entry = cache[id(model)] = (model, shape, model.createData())
    return entry[2]
