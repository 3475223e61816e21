"""The app's exception handlers: every error as ``{"error": {kind, parameter, problem, expected, message}}`` in the
CLI's words (a library error 422, or 413 for too many samples; pydantic's first complaint 422, a malformed body
400; an unknown route 404 and a wrong method 405 naming the routes served); and :func:`unique_keys`, which refuses
a JSON object that names a key twice."""

from __future__ import annotations

import json
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import Response
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Route

from loopkin import api
from loopkin.errors import InvalidInput, LoopkinError, TooManySamples
from loopkin.service import models
from loopkin.service.engine import JSON, dumps


def error_response(status: int, fields: dict[str, Any], headers: dict[str, str] | None = None) -> Response:
    return Response(dumps({"error": fields}), status_code=status, media_type=JSON, headers=headers)


def loopkin_error(_: Request, error: Exception) -> Response:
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


def validation_error(_: Request, error: Exception) -> Response:
    """Pydantic's first complaint in the library's format: the field, what is wrong, what it accepts."""
    assert isinstance(error, RequestValidationError)
    first = error.errors()[0]
    kind, loc = first.get("type", ""), tuple(first.get("loc", ()))
    if kind == "json_invalid":
        position = loc[1] if len(loc) > 1 else "?"
        problem = f"malformed JSON at byte {position} ({first.get('ctx', {}).get('error', 'decode error')})"
        return error_response(
            400,
            {
                "kind": "MalformedBody",
                "parameter": "body",
                "problem": problem,
                "expected": "one JSON object (Content-Type: application/json)",
                "message": f"body: {problem}",
            },
        )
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
    fields = {
        "kind": "InvalidInput",
        "parameter": parameter,
        "problem": problem,
        "expected": expected,
        "message": message,
    }
    return error_response(422, fields)


def http_error(request: Request, error: Exception) -> Response:
    assert isinstance(error, StarletteHTTPException)
    status = error.status_code
    route = f"{request.method} {request.url.path}"
    problems = {
        404: f"no route {route}",
        405: f"method not allowed: {route}",
        400: "the body could not be parsed (too deeply nested, a number too long, not UTF-8?)",
    }
    problem = problems.get(status, str(error.detail))
    routes = ", ".join(route_names(request.app))
    expected = {404: "one of: " + routes, 405: "one of: " + routes}.get(
        status, "one JSON object with the fields of the request (see /docs)"
    )
    parameter = "body" if status == 400 else None
    fields = {"kind": "HTTPError", "parameter": parameter, "problem": problem, "expected": expected, "message": problem}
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


def route_names(app: FastAPI) -> tuple[str, ...]:
    """``"METHOD /path"`` of every route ``app`` serves, in the order they were added (HEAD left out)."""
    names = []
    for route in app.routes:
        if isinstance(route, Route) and route.methods:
            names += [f"{m} {route.path}" for m in sorted(route.methods) if m != "HEAD"]
    return tuple(dict.fromkeys(names))
