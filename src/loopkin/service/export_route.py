"""``POST /export``: one arm's motion for a controller, by :func:`loopkin.api.export` (the rules of
``loopkin export``): the CSV and the URScript as text, the rosbag2 folder as a zip archive. Added to the app with
``export_route.add_to(app)``."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, Request
from fastapi.responses import Response

from loopkin import api
from loopkin.params.kinds import EpochTime
from loopkin.service import models
from loopkin.service.routes import errors

_CONTENT: dict[int | str, dict[str, Any]] = {
    200: {
        "content": {media: {} for media in api.export_media_types().values()},
        "description": "the file `loopkin export --out` writes (rosbag: its folder as a zip)",
    },
    **errors(),  # 400, 401, 408, 413, 422 as the other routes (422 also: a failed check)
}


def add_to(app: FastAPI) -> None:
    """Serve ``POST /export`` on ``app`` (a route of its own, listed with the app's others)."""
    app.add_api_route("/export", export, methods=["POST"], response_class=Response, responses=_CONTENT)


async def export(body: models.ExportBody, request: Request) -> Response:
    """One arm's motion for a controller, exactly as ``loopkin export --format F --out PATH`` writes it: ``csv``
    (the solve CSV at ``rate`` [Hz]) and ``urscript`` (a servoj program for UR arms) as text, ``rosbag`` (the
    rosbag2 folder, MCAP) as a zip archive of its files. The arm is solved with every cross-check first; a failed
    check is a 422 and nothing is exported. ``speed_law: fastest`` exports the retimed motion
    (:mod:`loopkin.api.export`)."""
    from loopkin.service.engine import MAX_SAMPLES

    engine = request.app.state.engine
    start_ns = None if body.start_time is None else EpochTime().nanoseconds(body.start_time)
    result = await engine.run(
        api.export,
        body.solve_request(),
        body.format,
        rate=body.rate,
        start_time=start_ns,
        lookahead_time=body.lookahead_time,
        gain=body.gain,
        load=engine.load,
        max_samples=MAX_SAMPLES,
    )
    suffix = ".zip" if body.format == "rosbag" else ""
    disposition = f'attachment; filename="{result.path.name}{suffix}"'
    return Response(result.content, media_type=result.media_type, headers={"Content-Disposition": disposition})
