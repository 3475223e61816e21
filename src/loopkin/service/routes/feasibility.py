"""Feasibility: ``POST /fit`` (how fast one arm can go), ``POST /compare`` (which corner strategy), ``POST /place``
(where to put the work)."""

from __future__ import annotations

from fastapi.responses import Response

from loopkin import api
from loopkin.service import models
from loopkin.service.engine import JSON, MAX_PLACE_EVALUATIONS, MAX_SAMPLES, dumps
from loopkin.service.feasibility_responses import CompareResponse, FastestFitResponse, FitResponse, PlaceResponse
from loopkin.service.routes import Held, errors, room
from loopkin.service.routes.motion import one_arm

router = room()


@router.post("/fit", response_model=FitResponse | FastestFitResponse, responses=errors())
async def fit(body: models.FitBody, held: Held) -> Response:
    """How fast one arm can go along the path: ``loopkin fit --json --arm NAME``. The fastest feasible loop
    speed (closed form in v, refined between samples), the joint and limit that bind it, the utilisation of
    every limit at that speed, the cycle time. A path no speed makes feasible is 200 with ``feasible: false``
    and the reason; a path the arm cannot follow at all (out of reach, singular) is a 422."""
    fit_request = body.solve_request()
    if fit_request.arm == api.ALL_ARMS:
        raise one_arm()

    def work() -> bytes:
        (result,) = api.fit(
            fit_request,
            fit_samples=body.fit_samples,
            jerk_impulses=body.jerk_impulses,
            max_samples=MAX_SAMPLES,
            load=held.load,
        )
        return dumps(result.record())

    return Response(await held.run(work), media_type=JSON)


@router.post("/compare", response_model=CompareResponse, responses=errors())
async def compare(body: models.CompareBody, held: Held) -> Response:
    """Which corner strategy: ``loopkin compare --json``. Each strategy (the paper's loop, the clothoid loop,
    a blend, a stop) at its own fastest feasible speed and all at ``vmax``, on one arm or the paper's three:
    cycle time, deviation from the corner, tool and joint acceleration and jerk, jumps, torque, energy; with
    ``radii`` or ``radius_sweep``, the loop's fastest speed and cycle time against its radius. With
    ``speed_law: "fastest"`` (``loopkin compare --speed-law fastest --json``), each strategy on each arm also
    under the time-optimal law (``fastest_law``: its cycle time and where each limit binds, beside the paper's
    law's); under ``corner_speed`` a strategy without a loop corner is skipped with the reason in its entry,
    and a request whose strategies have none is a 422."""
    request = body.solve_request()

    def work() -> bytes:
        result = api.compare(
            request,
            strategies=body.strategies,
            radii=body.radii,
            sweep=body.radius_sweep,
            fit_samples=body.fit_samples,
            jerk_impulses=body.jerk_impulses,
            max_samples=MAX_SAMPLES,
            load=held.load,
        )
        return dumps(result.record())

    return Response(await held.run(work), media_type=JSON)


@router.post("/place", response_model=PlaceResponse, responses=errors())
async def place(body: models.PlaceBody, held: Held) -> Response:
    """Where to put the work: ``loopkin place --json --arm NAME``. The base (x, y, z within ``reach`` of
    ``base`` or the arm's default, yaw within ``yaw_range``) that maximises the fastest feasible speed (or the
    smallest manipulability): a seeded differential evolution, then local searches; the best placements
    re-fitted in full, the default base scored the same way, how many local searches agree. A search may plan
    at most MAX_PLACE_EVALUATIONS fits: (maxiter + 1) × popsize × 4 + 240."""
    request = body.solve_request()
    if request.arm == api.ALL_ARMS:
        raise one_arm()

    def work() -> bytes:
        (result,) = api.place(
            request,
            objective=body.objective,
            reach=body.reach,
            yaw_range=body.yaw_range,
            seed=body.seed,
            maxiter=body.maxiter,
            popsize=body.popsize,
            max_evaluations=MAX_PLACE_EVALUATIONS,
        )
        return dumps(result.record())

    return Response(await held.run(work), media_type=JSON)
