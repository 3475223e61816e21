"""The FastAPI app: the routers of :mod:`loopkin.service.routes` over :mod:`loopkin.api`, errors as
``{"error": {...}}`` (:mod:`loopkin.service.handlers`), and the middleware that guards every request.

The handlers are thin: parse the body (:mod:`loopkin.service.models`), call the service layer in a worker thread
(CPU work never runs on the event loop, so ``/health`` keeps answering; each request's CPU time is capped:
:class:`~loopkin.service.engine.Engine`), and write the result with orjson. Arms are loaded once per worker
process; Pinocchio runs on one thread inside a request (concurrency comes from requests and workers).

Middleware, outermost first: :class:`~loopkin.service.security.Guard` (nosniff, DENY, a CSP on every answer; 400
without a Host header or with one not allowed: DNS rebinding; 401 without the token, if the server has one), then
:class:`BodyLimit`.
"""

from __future__ import annotations

from contextlib import asynccontextmanager
from typing import Any

import anyio
from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from loopkin import __version__
from loopkin.errors import LoopkinError
from loopkin.service import export_route, handlers, security
from loopkin.service.engine import (  # noqa: F401  (the names this module has always offered)
    CPU_THREADS,
    JSON,
    MAX_BODY_BYTES,
    MAX_PLACE_EVALUATIONS,
    MAX_SAMPLES,
    CpuTimeExceeded,
    Engine,
    dumps,
)
from loopkin.service.handlers import route_names
from loopkin.service.routes import arms, docs, feasibility, motion

DESCRIPTION = (
    "Loop-corner trajectory planning (Boryga 2014) mapped to joint space with Pinocchio: the same engine and rules "
    "as the `loopkin` CLI. SI units throughout (m, s, rad, N·m). A server on loopback needs no token; one that "
    "listens elsewhere needs `Authorization: Bearer TOKEN` on every operation (`loopkin serve --token-file`). "
    'Every error is JSON: `{"error": {kind, parameter, problem, expected, message}}`.'
)


def create_app(engine: Engine | None = None, settings: security.Settings | None = None) -> FastAPI:
    """The app. Arms are loaded when it starts (per worker process).

    Parameters
    ----------
    engine : Engine, optional
        What the worker holds (default: a new one, the paper's arms loaded at start).
    settings : loopkin.service.security.Settings, optional
        The Host names answered, the token, the CPU-time cap (default: what ``loopkin serve`` handed this worker
        in the environment, else the loopback names on any port, no token, 30 s of CPU per request).

    Returns
    -------
    fastapi.FastAPI
        The ASGI app (run it with uvicorn, or ``loopkin serve``).

    Examples
    --------
    >>> from fastapi.testclient import TestClient
    >>> with TestClient(create_app(), base_url="http://127.0.0.1") as client:  # doctest: +SKIP
    ...     client.post("/plan", json={}).json()["timing"]["t_e"]
    0.8136...
    """
    engine = Engine() if engine is None else engine
    settings = security.Settings.from_environment() if settings is None else settings
    engine.cpu_seconds = settings.cpu_seconds

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> Any:
        engine.preload()
        yield

    app = FastAPI(
        title="loopkin",
        version=__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        openapi_url=None,
        redirect_slashes=False,
    )
    app.state.engine = engine
    app.state.settings = settings
    if settings.token is not None:
        _document_token(app)
    app.add_exception_handler(LoopkinError, handlers.loopkin_error)
    app.add_exception_handler(RequestValidationError, handlers.validation_error)
    app.add_exception_handler(StarletteHTTPException, handlers.http_error)
    for room in (arms, motion, feasibility):  # added as they are (include_router would nest them out of app.routes)
        app.router.routes.extend(room.router.routes)
    export_route.add_to(app)
    app.add_route("/docs", docs.swagger_page, methods=["GET"], include_in_schema=False)
    app.add_route("/redoc", docs.redoc_page, methods=["GET"], include_in_schema=False)
    app.add_route(docs.ASSETS + "/{name}", docs.asset, methods=["GET"], include_in_schema=False)
    app.add_route("/openapi.json", docs.openapi, methods=["GET"], include_in_schema=False)
    # Added innermost first: each add_middleware wraps the app built so far.
    app.add_middleware(BodyLimit, max_bytes=MAX_BODY_BYTES)
    app.add_middleware(security.Guard, settings=settings)  # added last: runs first, so every answer gets its headers
    return app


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
        fields = {
            "kind": "TooLarge",
            "parameter": "body",
            "problem": problem,
            "expected": f"at most {self.max_bytes} bytes",
            "message": f"body: {problem}",
        }
        body = dumps({"error": fields})
        headers = [
            (b"content-type", JSON.encode()),
            (b"content-length", str(len(body)).encode()),
            (b"connection", b"close"),
        ]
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


def _document_token(app: FastAPI) -> None:
    """The OpenAPI document of a server with a token: a bearer scheme every operation requires (Swagger UI then
    offers "Authorize"; GET /health answers without it, as :class:`~loopkin.service.security.Guard` lets it)."""
    made = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            doc = made()
            doc.setdefault("components", {})["securitySchemes"] = {
                "bearer": {"type": "http", "scheme": "bearer", "description": "the server's token (no unit)"}
            }
            for path, item in doc["paths"].items():
                for operation in item.values():
                    if path != "/health":
                        operation["security"] = [{"bearer": []}]
            app.openapi_schema = doc
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


#: Every route the app serves, ``"METHOD /path"`` (read from the app: :func:`loopkin.service.routes.route_names`).
ROUTES = route_names(create_app(settings=security.local_settings()))
