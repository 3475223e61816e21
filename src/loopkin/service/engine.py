"""What one worker process holds (:class:`Engine`: the arms, the threads that run the CPU work, the CPU-time cap of
one request) and how answers are written (:func:`dumps`: orjson, numpy columns serialised from the arrays).

The CPU-time cap: a request's work runs in one worker thread; every 50 ms the event loop reads that thread's CPU
clock (``pthread_getcpuclockid``), and once it passes :attr:`Engine.cpu_seconds` it raises an exception in the
thread (``PyThreadState_SetAsyncExc``), which stops the work at its next Python step (a single numpy, Pinocchio or
SciPy call finishes first; a module being imported is finished first too, since a half-made module would break every
later request). The request is answered 422 :class:`CpuTimeExceeded`; the worker goes on serving.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any, TypeVar

import anyio
import numpy as np
import orjson

from loopkin import api
from loopkin.errors import InvalidInput
from loopkin.service.security import DEFAULT_CPU_SECONDS

#: The most samples one request may ask for (per arm): 100 s of motion at dt = 1 ms. A request beyond it gets 413.
MAX_SAMPLES = 100_000
#: The most objective calls one /place search may plan (:func:`loopkin.api.place_evaluations`; the default search
#: plans 552 and took 1.7 s on the SCARA over HTTP, 2026-12-21).
MAX_PLACE_EVALUATIONS = 2500
#: The largest request body [bytes]; a request is a few hundred bytes. Larger bodies get 413 without being parsed.
MAX_BODY_BYTES = 64 * 1024
#: Worker threads per process that run the CPU-bound handlers (with the GIL, more would only interleave them).
CPU_THREADS = 2
#: How often the CPU clock of a request's thread is read [s].
CPU_POLL_SECONDS = 0.05
JSON = "application/json"

T = TypeVar("T")


class CpuTimeExceeded(InvalidInput):
    """One request's work used more CPU time than the server allows (``limit`` [s]; ``used`` [s] when stopped)."""

    def __init__(self, limit: float, used: float) -> None:
        problem = f"the request needed more than {limit:g} s of CPU time (stopped after {used:.2f} s)"
        valid = (
            "a request that needs less: fewer samples (a larger dt), arms, strategies, radii or fit_samples, "
            "a smaller place search, or a server started with a larger cpu_limit (loopkin serve --cpu-limit)"
        )
        super().__init__("body", problem, valid)
        self.limit = limit
        self.used = used


class _Stop(BaseException):
    """Raised inside a worker thread whose request ran out of CPU time (a BaseException: no ``except Exception`` of
    the library swallows it)."""


