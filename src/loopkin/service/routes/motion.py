"""The motion: ``POST /plan`` (the tool's path and timing), ``POST /solve`` (one arm along it), ``POST /replay``
(the replay page). JSON, or the CLI's CSV with ``Accept: text/csv``."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from fastapi import Request
from fastapi.responses import Response, StreamingResponse

from loopkin import api
from loopkin.errors import LoopkinError, UnknownArm
from loopkin.service import models
from loopkin.service.engine import JSON, MAX_SAMPLES, contiguous, dumps
from loopkin.service.motion_responses import PlanResponse, PolylinePlanResponse, SolveResponse
from loopkin.service.routes import Held, errors, room
from loopkin.service.routes.arms import public_urdf

router = room()

CSV = "text/csv; charset=utf-8"
_TEXT = {"schema": {"type": "string"}}


def wants_csv(request: Request) -> bool:
    """``Accept`` names text/csv before (or without) JSON."""
    accept = request.headers.get("accept", "")
    kinds = [part.split(";")[0].strip().lower() for part in accept.split(",")]
    return "text/csv" in kinds and ("application/json" not in kinds or kinds.index("text/csv") < kinds.index(JSON))


def _csv(chunks: Iterator[str]) -> StreamingResponse:
    return StreamingResponse((c.encode() for c in chunks), media_type=CSV)


def one_arm() -> LoopkinError:
    """The error of ``arm: all`` on a route that solves one arm."""
    return UnknownArm("arm", api.ALL_ARMS, api.arm_names())


@router.post(
    "/plan",
    response_model=PlanResponse | PolylinePlanResponse,
    responses={200: {"content": {"text/csv": _TEXT}}, **errors()},
)
async def plan(body: models.PlanBody, request: Request, held: Held) -> Response:
    """The plan of ``loopkin plan --json``; ``samples: true`` adds the samples as columns. With
    ``Accept: text/csv``: the CSV of ``loopkin plan --csv``, streamed. ``speed_law: fastest`` times the path for
    ``arm`` (``loopkin plan --speed-law fastest --arm NAME``): the samples are the retimed tool motion and the
    document adds ``speed_law`` (its ``duration`` the law's)."""
    csv = wants_csv(request)
    speed = body.speed_request()
    if not (csv or body.samples or body.arm != api.ALL_ARMS or speed.law().per_arm):
        # The summary is a closed form of bounded cost (no sampling: ~0.17 ms of CPU measured on the loaded
        # 2-core machine): cheaper on the event loop than the hop to a worker thread (~0.25 ms more there).
        return Response(dumps(api.plan(body.path_request(), max_samples=MAX_SAMPLES).record()), media_type=JSON)
    result = await held.run(
        api.plan, body.path_request(), max_samples=MAX_SAMPLES, speed=speed, arm=body.arm, load=held.load
    )
    if csv:
        return _csv(result.csv_chunks())
    if not body.samples:  # the fastest law's summary: its record (the law is solved, the samples are not made)
        return Response(dumps(result.record()), media_type=JSON)

    def document() -> bytes:
        doc = result.record()
        doc["samples"] = contiguous(result.columns())
        return dumps(doc)

    return Response(await held.run(document), media_type=JSON)


@router.post("/solve", response_model=SolveResponse, responses={200: {"content": {"text/csv": _TEXT}}, **errors()})
async def solve(body: models.SolveBody, request: Request, held: Held) -> Response:
    """One arm along the plan: ``loopkin solve --json --arm NAME`` (``urdf``: the file's name); ``samples: true``
    adds the joint motion as columns. With ``Accept: text/csv``: the CSV of ``loopkin solve --csv``, streamed. A
    motion the arm cannot make (out of reach, singular, over a joint limit) is a 422 naming the quantity, joint,
    time, value, limit."""
    csv = wants_csv(request)
    solve_request = body.solve_request()
    if solve_request.arm == api.ALL_ARMS:
        raise one_arm()

    def work() -> Any:
        result = api.solve(solve_request, max_samples=MAX_SAMPLES, load=held.load, num_threads=1)
        solution = result.solutions[0]
        if csv:
            return solution
        doc = public_urdf(result.records()[0])
        if body.samples:
            doc["samples"] = contiguous(api.SolveResult.columns(solution))
        return dumps(doc)

    out = await held.run(work)
    if csv:
        return _csv(api.SolveResult.csv_chunks(out))
    return Response(out, media_type=JSON)


_PAGE: dict[int | str, dict[str, Any]] = {200: {"description": "the replay page", "content": {"text/html": _TEXT}}}


@router.post("/replay", response_class=Response, responses={**_PAGE, **errors()})
async def replay(body: models.ReplayBody, held: Held) -> Response:
    """The self-contained replay page of ``loopkin replay --html`` (meshcat's viewer inlined; works offline); with
    ``speed_law: fastest`` each arm's retimed motion, on one clock (the slowest arm's)."""
    page = await held.run(
        api.replay_page,
        body.solve_request(),
        slowdown=body.slowdown,
        max_samples=MAX_SAMPLES,
        load=held.load,
        num_threads=1,
    )
    return Response(page, media_type="text/html")  # text/html; charset=utf-8
