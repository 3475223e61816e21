"""The app's routes, one router per room: the registry (:mod:`.arms`), the motion (:mod:`.motion`: plan, solve,
replay), feasibility (:mod:`.feasibility`: fit, compare, place) and the documentation (:mod:`.docs`). Each room's
routes are added to the app itself (:func:`loopkin.service.app.create_app`), so that ``app.routes`` lists them."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request

from loopkin.service.engine import MAX_BODY_BYTES, MAX_SAMPLES, Engine
from loopkin.service.handlers import unique_keys
from loopkin.service.responses import ErrorResponse

#: What each error status means, for every route's documented answers (the body is always JSON: ErrorResponse).
ERROR_WORDS = {
    400: "a malformed request: the body is not JSON, there is no Host header, or the Host is not one this server "
    "answers to",
    401: "the server was started with a token and the request did not give it (Authorization: Bearer TOKEN)",
    408: "the request did not arrive whole within the server's --request-timeout",
    413: f"the body has more than {MAX_BODY_BYTES} bytes, or the request asks for more than {MAX_SAMPLES} samples",
    422: "bad input, a motion the arm cannot make, or work that needs more CPU time than the server allows "
    "(loopkin serve --cpu-limit)",
}
#: The error statuses of a route without a body or parameters, and of one with them.
PLAIN = (400, 401, 408, 413)
WITH_INPUT = (*PLAIN, 422)


def errors(statuses: tuple[int, ...] = WITH_INPUT) -> dict[int | str, dict[str, Any]]:
    """The ``responses`` of a route for the error ``statuses`` it may answer (JSON ``{"error": {...}}``)."""
    return {status: {"model": ErrorResponse, "description": ERROR_WORDS[status]} for status in statuses}


async def engine(request: Request) -> Engine:
    """The :class:`Engine` of the app answering ``request`` (a dependency of the handlers; async, so that FastAPI
    does not hop to a worker thread to call it: that hop made a /plan 3x slower in-process)."""
    held: Engine = request.app.state.engine
    return held


#: A handler's parameter for the :class:`Engine` (``held: Held``).
Held = Annotated[Engine, Depends(engine)]


def room() -> APIRouter:
    """The router of one room: every body is first checked for a key given twice (:func:`unique_keys`)."""
    return APIRouter(dependencies=[Depends(unique_keys)])
