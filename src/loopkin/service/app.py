"""The FastAPI app: routes over :mod:`loopkin.api`, errors as ``{"error": {...}}``, a cap on bodies and samples.

The handlers are thin: parse the body (:mod:`loopkin.service.models`), call the service layer in a worker thread
(CPU work never runs on the event loop, so ``/health`` keeps answering), and write the result with orjson (numpy
columns serialised from the arrays, no Python lists). Arms are loaded once per worker process
(:class:`Engine`); Pinocchio runs on one thread inside a request (concurrency comes from requests and workers).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import partial
from typing import Any, TypeVar

import anyio
import numpy as np
import orjson
from fastapi import Depends, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, Response, StreamingResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from loopkin import __version__, api
from loopkin.errors import InvalidInput, LoopkinError, TooManySamples
from loopkin.service import export_route, models

#: The most samples one request may ask for (per arm): 100 s of motion at dt = 1 ms. A request beyond it gets 413.
MAX_SAMPLES = 100_000
#: The most objective calls one /place search may plan (:func:`loopkin.api.place_evaluations`; the default search
#: plans 552 and took 1.7 s on the SCARA over HTTP, 2026-12-21).
MAX_PLACE_EVALUATIONS = 2500
#: The largest request body [bytes]; a request is a few hundred bytes. Larger bodies get 413 without being parsed.
MAX_BODY_BYTES = 64 * 1024
#: Worker threads per process that run the CPU-bound handlers (with the GIL, more would only interleave them).
CPU_THREADS = 2
JSON = "application/json"

T = TypeVar("T")


@dataclass
class Engine:
    """What one worker process holds: the arms on their default bases, loaded once, shared read-only by requests
    (each request makes its own Pinocchio ``Data``), and the limiter of the CPU threads."""

    arms: dict[str, Any] = field(default_factory=dict)
    limiter: anyio.CapacityLimiter | None = None
    records: dict[str, bytes] = field(default_factory=dict)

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
        """Run ``fn`` in a worker thread (at most :data:`CPU_THREADS` at once per process)."""
        if self.limiter is None:
            self.limiter = anyio.CapacityLimiter(CPU_THREADS)
        return await anyio.to_thread.run_sync(partial(fn, *args, **kwargs), limiter=self.limiter)


def dumps(document: Any) -> bytes:
    """JSON bytes of ``document``; numpy arrays and scalars written by orjson directly, non-finite numbers as null."""
    return orjson.dumps(document, option=orjson.OPT_SERIALIZE_NUMPY)


def _contiguous(columns: dict[str, Any]) -> dict[str, Any]:
    return {k: np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v for k, v in columns.items()}


def error_response(status: int, fields: dict[str, Any], headers: dict[str, str] | None = None) -> Response:
    return Response(dumps({"error": fields}), status_code=status, media_type=JSON, headers=headers)


def _loopkin_error(_: Request, error: Exception) -> Response:
    assert isinstance(error, LoopkinError)
    status = 413 if isinstance(error, TooManySamples) else 422
    return error_response(status, api.error_fields(error))


def _parameter(loc: tuple[Any, ...]) -> str:
    parts = [str(p) for p in loc if p != "body"]
    return ".".join(parts) if parts else "body"


def _expected(parameter: str, default: str) -> str:
    """What field ``parameter`` accepts (:data:`models.EXPECTED`, list indices as ``*``: ``limits.joints.2.upper``
    → ``limits.joints.*.upper``), else what its top-level field accepts, else ``default``."""
    parts = ["*" if p.isdigit() else p for p in parameter.split(".") if p]
    return models.EXPECTED.get(".".join(parts)) or models.EXPECTED.get(parts[0] if parts else "", default)


def _validation_error(_: Request, error: Exception) -> Response:
    """Pydantic's first complaint in the library's format: the field, what is wrong, what it accepts."""
    assert isinstance(error, RequestValidationError)
    first = error.errors()[0]
    kind, loc = first.get("type", ""), tuple(first.get("loc", ()))
    if kind == "json_invalid":
        position = loc[1] if len(loc) > 1 else "?"
        problem = f"malformed JSON at byte {position} ({first.get('ctx', {}).get('error', 'decode error')})"
        return error_response(400, {"kind": "MalformedBody", "parameter": "body", "problem": problem,
                                    "expected": "one JSON object (Content-Type: application/json)",
                                    "message": f"body: {problem}"})  # fmt: skip
    parameter = _parameter(loc)
    if kind == "extra_forbidden":
        problem = f"unknown field {parameter!r}"
        expected = _expected(parameter.rpartition(".")[0], "only the fields of the request (see /docs)")
    elif kind == "missing":
        problem, expected = "is missing", _expected(parameter, "a value (see /docs)")
    elif parameter == "body":
        problem, expected = first.get("msg", "invalid body"), "one JSON object with the fields of the request"
    else:
        problem = f"{first.get('msg', 'invalid value')} (got {type(first.get('input')).__name__})"
        expected = _expected(parameter, "see /docs")
    message = f"{parameter}: {problem}; expected {expected}"
    fields = {"kind": "InvalidInput", "parameter": parameter, "problem": problem, "expected": expected,
              "message": message}  # fmt: skip
    return error_response(422, fields)


def _http_error(request: Request, error: Exception) -> Response:
    assert isinstance(error, StarletteHTTPException)
    status = error.status_code
    route = f"{request.method} {request.url.path}"
    problems = {404: f"no route {route}", 405: f"method not allowed: {route}",
                400: "the body could not be parsed (too deeply nested, a number too long, not UTF-8?)"}  # fmt: skip
    problem = problems.get(status, str(error.detail))
    expected = {404: "one of: " + ", ".join(ROUTES), 405: "one of: " + ", ".join(ROUTES)}.get(
        status, "one JSON object with the fields of the request (see /docs)"
    )
    parameter = "body" if status == 400 else None
    fields = {"kind": "HTTPError", "parameter": parameter, "problem": problem, "expected": expected,
              "message": problem}  # fmt: skip
    return error_response(status, fields, headers=getattr(error, "headers", None))


class _Pairs(list[tuple[str, Any]]):
    """A JSON object as the list of its (key, value) pairs, duplicates kept (``json.loads``'s object_pairs_hook)."""


def _first_repeated_key(node: Any, path: tuple[str, ...] = ()) -> str | None:
    """The dotted path of the first key that appears twice in one object of ``node`` (depth first), else None."""
    if isinstance(node, _Pairs):
        seen: set[str] = set()
        for key, value in node:
            if key in seen:
                return ".".join((*path, key))
            seen.add(key)
            if (found := _first_repeated_key(value, (*path, key))) is not None:
                return found
    elif isinstance(node, list):
        for i, value in enumerate(node):
            if (found := _first_repeated_key(value, (*path, str(i)))) is not None:
                return found
    return None


async def unique_keys(request: Request) -> None:
    """Refuse a JSON body in which one object names a key twice (``{"hold": {"j": 1, "j": 2}}``): every JSON parser,
    pydantic's too, silently keeps the last value, where the CLI refuses ``--hold j=1 --hold j=2``. FastAPI has read
    and parsed the body before this runs (a malformed one is already a 400), so this is a second parse of a few
    hundred bytes."""
    body = await request.body()
    if not body:
        return
    try:
        parsed = json.loads(body, object_pairs_hook=_Pairs)
    except (ValueError, RecursionError):
        return  # not JSON this parser takes: FastAPI's own parse and validation answer it
    if (repeated := _first_repeated_key(parsed)) is not None:
        raise InvalidInput(repeated, "is given twice in one JSON object", "each key once (a parser keeps the last)")


class BodyLimit:
    """Pure ASGI middleware: refuse a request body larger than ``max_bytes`` with 413 before anything parses it.

    A declared ``Content-Length`` over the cap is refused at once; a chunked body is counted as it arrives. The 413
    is sent at once; the rest of the body is then read and dropped (for at most ``drain_seconds``) before the
    connection is closed, so that a client still sending reads the 413 instead of a reset connection.
    """

    def __init__(self, app: ASGIApp, max_bytes: int, drain_seconds: float = 2.0) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.drain_seconds = drain_seconds

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = None
        for key, value in scope.get("headers", ()):
            if key == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = None
        if declared is not None and declared > self.max_bytes:
            await self._refuse(receive, send, declared, more=True)
            return
        received = 0
        started = False
        refused = False

        async def counting_receive() -> Message:
            nonlocal received, refused
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes and not started:
                    refused = True
                    await self._refuse(receive, send, received, more=message.get("more_body", False))
                    return {"type": "http.disconnect"}
            return message

        async def tracking_send(message: Message) -> None:
            nonlocal started
            if refused:
                return
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        await self.app(scope, counting_receive, tracking_send)

    async def _refuse(self, receive: Receive, send: Send, size: int, *, more: bool) -> None:
        problem = f"the body has {size} bytes or more"
        fields = {"kind": "TooLarge", "parameter": "body", "problem": problem,
                  "expected": f"at most {self.max_bytes} bytes", "message": f"body: {problem}"}  # fmt: skip
        body = dumps({"error": fields})
        headers = [(b"content-type", JSON.encode()), (b"content-length", str(len(body)).encode()),
                   (b"connection", b"close")]  # fmt: skip
        # The whole answer goes out first (the client has it at once); the response is completed only after the rest
        # of the body was read and dropped, so that a client still sending is not reset before it reads the 413.
        await send({"type": "http.response.start", "status": 413, "headers": headers})
        await send({"type": "http.response.body", "body": body, "more_body": True})
        if more:
            with anyio.move_on_after(self.drain_seconds):
                while True:
                    message = await receive()
                    if message["type"] != "http.request" or not message.get("more_body", False):
                        break
        await send({"type": "http.response.body", "body": b"", "more_body": False})


class HostRequired:
    """Pure ASGI middleware: an HTTP/1.1 request without a ``Host`` header gets 400, as RFC 9112 §3.2 requires of
    a server (uvicorn's h11 parser refused it itself; httptools passes it on)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        headers = scope.get("headers", ())
        if scope["type"] == "http" and scope.get("http_version") == "1.1" and not any(k == b"host" for k, _ in headers):
            problem = "an HTTP/1.1 request without a Host header"
            fields = {"kind": "MalformedRequest", "parameter": "Host", "problem": problem,
                      "expected": "a Host header (RFC 9112 §3.2)", "message": f"Host: {problem}"}  # fmt: skip
            await error_response(400, fields, headers={"connection": "close"})(scope, receive, send)
            return
        await self.app(scope, receive, send)


def _wants_csv(request: Request) -> bool:
    """``Accept`` names text/csv before (or without) JSON."""
    accept = request.headers.get("accept", "")
    kinds = [part.split(";")[0].strip().lower() for part in accept.split(",")]
    return "text/csv" in kinds and ("application/json" not in kinds or kinds.index("text/csv") < kinds.index(JSON))


def _csv(chunks: Iterator[str]) -> StreamingResponse:
    return StreamingResponse((c.encode() for c in chunks), media_type="text/csv; charset=utf-8")


_ERRORS: dict[int | str, dict[str, Any]] = {
    400: {"model": models.ErrorResponse, "description": "the body is not JSON"},
    413: {"model": models.ErrorResponse, "description": f"body > {MAX_BODY_BYTES} bytes, or > {MAX_SAMPLES} samples"},
    422: {"model": models.ErrorResponse, "description": "bad input, or a motion the arm cannot make"},
}
ROUTES = (
    "GET /health",
    "GET /arms",
    "GET /arms/{name}",
    "GET /arms/{name}/limits",
    "POST /plan",
    "POST /solve",
    "POST /fit",
    "POST /compare",
    "POST /place",
    "POST /replay",
    "POST /export",
    "GET /docs",
    "GET /openapi.json",
)


def create_app(engine: Engine | None = None) -> FastAPI:
    """The app. Arms are loaded when it starts (per worker process)."""
    engine = Engine() if engine is None else engine

    from contextlib import asynccontextmanager

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> Any:
        engine.preload()
        yield

    app = FastAPI(
        title="loopkin",
        version=__version__,
        description="Loop-corner trajectory planning (Boryga 2014) mapped to joint space with Pinocchio: the "
        "same engine and rules as the `loopkin` CLI. SI units throughout (m, s, rad, N·m). No authentication: "
        "serve on loopback.",
        lifespan=lifespan,
        dependencies=[Depends(unique_keys)],
    )
    app.state.engine = engine
    app.add_exception_handler(LoopkinError, _loopkin_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    export_route.add_to(app)
    app.add_middleware(BodyLimit, max_bytes=MAX_BODY_BYTES)
    app.add_middleware(HostRequired)  # added last: runs first

    @app.get("/health", response_model=models.Health)
    async def health() -> Response:
        """Liveness: version and the arms this worker has loaded. Never waits for CPU work."""
        doc = {"status": "ok", "version": __version__, "arms_loaded": sorted(engine.arms), "pid": os.getpid()}
        return Response(dumps(doc), media_type=JSON)

    @app.get("/arms", responses={200: {"description": "arm name → joints, limits, branches, tool frame, base"}})
    async def arms() -> Response:
        """What the registry knows about every arm: joints (kind, unit), limits (unknown: null), IK branches,
        tool frame, default base (4×4 world_from_base, row-major [m])."""
        doc = {name: api.arm_record(name, engine.load) for name in api.arm_names()}  # loaded at start: quick
        return Response(dumps(doc), media_type=JSON)

    @app.get("/arms/{name}", responses={200: {"description": "one arm of the registry"}, **_ERRORS})
    async def arm(name: str) -> Response:
        """Any arm of the registry (the paper's three and the example-robot-data arms: GET /arms/ur5). An arm not
        loaded yet is loaded in a worker thread (seconds for the meshes of the example-robot-data arms), once."""
        return Response(await engine.cached(name, api.arm_record), media_type=JSON)

    @app.get("/arms/{name}/limits", response_model=models.LimitsTable, responses=_ERRORS)
    async def limits(name: str) -> Response:
        """The joint-limits table of one arm (``loopkin arms --limits NAME --json``): per joint the position range
        and the velocity, acceleration, jerk and effort bounds (null: none known) with their units, and where each
        quantity comes from (the URDF, the limits file loopkin ships for the arm)."""
        return Response(await engine.cached(name, api.limits_table), media_type=JSON)

    @app.post("/plan", response_model=models.PlanResponse | models.PolylinePlanResponse,
              responses={200: {"content": {"text/csv": {}}}, **_ERRORS})  # fmt: skip
    async def plan(body: models.PlanBody, request: Request) -> Response:
        """The plan of ``loopkin plan --json``; ``samples: true`` adds the samples as columns. With
        ``Accept: text/csv``: the CSV of ``loopkin plan --csv``, streamed."""
        csv = _wants_csv(request)
        if not (csv or body.samples):
            # The summary is a closed form of bounded cost (no sampling: ~0.17 ms of CPU measured on the loaded
            # 2-core machine): cheaper on the event loop than the hop to a worker thread (~0.25 ms more there).
            return Response(dumps(api.plan(body.path_request(), max_samples=MAX_SAMPLES).record()), media_type=JSON)
        result = await engine.run(api.plan, body.path_request(), max_samples=MAX_SAMPLES)
        if csv:
            return _csv(result.csv_chunks())

        def document() -> bytes:
            doc = result.record()
            doc["samples"] = _contiguous(result.columns())
            return dumps(doc)

        return Response(await engine.run(document), media_type=JSON)

    @app.post("/solve", response_model=models.SolveResponse,
              responses={200: {"content": {"text/csv": {}}}, **_ERRORS})  # fmt: skip
    async def solve(body: models.SolveBody, request: Request) -> Response:
        """One arm along the plan: ``loopkin solve --json --arm NAME``; ``samples: true`` adds the joint motion as
        columns. With ``Accept: text/csv``: the CSV of ``loopkin solve --csv``, streamed. A motion the arm cannot
        make (out of reach, singular, over a joint limit) is a 422 naming the quantity, joint, time, value, limit."""
        csv = _wants_csv(request)
        solve_request = body.solve_request()
        if solve_request.arm == api.ALL_ARMS:
            raise _one_arm()

        def work() -> Any:
            result = api.solve(solve_request, max_samples=MAX_SAMPLES, load=engine.load, num_threads=1)
            solution = result.solutions[0]
            if csv:
                return solution
            doc = result.records()[0]
            if body.samples:
                doc["samples"] = _contiguous(api.SolveResult.columns(solution))
            return dumps(doc)

        out = await engine.run(work)
        if csv:
            return _csv(api.SolveResult.csv_chunks(out))
        return Response(out, media_type=JSON)

    @app.post("/fit", response_model=models.FitResponse, responses=_ERRORS)
    async def fit(body: models.FitBody) -> Response:
        """How fast one arm can go along the path: ``loopkin fit --json --arm NAME``. The fastest feasible loop
        speed (closed form in v, refined between samples), the joint and limit that bind it, the utilisation of
        every limit at that speed, the cycle time. A path no speed makes feasible is 200 with ``feasible: false``
        and the reason; a path the arm cannot follow at all (out of reach, singular) is a 422."""
        fit_request = body.solve_request()
        if fit_request.arm == api.ALL_ARMS:
            raise _one_arm()

        def work() -> bytes:
            (result,) = api.fit(fit_request, fit_samples=body.fit_samples, jerk_impulses=body.jerk_impulses,
                                max_samples=MAX_SAMPLES, load=engine.load)  # fmt: skip
            return dumps(result.record())

        return Response(await engine.run(work), media_type=JSON)

    @app.post("/compare", response_model=models.CompareResponse, responses=_ERRORS)
    async def compare(body: models.CompareBody) -> Response:
        """Which corner strategy: ``loopkin compare --json``. Each strategy (the paper's loop, the clothoid loop,
        a blend, a stop) at its own fastest feasible speed and all at ``vmax``, on one arm or the paper's three:
        cycle time, deviation from the corner, tool and joint acceleration and jerk, jumps, torque, energy; with
        ``radii`` or ``radius_sweep``, the loop's fastest speed and cycle time against its radius."""
        request = body.solve_request()

        def work() -> bytes:
            result = api.compare(request, strategies=body.strategies, radii=body.radii, sweep=body.radius_sweep,
                                 fit_samples=body.fit_samples, jerk_impulses=body.jerk_impulses,
                                 max_samples=MAX_SAMPLES, load=engine.load)  # fmt: skip
            return dumps(result.record())

        return Response(await engine.run(work), media_type=JSON)

    @app.post("/place", response_model=models.PlaceResponse, responses=_ERRORS)
    async def place(body: models.PlaceBody) -> Response:
        """Where to put the work: ``loopkin place --json --arm NAME``. The base (x, y, z within ``reach`` of
        ``base`` or the arm's default, yaw within ``yaw_range``) that maximises the fastest feasible speed (or the
        smallest manipulability): a seeded differential evolution, then local searches; the best placements
        re-fitted in full, the default base scored the same way, how many local searches agree. A search may plan
        at most MAX_PLACE_EVALUATIONS fits: (maxiter + 1) × popsize × 4 + 240."""
        request = body.solve_request()
        if request.arm == api.ALL_ARMS:
            raise _one_arm()

        def work() -> bytes:
            (result,) = api.place(request, objective=body.objective, reach=body.reach, yaw_range=body.yaw_range,
                                  seed=body.seed, maxiter=body.maxiter, popsize=body.popsize,
                                  max_evaluations=MAX_PLACE_EVALUATIONS)  # fmt: skip
            return dumps(result.record())

        return Response(await engine.run(work), media_type=JSON)

    @app.post("/replay", response_class=HTMLResponse, responses=_ERRORS)
    async def replay(body: models.ReplayBody) -> Response:
        """The self-contained replay page of ``loopkin replay --html`` (meshcat's viewer inlined; works offline)."""
        page = await engine.run(api.replay_page, body.solve_request(), slowdown=body.slowdown,
                                max_samples=MAX_SAMPLES, load=engine.load, num_threads=1)  # fmt: skip
        return HTMLResponse(page)

    return app


def _one_arm() -> LoopkinError:
    from loopkin.errors import UnknownArm

    return UnknownArm("arm", api.ALL_ARMS, api.arm_names())
