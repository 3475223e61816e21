"""The service is safe to expose (issue 25), tested against the real ``loopkin serve`` as a subprocess on 127.0.0.1:
a Host allow-list (DNS rebinding), no header reflected into a redirect, nosniff / DENY / a Content-Security-Policy
on every answer (errors, 404, 408, 413 and the documentation included), no server path or pid unless asked for, a
bearer token when one is set (401 with ``WWW-Authenticate: Bearer``), and a CPU-time cap on one request that leaves
the worker serving."""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import loopkin
from cli_run import spawn
from served import Server, http, raw

pytestmark = pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")

TOKEN = "test-token-0123456789abcdef"  # 26 characters (at least 16 are required)
REQUEST_TIMEOUT = 1.0  # [s] --request-timeout of the module's server, so that a 408 comes quickly
CPU_LIMIT = 2.0  # [s] --cpu-limit of the module's server (the first replay imports its modules: ~0.7 s)


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server(
        "--workers",
        "1",
        "--request-timeout",
        str(REQUEST_TIMEOUT),
        "--cpu-limit",
        str(CPU_LIMIT),
        "--allow-host",
        "proxy.example",
        env={"LOOPKIN_TOKEN": ""},
    )
    yield s
    s.stop()


@pytest.fixture(scope="module")
def guarded() -> Iterator[Server]:
    """A loopback server with a token (optional on loopback, required elsewhere), given in the environment."""
    s = Server("--workers", "1", env={"LOOPKIN_TOKEN": TOKEN}, headers=f"Authorization: Bearer {TOKEN}\r\n")
    yield s
    s.stop()


def _get(port: int, path: str, host: str | None = None, extra: str = "") -> tuple[int, dict[str, str], bytes]:
    """GET ``path`` with the ``Host`` header ``host`` (default: 127.0.0.1:port)."""
    host = f"127.0.0.1:{port}" if host is None else host
    request = f"GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n{extra}\r\n".encode()
    status, headers, body, _ = raw(port, request)
    return status, headers, body


def _error(body: bytes) -> dict[str, Any]:
    fields: dict[str, Any] = json.loads(body)["error"]
    assert "\n" not in fields["message"], fields
    return fields


# ----------------------------------------------------------------------------------------------------------------
# Host allow-list and redirects


def test_a_foreign_host_is_400_and_the_loopback_names_are_served(server: Server) -> None:
    port = server.port
    for host in (
        "evil.example",
        f"evil.example:{port}",
        "127.0.0.1:1",
        f"127.0.0.2:{port}",
        f"localhost.:{port}",
        f"proxy.example.evil:{port}",
        f"[::2]:{port}",
    ):
        status, headers, body = _get(port, "/health", host)
        error = _error(body)
        assert status == 400 and headers["content-type"] == "application/json", (host, status, body)
        assert error["kind"] == "HostNotAllowed" and error["parameter"] == "Host", error
        assert f"127.0.0.1:{port}" in error["expected"] and "evil" not in body.decode(), error
    for host in (
        f"127.0.0.1:{port}",
        f"localhost:{port}",
        f"LOCALHOST:{port}",
        f"[::1]:{port}",
        "proxy.example",
        f"proxy.example:{port}",
    ):
        status, _, body = _get(port, "/health", host)
        assert status == 200 and json.loads(body)["status"] == "ok", (host, body)
    # a POST with a foreign Host is refused before its body is read or parsed
    request = (
        f"POST /solve HTTP/1.1\r\nHost: evil.example:{port}\r\nContent-Type: application/json\r\n"
        'Content-Length: 14\r\nConnection: close\r\n\r\n{"arm": "ur5"}'
    ).encode()
    status, _, body, elapsed = raw(port, request)
    assert status == 400 and _error(body)["kind"] == "HostNotAllowed" and elapsed < 1.0, (body, elapsed)


def test_a_server_without_a_token_documents_none(server: Server) -> None:
    spec = json.loads(http(server.port, "GET", "/openapi.json")[2])
    assert "securitySchemes" not in spec["components"]
    assert all("security" not in op for item in spec["paths"].values() for op in item.values())


