"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc) of the real ``loopkin serve``, opened in headless Chromium: each
renders every operation of the API's OpenAPI document, logs no console error and no Content-Security-Policy
violation, and every request the page makes goes to the server itself (its assets are served from the pinned
``fastapi-offline-docs`` package: a machine offline gets the whole page; before, Swagger UI came from a CDN and the
page was blank offline, issue 23)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from browser import DevTools, find_chromium
from served import Server, http

pytestmark = [
    pytest.mark.skipif(find_chromium() is None, reason="needs Chromium"),
    pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc"),
]

#: Records CSP violations in the page (Chromium also logs them, as errors the Log domain reports).
_CSP_WATCH = """window.__csp = [];
document.addEventListener("securitypolicyviolation",
  (e) => window.__csp.push(e.violatedDirective + " " + e.blockedURI));
"""


class Watched(DevTools):
    """A Chromium tab that also records every request the page makes and every error the browser logs (failed
    loads, CSP violations), then opens ``url``."""

    def __init__(self, url: str) -> None:
        self.requests: list[str] = []
        self.logged: list[str] = []
        super().__init__("about:blank")
        for domain in ("Network", "Log", "Page"):
            self._call(f"{domain}.enable", session=True)
        self._call("Page.addScriptToEvaluateOnNewDocument", session=True, source=_CSP_WATCH)
        self._call("Page.navigate", session=True, url=url)

    def _note(self, event: dict[str, Any]) -> None:
        super()._note(event)
        params: dict[str, Any] = event.get("params", {})
        if event.get("method") == "Network.requestWillBeSent":
            self.requests.append(str(params["request"]["url"]))
        elif event.get("method") == "Log.entryAdded" and params["entry"].get("level") == "error":
            self.logged.append(f"{params['entry'].get('source')}: {params['entry'].get('text')}")


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server("--workers", "1")
    yield s
    s.stop()


def _spec(port: int) -> dict[str, Any]:
    status, _, body, _ = http(port, "GET", "/openapi.json")
    assert status == 200
    spec: dict[str, Any] = json.loads(body)
    return spec


def _operations(port: int) -> set[tuple[str, str]]:
    """(METHOD, path) of every operation of the server's OpenAPI document."""
    return {(method.upper(), path) for path, item in _spec(port)["paths"].items() for method in item}


def _check_traffic(tab: Watched, port: int) -> None:
    own = f"http://127.0.0.1:{port}/"
    away = [url for url in tab.requests if not url.startswith((own, "data:", "blob:", "about:"))]
    assert not away, f"requests beyond the server: {away}"
    assert any(url.endswith("/openapi.json") for url in tab.requests), tab.requests
    assert not tab.errors and not tab.logged, (tab.errors, tab.logged)
    assert tab.evaluate("window.__csp") == [], tab.evaluate("window.__csp")


def test_swagger_ui_renders_every_operation_offline(server: Server) -> None:
    operations = _operations(server.port)
    assert len(operations) == 11, operations
    with Watched(f"http://127.0.0.1:{server.port}/docs") as tab:
        script = """Array.from(document.querySelectorAll('.opblock')).map((b) => [
            b.querySelector('.opblock-summary-method')?.textContent.trim(),
            b.querySelector('.opblock-summary-path')?.getAttribute('data-path')])"""
        tab.wait_for(f"({script}).length >= {len(operations)}", 90, "Swagger UI's operations")
        shown = {(str(m), str(p)) for m, p in tab.evaluate(script)}  # type: ignore[union-attr]
        assert shown == operations, shown ^ operations
        assert "loopkin" in str(tab.evaluate("document.querySelector('.title')?.textContent"))
        tab.frames()
        _check_traffic(tab, server.port)


def test_redoc_renders_every_operation_offline(server: Server) -> None:
    operations = _operations(server.port)
    ids = {f"operation/{op['operationId']}" for item in _spec(server.port)["paths"].values() for op in item.values()}
    with Watched(f"http://127.0.0.1:{server.port}/redoc") as tab:
        script = """Array.from(new Set(Array.from(document.querySelectorAll('[data-section-id^="operation/"]'))
            .map((e) => e.getAttribute('data-section-id'))))"""
        tab.wait_for(f"({script}).length >= {len(ids)}", 90, "ReDoc's operations")
        shown = set(tab.evaluate(script))  # type: ignore[arg-type]
        assert shown == ids, shown ^ ids
        text = str(tab.evaluate("document.body.innerText"))
        for _, path in operations:
            assert path in text, path
        tab.frames()
        _check_traffic(tab, server.port)
