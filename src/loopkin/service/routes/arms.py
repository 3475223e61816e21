"""``GET /health`` and the registry: ``GET /arms``, ``GET /arms/{name}``, ``GET /arms/{name}/limits``.

Server paths stay on the server: an arm's ``urdf`` is its file name (``scara.urdf``); ``GET /health?verbose``
gives the worker's pid and the paths of the URDFs it loaded.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

from fastapi import Path as PathParameter
from fastapi import Request
from fastapi.responses import Response

from loopkin import __version__, api
from loopkin.service.arm_responses import ArmRecord, LimitsTable
from loopkin.service.engine import JSON, dumps
from loopkin.service.responses import Health
from loopkin.service.routes import PLAIN, Held, errors, room

router = room()

_VERBOSE = [
    {
        "name": "verbose",
        "in": "query",
        "required": False,
        "schema": {"type": "string"},
        "description": "present (any value, or none): add the worker's pid and the server paths of the URDFs "
        "it loaded (no unit)",
    }
]


#: The path parameter of an arm: documented as one of the registry's names (an unknown one is a 422 UnknownArm
#: listing them, in the library's words, not pydantic's).
ArmName = Annotated[
    str,
    PathParameter(
        description="arm name, one of the registry (GET /arms; no unit)",
        json_schema_extra={"enum": list(api.registry_names())},
    ),
]


def public_urdf(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` (an arm record or a solve document) with its ``urdf`` path cut to the file name."""
    return {**record, "urdf": Path(str(record["urdf"])).name} if "urdf" in record else record


@router.get("/health", response_model=Health, responses=errors(PLAIN), openapi_extra={"parameters": _VERBOSE})
async def health(request: Request) -> Response:
    """Liveness: version and the arms this worker has loaded. Never waits for CPU work. With ``?verbose``: the
    worker's pid and the server paths of the URDFs it loaded."""
    held = request.app.state.engine  # not the Held dependency: the cheapest route stays cheap
    doc: dict[str, Any] = {"status": "ok", "version": __version__, "arms_loaded": sorted(held.arms)}
    if "verbose" in request.query_params:
        doc["pid"] = os.getpid()
        doc["urdf"] = {name: str(arm.spec.urdf_path) for name, arm in sorted(held.arms.items())}
    return Response(dumps(doc), media_type=JSON)


@router.get(
    "/arms",
    response_model=dict[str, ArmRecord],
    responses={200: {"description": "arm name → joints, limits, branches, tool frame, base"}, **errors(PLAIN)},
)
async def arms(held: Held) -> Response:
    """What the registry knows about every arm: joints (kind, unit), limits (unknown: null), IK branches,
    tool frame, default base (4×4 world_from_base, row-major [m]); ``urdf``: the file's name."""
    doc = {name: public_urdf(api.arm_record(name, held.load)) for name in api.arm_names()}  # loaded at start: quick
    return Response(dumps(doc), media_type=JSON)


def _public_record(name: str, load: api.ArmLoader) -> dict[str, Any]:
    return public_urdf(api.arm_record(name, load))


@router.get(
    "/arms/{name}", response_model=ArmRecord, responses={200: {"description": "one arm of the registry"}, **errors()}
)
async def arm(name: ArmName, held: Held) -> Response:
    """Any arm of the registry (the paper's three and the example-robot-data arms: GET /arms/ur5). An arm not
    loaded yet is loaded in a worker thread (seconds for the meshes of the example-robot-data arms), once."""
    return Response(await held.cached(name, _public_record), media_type=JSON)


@router.get("/arms/{name}/limits", response_model=LimitsTable, responses=errors())
async def limits(name: ArmName, held: Held) -> Response:
    """The joint-limits table of one arm (``loopkin arms --limits NAME --json``): per joint the position range
    and the velocity, acceleration, jerk and effort bounds (null: none known) with their units, and where each
    quantity comes from (the URDF, the limits file loopkin ships for the arm)."""
    return Response(await held.cached(name, api.limits_table), media_type=JSON)