class _Watch:
    """The CPU clock of the thread that runs one request's work, and the means to stop it."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.ident: int | None = None
        self.clock: int | None = None
        self.started = 0.0  # the thread's CPU clock when the work started [s] (threads are reused)
        self.last = 0.0  # CPU seconds used, as last read
        self.stopped = False

    def start(self) -> None:
        with self.lock:
            self.ident = threading.get_ident()
            self.clock = time.pthread_getcpuclockid(self.ident)
            self.started = time.clock_gettime(self.clock)

    def finish(self) -> None:
        """The work is done: no stop may arrive after this (a pending one is withdrawn)."""
        with self.lock:
            if self.stopped and self.ident is not None:
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self.ident), None)
            self.ident = None

    @property
    def running(self) -> bool:
        return self.ident is not None

    def used(self) -> float:
        """CPU seconds the work has used so far (0 before it started; the last reading once its thread is gone)."""
        if self.clock is not None:
            with contextlib.suppress(OSError):  # OSError: the thread has ended
                self.last = time.clock_gettime(self.clock) - self.started
        return self.last

    def importing(self) -> bool:
        """Whether the thread is importing a module now (a stop there would leave a half-made module in
        ``sys.modules``, and every later request that imports it would fail: seen with ``scipy.stats``)."""
        frame = sys._current_frames().get(self.ident) if self.ident is not None else None
        while frame is not None:
            if frame.f_code.co_filename.startswith("<frozen importlib"):
                return True
            frame = frame.f_back
        return False

    def stop(self) -> None:
        """Raise :class:`_Stop` in the thread, unless it is importing (then the next poll tries again)."""
        with self.lock:
            if self.ident is not None and not self.stopped and not self.importing():
                self.stopped = True
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self.ident), ctypes.py_object(_Stop))


@dataclass
class Engine:
    """What one worker process holds: the arms on their default bases, loaded once, shared read-only by requests
    (each request makes its own Pinocchio ``Data``), the limiter of the CPU threads, and ``cpu_seconds``: the CPU
    time one request's work may take [s]."""

    arms: dict[str, Any] = field(default_factory=dict)
    limiter: anyio.CapacityLimiter | None = None
    records: dict[str, bytes] = field(default_factory=dict)
    cpu_seconds: float = DEFAULT_CPU_SECONDS

    def load(self, name: str, base: Any) -> Any:
        """:data:`loopkin.api.ArmLoader`: the preloaded arm for the default base, a fresh copy for another."""
        from loopkin.robots import load_arm

        if base is not None:
            return load_arm(name, base)
        if name not in self.arms:
            self.arms[name] = load_arm(name)
        return self.arms[name]

    def preload(self) -> None:
        """The paper's arms (quick to load); the example-robot-data arms load on first use."""
        for name in api.arm_names():
            self.load(name, None)

    async def cached(self, name: str, document: Callable[[str, api.ArmLoader], dict[str, Any]]) -> bytes:
        """The JSON of ``document(name, self.load)`` for a registry arm, made once (in a worker thread: an arm not
        loaded yet takes seconds) and kept; an unknown name is :class:`~loopkin.errors.UnknownArm`."""
        key = f"{document.__name__}:{name}"
        if key not in self.records:
            if name not in api.registry_names():
                from loopkin.errors import UnknownArm

                raise UnknownArm("arm", name, api.registry_names())
            self.records[key] = await self.run(lambda: dumps(document(name, self.load)))
        return self.records[key]

    async def run(self, fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
        """Run ``fn`` in a worker thread (at most :data:`CPU_THREADS` at once per process), stopped with
        :class:`CpuTimeExceeded` once it has used :attr:`cpu_seconds` of CPU time."""
        if self.limiter is None:
            self.limiter = anyio.CapacityLimiter(CPU_THREADS)
        watch = _Watch()
        work = partial(fn, *args, **kwargs)

        def watched() -> T:
            watch.start()
            try:
                return work()
            finally:
                watch.finish()

        loop = asyncio.get_running_loop()
        timer: asyncio.TimerHandle | None = None

        def police() -> None:  # on the event loop, every CPU_POLL_SECONDS while the work runs
            nonlocal timer
            if watch.running and watch.used() > self.cpu_seconds:
                watch.stop()
            if not watch.stopped:
                timer = loop.call_later(CPU_POLL_SECONDS, police)

        timer = loop.call_later(CPU_POLL_SECONDS, police)
        try:
            result = await anyio.to_thread.run_sync(watched, limiter=self.limiter)
        except BaseException:
            # Whatever the stop turned into where it landed (a library may catch it and raise its own error, or
            # swallow it and return what it had): the request ran out of CPU time.
            if watch.stopped:
                raise CpuTimeExceeded(self.cpu_seconds, watch.used()) from None
            raise
        finally:
            timer.cancel()
        if watch.stopped:
            raise CpuTimeExceeded(self.cpu_seconds, watch.used())
        return result


def dumps(document: Any) -> bytes:
    """JSON bytes of ``document``; numpy arrays and scalars written by orjson directly, non-finite numbers as null."""
    return orjson.dumps(document, option=orjson.OPT_SERIALIZE_NUMPY)


def contiguous(columns: dict[str, Any]) -> dict[str, Any]:
    """``columns`` with every array C-contiguous (what orjson serialises)."""
    return {k: np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v for k, v in columns.items()}
