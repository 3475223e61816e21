"""``loopkin serve``: the HTTP/JSON API over the same engine and rules as the CLI (:mod:`loopkin.api`).

Needs the ``service`` extra (FastAPI, pydantic, uvicorn, orjson); nothing in the core imports this package.
"""
