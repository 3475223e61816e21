"""The documentation: ``/docs`` (Swagger UI), ``/redoc`` (ReDoc) and ``/openapi.json``, served with everything they
load from this server (a machine offline gets them whole; a page of this server never asks another one).

The assets come from the pinned ``fastapi-offline-docs`` package (Swagger UI 5, which reads OpenAPI 3.1, and
ReDoc's standalone bundle); the pages and the script that starts Swagger UI are loopkin's, with no inline script,
so that the pages run under the Content-Security-Policy of :mod:`loopkin.service.security` (``'self'``).
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response

ASSETS = "/docs/assets"
#: Swagger UI's start: the API description of this server, no external validator badge, no try-out requests to
#: other servers (the OpenAPI document names none).
SWAGGER_INIT = """window.ui = SwaggerUIBundle({
  url: "/openapi.json",
  dom_id: "#swagger-ui",
  layout: "BaseLayout",
  deepLinking: true,
  showExtensions: true,
  validatorUrl: null,
  presets: [SwaggerUIBundle.presets.apis, SwaggerUIBundle.SwaggerUIStandalonePreset],
});
"""
#: No favicon request (the browser would ask /favicon.ico: a 404 in the console).
_HEAD = (
    '<meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">'
    '<link rel="icon" href="data:,">'
)
SWAGGER_PAGE = f"""<!DOCTYPE html>
<html lang="en"><head>{_HEAD}<title>loopkin - Swagger UI</title>
<link rel="stylesheet" href="{ASSETS}/swagger-ui.css"></head>
<body><div id="swagger-ui"></div>
<script src="{ASSETS}/swagger-ui-bundle.js"></script>
<script src="{ASSETS}/swagger-init.js"></script>
</body></html>
"""
REDOC_PAGE = f"""<!DOCTYPE html>
<html lang="en"><head>{_HEAD}<title>loopkin - ReDoc</title></head>
<body><redoc spec-url="/openapi.json"></redoc>
<script src="{ASSETS}/redoc.standalone.js"></script>
</body></html>
"""
_PACKAGED = ("swagger-ui-bundle.js", "swagger-ui.css", "redoc.standalone.js")
#: The one outside address in the packaged bundles: ReDoc's sidebar logo (its ``<img>`` hides itself when the image
#: does not load). Served as an empty data URL, so that the page asks no other server.
_REDOC_LOGO = b"https://cdn.redoc.ly/redoc/logo-mini.svg"
_TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8"}


def asset_folder() -> Path:
    """The folder of the packaged assets (``fastapi_offline_docs/static``)."""
    return Path(str(resources.files("fastapi_offline_docs") / "static"))


async def swagger_page(_: Request) -> Response:
    return Response(SWAGGER_PAGE, media_type="text/html")


async def redoc_page(_: Request) -> Response:
    return Response(REDOC_PAGE, media_type="text/html")


async def asset(request: Request) -> Response:
    """One of the page's assets, by name (only these: no path reaches the file system)."""
    name = str(request.path_params["name"])
    cache = {"cache-control": "public, max-age=86400"}
    if name == "swagger-init.js":
        return Response(SWAGGER_INIT, media_type=_TYPES[".js"], headers=cache)
    if name not in _PACKAGED:
        raise HTTPException(404)
    path = asset_folder() / name
    if name == "redoc.standalone.js":
        return Response(_redoc_bundle(), media_type=_TYPES[".js"], headers=cache)
    return FileResponse(path, media_type=_TYPES[path.suffix], headers=cache)


@functools.cache
def _redoc_bundle() -> bytes:
    """ReDoc's standalone bundle without its outside address (:data:`_REDOC_LOGO`), read once."""
    bundle = (asset_folder() / "redoc.standalone.js").read_bytes()
    assert bundle.count(_REDOC_LOGO) == 1, "the pinned ReDoc bundle changed: check its outside addresses"
    return bundle.replace(_REDOC_LOGO, b"data:,")


async def openapi(request: Request) -> Response:
    """The OpenAPI document of the app (made once, by FastAPI, from the routes and models), written as FastAPI's
    own ``/openapi.json`` writes it."""
    return JSONResponse(request.app.openapi())