def test_no_header_is_reflected_into_a_redirect(server: Server) -> None:
    """The trailing-slash redirect reflected Host into ``Location``; there is no redirect now: /plan/ is a 404."""
    for method, path in (("GET", "/health/"), ("POST", "/plan/"), ("GET", "/arms/"), ("GET", "/docs/")):
        status, headers, body, _ = http(
            server.port, method, path, b"{}" if method == "POST" else None, extra="X-Forwarded-Host: evil.example\r\n"
        )
        assert status == 404 and "location" not in headers, (path, status, headers)
        assert "evil" not in body.decode() and _error(body)["kind"] == "HTTPError"


# ----------------------------------------------------------------------------------------------------------------
# Headers on every answer


def _answers(server: Server) -> Iterator[tuple[str, int, dict[str, str]]]:
    """(what, status, headers) of one answer of each kind the server gives."""
    port = server.port
    for what, method, path, body in [
        ("health", "GET", "/health", None),
        ("plan", "POST", "/plan", b"{}"),
        ("422", "POST", "/plan", b'{"vmax": -1}'),
        ("400 JSON", "POST", "/plan", b"{"),
        ("404", "GET", "/nope", None),
        ("405", "DELETE", "/plan", None),
        ("docs", "GET", "/docs", None),
        ("redoc", "GET", "/redoc", None),
        ("asset", "GET", "/docs/assets/swagger-ui-bundle.js", None),
        ("openapi", "GET", "/openapi.json", None),
        ("replay", "POST", "/replay", b'{"arm": "cartesian", "dt": 0.01}'),
    ]:
        status, headers, _, _ = http(port, method, path, body)
        yield what, status, headers
    status, headers, _, _ = http(port, "POST", "/plan", b'{"dt": 0.01}', extra="Accept: text/csv\r\n")
    yield "csv", status, headers
    yield ("400 host", *_get(port, "/health", "evil.example")[:2])
    status, headers, body, _ = raw(port, b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\r\n\r\n")  # TLS on plain HTTP
    assert _error(body)["kind"] == "MalformedRequest" and headers["content-type"] == "application/json", body
    yield "400 unparsable", status, headers
    head = (
        f"POST /plan HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {1 << 20}\r\n\r\n"
    ).encode()
    status, headers, _, _ = raw(port, head)
    yield "413", status, headers
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:  # headers that never end: 408
        sock.sendall(f"GET /health HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n".encode())
        got = b""
        while chunk := sock.recv(65536):
            got += chunk
    head_part = got.partition(b"\r\n\r\n")[0].decode("latin-1").split("\r\n")
    yield (
        "408",
        int(head_part[0].split()[1]),
        {k.lower(): v.strip() for k, v in (h.split(":", 1) for h in head_part[1:])},
    )


def test_every_answer_has_nosniff_deny_and_a_csp(server: Server) -> None:
    seen = {}
    for what, status, headers in _answers(server):
        seen[what] = status
        assert headers.get("x-content-type-options") == "nosniff", (what, headers)
        assert headers.get("x-frame-options") == "DENY", (what, headers)
        policy = headers.get("content-security-policy", "")
        assert "frame-ancestors 'none'" in policy and "base-uri 'none'" in policy, (what, policy)
        directives = {d.strip().partition(" ")[0]: d.strip().partition(" ")[2] for d in policy.split(";")}
        if what in ("docs", "redoc", "asset"):  # the documentation: its own scripts only, nothing from elsewhere
            assert directives["default-src"] == "'self'" and directives["script-src"] == "'self'", policy
            assert "http" not in policy, policy
        elif what == "replay":  # the inlined viewer runs; nothing is fetched from any server
            assert directives["default-src"] == "'none'" and "'self'" not in policy and "http" not in policy
        else:  # JSON and CSV: nothing loads
            assert directives["default-src"] == "'none'" and "script-src" not in directives, (what, policy)
    assert seen == {
        "health": 200,
        "plan": 200,
        "422": 422,
        "400 JSON": 400,
        "404": 404,
        "405": 405,
        "docs": 200,
        "redoc": 200,
        "asset": 200,
        "openapi": 200,
        "replay": 200,
        "csv": 200,
        "400 host": 400,
        "400 unparsable": 400,
        "413": 413,
        "408": 408,
    }, seen


# ----------------------------------------------------------------------------------------------------------------
# No server path, no pid, unless asked for


def test_no_server_path_or_pid_unless_asked_for(server: Server) -> None:
    port = server.port
    secrets = [str(Path(loopkin.__file__).resolve().parents[2]), sys.prefix, str(Path.home()), os.getcwd()]
    for method, path, body in [
        ("GET", "/health", None),
        ("GET", "/arms", None),
        ("GET", "/arms/ur5", None),
        ("GET", "/arms/scara/limits", None),
        ("POST", "/solve", b'{"arm": "scara"}'),
        ("GET", "/openapi.json", None),
        ("POST", "/solve", b'{"arm": "puma"}'),
    ]:
        status, _, answer, _ = http(port, method, path, body, timeout=120)
        text = answer.decode()
        assert status in (200, 422), (path, status, text[:200])
        leaked = [s for s in secrets if s and s != "/" and s in text]
        assert not leaked, f"{method} {path} names {leaked}"
        assert path == "/openapi.json" or '"pid"' not in text, (path, text[:200])  # the schema names the field
    arms = json.loads(http(port, "GET", "/arms")[2])
    assert {name: doc["urdf"] for name, doc in arms.items()} == {
        "anthropomorphic": "anthropomorphic.urdf",
        "scara": "scara.urdf",
        "cartesian": "cartesian.urdf",
    }
    assert json.loads(http(port, "GET", "/arms/ur5")[2])["urdf"] == "ur5_robot.urdf"
    status, _, answer, _ = http(port, "GET", "/health?verbose")
    doc = json.loads(answer)
    assert status == 200 and doc["pid"] == server.proc.pid  # one worker: uvicorn serves in the process itself
    assert set(arms) | {"ur5"} <= set(doc["urdf"]), doc  # the arms loaded: the paper's three and the UR5 asked for
    for name, path in doc["urdf"].items():
        assert Path(path).is_absolute() and Path(path).is_file(), (name, path)
    assert {name: Path(doc["urdf"][name]).name for name in arms} == {name: arms[name]["urdf"] for name in arms}


# ----------------------------------------------------------------------------------------------------------------
# The bearer token


def test_a_token_is_required_where_set_and_compared_exactly(guarded: Server) -> None:
    port = guarded.port
    good = f"Authorization: Bearer {TOKEN}\r\n"
    for extra, why in [
        ("", "no token"),
        (f"Authorization: Bearer {TOKEN[:-1]}\r\n", "a wrong token"),
        (f"Authorization: Bearer {TOKEN}x\r\n", "a wrong token"),
        (f"Authorization: bearer {TOKEN}\r\n", "a wrong token"),
        (f"Authorization: {TOKEN}\r\n", "a wrong token"),
        (f"Authorization: Basic {TOKEN}\r\n", "a wrong token"),
    ]:
        for method, path, body in [
            ("POST", "/plan", b"{}"),
            ("GET", "/arms", None),
            ("GET", "/health?verbose", None),
            ("GET", "/nope", None),
        ]:
            status, headers, answer, _ = http(port, method, path, body, extra=extra)
            error = _error(answer)
            assert status == 401 and headers.get("www-authenticate", "").startswith("Bearer"), (path, extra, status)
            assert error["kind"] == "Unauthorized" and error["problem"] == why and TOKEN not in answer.decode()
            assert headers.get("x-content-type-options") == "nosniff"
    status, _, answer, _ = http(port, "POST", "/plan", b"{}", extra=good)
    assert status == 200 and json.loads(answer)["timing"]["t_e"] == pytest.approx(0.813681, abs=1e-6)
    assert http(port, "GET", "/health?verbose", extra=good)[0] == 200
    # open without the token: liveness, and the documentation (trying an operation there needs the token)
    for path in ("/health", "/docs", "/redoc", "/openapi.json", "/docs/assets/swagger-init.js"):
        assert http(port, "GET", path)[0] == 200, path
    # the OpenAPI document says so (Swagger UI's "Authorize"); the loopback server without a token says nothing
    spec = json.loads(http(port, "GET", "/openapi.json")[2])
    assert spec["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"
    required = {path: op.get("security") for path, item in spec["paths"].items() for op in item.values()}
    assert required.pop("/health") is None and all(s == [{"bearer": []}] for s in required.values()), required
    # the Host check comes first: a foreign Host is 400 even with the right token
    assert _get(port, "/health", "evil.example", good)[0] == 400


def test_bad_token_settings_are_one_line_and_status_2(tmp_path: Path) -> None:
    short = tmp_path / "short"
    short.write_text("abc\n")
    env = {k: v for k, v in os.environ.items() if k != "LOOPKIN_TOKEN"}
    cases = [
        (["--token-file", str(tmp_path / "missing")], env, "--token-file: cannot read"),
        (["--token-file", str(short)], env, "--token-file: a token of 3 characters"),
        ([], {**env, "LOOPKIN_TOKEN": "short"}, "LOOPKIN_TOKEN: a token of 5 characters"),
        (["--cpu-limit", "0"], env, "--cpu-limit: 0 s"),
        (["--cpu-limit", "nan"], env, "--cpu-limit"),
        (["--allow-host", "a b"], env, "--allow-host"),
    ]
    for argv, variables, words in cases:
        proc = spawn("serve", "--port", "0", *argv, script=True, timeout=60, env=variables)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and words in proc.stderr, (argv, proc.stderr)


# ----------------------------------------------------------------------------------------------------------------
# The CPU-time cap of one request


def test_a_request_over_the_cpu_cap_is_refused_and_the_worker_serves_on(server: Server) -> None:
    """A solve with its checks at dt = 10 µs (~81 400 samples) and a 2 260-fit place search need ~4.9 s of CPU
    each (measured in-process): each is refused with 422 once it has used the cap (2 s; the answer comes within the
    cap plus polling and scheduling: at most 30 s here on a loaded machine), by the same worker, which then answers
    the next requests."""
    port = server.port
    pid = json.loads(http(port, "GET", "/health?verbose")[2])["pid"]
    body = json.dumps({"arm": "anthropomorphic", "dt": 1e-5, "validate": True}).encode()
    start = time.perf_counter()
    status, headers, answer, elapsed = http(port, "POST", "/solve", body, timeout=120)
    error = _error(answer)
    assert status == 422 and headers["content-type"] == "application/json", (status, answer[:300])
    assert error["kind"] == "CpuTimeExceeded" and error["parameter"] == "body", error
    assert f"more than {CPU_LIMIT:g} s of CPU time" in error["problem"] and "cpu_limit" in error["expected"]
    assert elapsed < 30.0, elapsed
    used = float(error["problem"].split("stopped after ")[1].split(" s")[0])
    assert CPU_LIMIT <= used <= CPU_LIMIT + 1.0, used  # stopped at its next Python step after the cap
    # the same worker answers at once, and a solve under the cap is served whole
    status, _, answer, _ = http(port, "GET", "/health?verbose")
    assert status == 200 and json.loads(answer)["pid"] == pid
    status, _, answer, _ = http(port, "POST", "/solve", json.dumps({"arm": "scara", "dt": 0.004}).encode(), timeout=120)
    assert status == 200 and json.loads(answer)["passed"] is True, answer[:300]
    # the place search (SciPy's differential evolution in Python steps) is stopped the same way
    status, _, answer, _ = http(
        port, "POST", "/place", json.dumps({"arm": "scara", "maxiter": 100, "popsize": 5}).encode(), timeout=120
    )
    assert status == 422 and _error(answer)["kind"] == "CpuTimeExceeded", answer[:300]
    assert http(port, "POST", "/plan", b"{}")[0] == 200
    assert time.perf_counter() - start < 120.0


def test_a_stop_never_lands_inside_an_import() -> None:
    """At a 0.3 s cap the first /place searches were stopped while SciPy imported ``scipy.stats``: the half-made
    module stayed in ``sys.modules`` and every later /place was a 500 (``NameError`` in ``scipy.ndimage``; seen as
    422 422 500 500 …). The stop now waits for an import to finish: every answer is the documented 422."""
    s = Server("--workers", "1", "--cpu-limit", "0.3", env={"LOOPKIN_TOKEN": ""})
    try:
        statuses = []
        for _ in range(8):
            status, _, answer, _ = http(s.port, "POST", "/place", b'{"arm": "anthropomorphic"}', timeout=120)
            statuses.append(status)
            assert status != 422 or _error(answer)["kind"] == "CpuTimeExceeded", answer[:300]
        assert statuses == [422] * 8, statuses
        assert http(s.port, "POST", "/solve", b'{"arm": "scara", "dt": 0.01}', timeout=120)[0] == 200
        assert "Traceback" not in "".join(s.output), "".join(s.output)[-3000:]
    finally:
        s.stop()
