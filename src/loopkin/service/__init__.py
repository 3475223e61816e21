"""``loopkin serve``: the HTTP/JSON API over the same engine and rules as the CLI (:mod:`loopkin.api`).

Needs the ``service`` extra (FastAPI, pydantic, uvicorn, orjson, fastapi-offline-docs); nothing in the core imports
this package. Its rooms: :mod:`~loopkin.service.app` (the app and its middleware order), :mod:`.routes` (one router
per room), :mod:`.models` (request bodies), :mod:`.responses` (response documents: what every room shares; each
room's in :mod:`.motion_responses`, :mod:`.feasibility_responses`, :mod:`.arm_responses`), :mod:`.handlers` (errors as
JSON), :mod:`.engine` (the arms a worker holds, the CPU-time cap), :mod:`.security` (Host allow-list, headers,
token), :mod:`.run` / :mod:`.protocol` / :mod:`.workers` (uvicorn: binding, deadlines, worker processes).
"""
