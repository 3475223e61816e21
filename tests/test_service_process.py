"""The real ``loopkin serve`` as a subprocess on a free loopback port: it listens on 127.0.0.1 only, answers the
paper's example over HTTP, refuses a battery of bad requests with 4xx (never 5xx) within a second while staying up,
and stops on SIGINT or SIGTERM leaving no process and no listener behind."""

from __future__ import annotations

import json
import math
import os
import shlex
import signal
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from cli_run import spawn
from loopkin import api
from processes import children, gone, listening, port_free, sockets  # beside the tests (pytest puts tests/ on sys.path)
from served import Server, http, raw, read_response

pytestmark = pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc for the sockets")


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server("--workers", "2")
    yield s
    s.stop()


def workers(pid: int) -> list[int]:
    """The uvicorn worker processes among ``pid``'s children (not multiprocessing's resource tracker)."""
    return [c for c in children(pid) if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


def _non_loopback_address() -> str | None:
    """An address of this machine other than loopback, if it has one (the route to a public address)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))  # TEST-NET-1: nothing is sent for UDP connect
            address = str(probe.getsockname()[0])
        except OSError:
            return None
    return None if address.startswith("127.") or address == "0.0.0.0" else address


def test_listens_on_loopback_only_and_answers_the_paper_example(server: Server) -> None:
    assert len(workers(server.proc.pid)) == 2
    pids = [server.proc.pid, *children(server.proc.pid)]
    sockets = {s for pid in pids for s in listening(pid)}
    assert sockets == {("127.0.0.1", server.port)}, f"listens beyond loopback: {sockets}"
    other = _non_loopback_address()
    if other is not None:
        with pytest.raises(OSError):
            socket.create_connection((other, server.port), timeout=2).close()
    status, _, body, _ = http(server.port, "POST", "/plan", b"{}")
    assert status == 200 and json.loads(body)["timing"]["t_e"] == pytest.approx(0.813681, abs=1e-6)
    status, _, body, _ = http(server.port, "POST", "/solve", json.dumps({"arm": "scara"}).encode())
    assert status == 200 and json.loads(body)["passed"] is True
    status, headers, body, _ = http(server.port, "POST", "/replay", json.dumps({"arm": "cartesian"}).encode())
    assert status == 200 and headers["content-type"].startswith("text/html") and b"<html" in body[:200]
    status, headers, body, _ = http(server.port, "POST", "/plan", b'{"dt": 0.01}', extra="Accept: text/csv\r\n")
    assert status == 200 and body.startswith(b"t,segment,x,y,z") and body.count(b"\n") == 1 + 83  # header + samples


def _readme_requests() -> list[tuple[str, str, list[str], bytes | None, int]]:
    """The curl commands of the docs' service example (docs/howto/service.md, moved from the README): method, path,
    headers, body, and the status the page says (``# 422`` in the line's comment; else 200). Continuation lines are
    joined; ``> FILE`` ends a command."""
    text = (Path(__file__).parents[1] / "docs" / "howto" / "service.md").read_text()
    block = text.split("```sh\nloopkin serve --port 8000")[1].split("```")[0].replace("\\\n", " ")
    requests = []
    for line in block.splitlines():
        if not line.startswith("curl "):
            continue
        words = shlex.split(line, comments=True)
        words = words[: words.index(">")] if ">" in words else words
        method, headers, body, url = "GET", [], None, None
        k = 1
        while k < len(words):
            flag = words[k]
            if flag in ("-X", "-H", "-d"):
                value = words[k + 1]
                if flag == "-X":
                    method = value
                elif flag == "-H":
                    headers.append(value)
                else:
                    body = value.encode()
                k += 2
            elif flag == "-s":
                k += 1
            else:
                assert url is None and flag.startswith("localhost:8000/"), f"unexpected curl argument {flag!r}"
                url, k = flag, k + 1
        assert url is not None, line
        requests.append((method, url.removeprefix("localhost:8000"), headers, body, 422 if "# 422" in line else 200))
    return requests


def test_the_readme_service_example_runs_as_written(server: Server) -> None:
    """Every curl command of the README's example, sent to the real server: the status the README gives (200, or
    the 422 it says), and the body the kind it says (JSON, CSV, the replay page)."""
    requests = _readme_requests()
    routes = {"/health", "/plan", "/solve", "/replay", "/fit", "/compare"}
    assert len(requests) >= 9 and {r[1] for r in requests} >= routes
    for method, path, headers, body, expected in requests:
        content = next((h.split(":", 1)[1].strip() for h in headers if h.lower().startswith("content-type:")), None)
        extra = "".join(f"{h}\r\n" for h in headers if not h.lower().startswith("content-type:"))
        status, got, answer, _ = http(server.port, method, path, body, content_type=content, extra=extra)
        assert status == expected, (method, path, body, answer[:300])
        kind = got["content-type"]
        if "Accept: text/csv" in headers:
            assert kind.startswith("text/csv") and answer.startswith(b"t,")
        elif path == "/replay":
            assert kind.startswith("text/html") and b"<html" in answer[:200]
        elif path == "/export" and expected == 200:  # the file loopkin export writes: the page's is a URScript
            fmt = json.loads(body or b"{}")["format"]
            assert kind.startswith(api.export_media_types()[fmt]) and b"def " in answer, (kind, answer[:200])
        else:
            doc = json.loads(answer)
            assert ("error" in doc) == (expected != 200), doc


# ----------------------------------------------------------------------------------------------------------------
# The bad-request battery: the CLI's bad inputs as JSON, wrong types, and malformed HTTP and bodies.

CLI_BAD_INPUTS: list[tuple[str, Any]] = [
    ("/plan", {"B": [1, 2]}),
    ("/plan", {"M": ["a", "b", "c"]}),
    ("/plan", {"E": [0.58, 0.56, 1]}),
    ("/plan", {"E": [0.54, 0.53, 1]}),
    ("/plan", {"delta": -1}),
    ("/plan", {"radius": 0}),
    ("/plan", {"delta": 1, "radius": 1}),
    ("/plan", {"vmax": 1e-300}),
    ("/plan", {"vmax": 1e300}),
    ("/plan", {"dt": 0}),
    ("/plan", {"dt": 1e-9}),
    ("/plan", {"B": [1, 1, 1e7]}),
    ("/solve", {"arm": "puma"}),
    ("/solve", {"arm": "scara", "branch": "sideways"}),
    ("/solve", {"arm": "all", "branch": "elbow_left"}),
    ("/solve", {"arm": "anthropomorphic", "B": [2, 2, 1]}),
    ("/solve", {"arm": "scara", "vmax": 5, "dt": 0.0005}),
    ("/solve", {"arm": "cartesian", "E": [0.54, 0.53, 1]}),
    ("/solve", {"arm": "scara", "base": [0, 0, 0]}),
    ("/solve", {"arm": "scara", "base": [0, 0]}),
    ("/solve", {"arm": "anthropomorphic", "radius": 1e-9}),
    ("/solve", {"arm": "scara", "dt": 0.1}),
    ("/solve", {"arm": "scara", "base": [0, 0, 0.7, 1e400]}),
    ("/replay", {"base": [0, 0, 0.7]}),
    ("/replay", {"arm": "scara", "speed": -1}),
    ("/solve", {"arm": "scara", "dt": 1e-7}),
]
WRONG_TYPES: list[tuple[str, Any]] = [
    ("/plan", {"B": "0.5,0.5,1"}),
    ("/plan", {"B": {"x": 1}}),
    ("/plan", {"vmax": "0.25"}),
    ("/plan", {"vmax": True}),
    ("/plan", {"dt": None}),
    ("/plan", {"dt": [0.001]}),
    ("/plan", {"samples": "yes"}),
    ("/plan", {"samples": 1}),
    ("/plan", {"v_max": 0.25}),
    ("/plan", [0.5, 0.5, 1]),
    ("/plan", "plan"),
    ("/plan", 42),
    ("/plan", None),
    ("/solve", {}),
    ("/solve", {"arm": 1}),
    ("/solve", {"arm": ["scara"]}),
    ("/solve", {"arm": "scara", "validate": 0}),
    ("/solve", {"arm": "scara", "base": "0,0,0"}),
    ("/solve", {"arm": "scara", "branch": 3}),
    ("/replay", {"speed": "fast"}),
]
MALFORMED: list[tuple[str, bytes, str | None]] = [
    ("empty body", b"", "application/json"),
    ("truncated", b'{"vmax": 0.2', "application/json"),
    ("trailing comma", b'{"vmax": 0.2,}', "application/json"),
    ("single quotes", b"{'vmax': 0.2}", "application/json"),
    ("NaN literal", b'{"vmax": NaN}', "application/json"),
    ("Infinity literal", b'{"vmax": Infinity}', "application/json"),
    ("-Infinity in a point", b'{"B": [0.5, -Infinity, 1]}', "application/json"),
    ("overflowing float", b'{"vmax": 1e99999}', "application/json"),
    ("400-digit integer", b'{"vmax": 1' + b"0" * 400 + b"}", "application/json"),
    ("5000-digit integer", b'{"vmax": ' + b"9" * 5000 + b"}", "application/json"),
    ("nested 30 000 deep", b"[" * 30_000 + b"]" * 30_000, "application/json"),
    ("nested object 10 000 deep", b'{"a":' * 10_000 + b"1" + b"}" * 10_000, "application/json"),
    ("not UTF-8", b'{"arm": "\xff\xfe"}', "application/json"),
    ("NUL bytes", b"\x00" * 100, "application/json"),
    ("text/plain", b'{"vmax": 0.2}', "text/plain"),
    ("no content type", b'{"vmax": 0.2}', None),
    ("form", b"vmax=0.2", "application/x-www-form-urlencoded"),
    ("duplicate keys, second bad", b'{"vmax": 0.2, "vmax": -1}', "application/json"),
    ("1 MB of spaces", b" " * 1_000_000, "application/json"),
]


def _battery() -> list[tuple[str, Any]]:
    cases: list[tuple[str, Any]] = []
    for path, body in CLI_BAD_INPUTS + WRONG_TYPES:
        cases.append((f"{path} {json.dumps(body)[:60]}", ("json", path, body)))
    for name, content, kind in MALFORMED:
        cases.append((f"/plan {name}", ("bytes", "/plan", content, kind)))
    cases += [
        ("GET /nope", ("method", "GET", "/nope")),
        ("GET /../../etc/passwd", ("method", "GET", "/../../etc/passwd")),
        ("DELETE /plan", ("method", "DELETE", "/plan")),
        ("GET /plan", ("method", "GET", "/plan")),
        ("POST /health", ("method", "POST", "/health")),
        ("garbage request line", ("raw", b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\r\n\r\n")),
        ("bad Content-Length", ("raw", b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n")),
        ("HTTP/1.1 without Host", ("raw", b"GET /health HTTP/1.1\r\n\r\n")),
        ("header without colon", ("raw", b"GET /health HTTP/1.1\r\nHost: x\r\nnonsense\r\n\r\n")),
    ]
    return cases


BATTERY = _battery()


def _send(port: int, case: Any) -> tuple[int, bytes, float]:
    kind = case[0]
    if kind == "json":
        status, _, body, elapsed = http(port, "POST", case[1], json.dumps(case[2]).encode())
    elif kind == "bytes":
        status, _, body, elapsed = http(port, "POST", case[1], case[2], content_type=case[3])
    elif kind == "method":
        status, _, body, elapsed = http(port, case[1], case[2], b"{}" if case[1] == "POST" else None)
    else:
        status, _, body, elapsed = raw(port, case[1])
    return status, body, elapsed


def test_bad_request_battery_is_4xx_within_a_second(server: Server) -> None:
    assert len(BATTERY) >= 50
    failures = []
    for name, case in BATTERY:
        try:
            status, body, elapsed = _send(server.port, case)
        except OSError as error:
            failures.append(f"{name}: no response ({error})")
            continue
        if not 400 <= status < 500 or elapsed > 1.0:
            failures.append(f"{name}: {status} after {elapsed:.2f} s: {body[:200]!r}")
        elif body.startswith(b"{") and b'"error"' not in body:
            failures.append(f"{name}: {status} without an error object: {body[:200]!r}")
    assert not failures, "\n".join(failures)
    assert http(server.port, "GET", "/health")[0] == 200
    assert server.proc.poll() is None and len(workers(server.proc.pid)) == 2  # no worker died


def test_100_mb_bodies_get_413_within_a_second(server: Server) -> None:
    size = 100 * 1024 * 1024
    chunk = b" " * (1 << 20)
    head = (
        f"POST /plan HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {size}\r\n\r\n"
    ).encode()
    status, _, body, elapsed = raw(server.port, head, stream=iter([chunk] * 100))
    assert status == 413 and json.loads(body)["error"]["parameter"] == "body" and elapsed < 1.0, elapsed

    def chunked() -> Iterator[bytes]:
        for _ in range(100):
            yield f"{len(chunk):x}\r\n".encode() + chunk + b"\r\n"
        yield b"0\r\n\r\n"

    head = (
        f"POST /plan HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nContent-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\n\r\n"
    ).encode()
    status, _, body, elapsed = raw(server.port, head, stream=chunked())
    assert status == 413 and elapsed < 1.0, elapsed
    assert http(server.port, "GET", "/health")[0] == 200


# ----------------------------------------------------------------------------------------------------------------
# Slow clients (slowloris): every request must arrive whole within --request-timeout seconds.

TIMEOUT = 1.0  # [s] the server's --request-timeout in these tests
LATE = 2.0  # [s] how late the cut may come on a loaded machine (the event loop's timer runs behind a busy CPU)


@pytest.fixture(scope="module")
def slow_server() -> Iterator[Server]:
    s = Server("--workers", "1", "--request-timeout", str(TIMEOUT))
    yield s
    s.stop()


def _connect(port: int, timeout: float) -> tuple[float, socket.socket]:
    """A connection to the server, and the time [s, perf_counter] just before connecting: the server's clock starts
    when it accepts, after that moment. (Read after connecting, the time could be later than the server's start: on
    a busy machine the test may run again only some 100 ms after the kernel completed the connection, and a cut at
    the timeout would then seem early.)"""
    start = time.perf_counter()
    return start, socket.create_connection(("127.0.0.1", port), timeout=timeout)


def _trickle(port: int, head: bytes, drip: bytes, *, every: float = 0.2, give_up: float = 10.0) -> tuple[bytes, float]:
    """Send ``head``, then one byte of ``drip`` every ``every`` seconds (cycling); return what the server sent
    before closing the connection and the seconds from starting to connect until it closed (see :func:`_connect`)."""
    start, sock = _connect(port, give_up)
    with sock:
        sock.sendall(head)
        sock.settimeout(every)
        got, i = b"", 0
        while time.perf_counter() - start < give_up:
            try:
                chunk = sock.recv(65536)
            except TimeoutError:
                try:
                    sock.sendall(drip[i % len(drip) : i % len(drip) + 1])
                except OSError:  # closed by the server while we were sending
                    return got, time.perf_counter() - start
                i += 1
                continue
            except ConnectionResetError:
                return got, time.perf_counter() - start
            if not chunk:
                return got, time.perf_counter() - start
            got += chunk
    raise AssertionError(f"still connected after {give_up} s (got {got[:200]!r})")


def _timeout_error(got: bytes) -> dict[str, Any]:
    head, _, body = got.partition(b"\r\n\r\n")
    assert head.startswith(b"HTTP/1.1 408 "), got[:200]
    fields: dict[str, Any] = json.loads(body)["error"]
    return fields


@pytest.mark.parametrize(
    ("what", "head", "drip"),
    [
        ("nothing at all", b"", b""),
        ("the request line a byte at a time", b"", b"GET /health HTTP/1.1\r\n"),
        ("headers a byte at a time", b"GET /health HTTP/1.1\r\nHost: x\r\n", b"X-Slow: aaaaaaaaaaaaaaaaaaaaaaaa"),
    ],
)
def test_slow_headers_are_cut_off_at_the_request_timeout(
    slow_server: Server, what: str, head: bytes, drip: bytes
) -> None:
    got, elapsed = _trickle(slow_server.port, head, drip) if drip else _silent(slow_server.port)
    assert TIMEOUT - 0.05 <= elapsed <= TIMEOUT + LATE, f"{what}: closed after {elapsed:.2f} s"
    error = _timeout_error(got)
    assert error["kind"] == "RequestTimeout" and error["parameter"] == "headers", error


def _silent(port: int, give_up: float = 10.0) -> tuple[bytes, float]:
    start, sock = _connect(port, give_up)
    with sock:
        got = b""
        while chunk := sock.recv(65536):
            got += chunk
        return got, time.perf_counter() - start


def test_a_slow_body_is_cut_off_and_the_next_request_gets_its_own_clock(slow_server: Server) -> None:
    body = json.dumps({"vmax": 0.2}).encode()
    head = (
        f"POST /plan HTTP/1.1\r\nHost: 127.0.0.1:{slow_server.port}\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(body) + 100}\r\n\r\n"
    ).encode()
    got, elapsed = _trickle(slow_server.port, head, b" ")
    assert TIMEOUT - 0.05 <= elapsed <= TIMEOUT + LATE, f"closed after {elapsed:.2f} s"
    error = _timeout_error(got)
    assert error["parameter"] == "body" and f"{TIMEOUT:g} s" in error["problem"], error
    # A keep-alive connection: the first request is answered, then the clock runs again for the next one (any byte
    # cancels uvicorn's own keep-alive timer, so a trickled second request would otherwise be held for ever).
    host = f"Host: 127.0.0.1:{slow_server.port}\r\n".encode()
    first = b"GET /health HTTP/1.1\r\n" + host + b"\r\n"
    got, elapsed = _trickle(slow_server.port, first, b"GET /health HTTP/1.1\r\n" + host)
    assert got.startswith(b"HTTP/1.1 200 ") and got.count(b"HTTP/1.1 ") == 2, got[:300]
    assert _timeout_error(got[got.index(b"HTTP/1.1 408 ") :])["parameter"] == "headers"
    assert TIMEOUT - 0.05 <= elapsed <= TIMEOUT + LATE, f"closed after {elapsed:.2f} s"


#: [s] the --request-timeout of the many-slow-clients test: long enough that /health, asked once the 300 slow
#: connections are open, is answered before the first could be cut even on a busy machine (it takes 0.1-1.3 s there)
MANY_TIMEOUT = 5.0


def test_many_slow_clients_do_not_hold_the_server() -> None:
    """300 connections dripping their headers: /health is answered while every one of them is still open, every one
    is closed after the timeout, and the server holds no more sockets afterwards than before."""
    s = Server("--workers", "1", "--request-timeout", str(MANY_TIMEOUT))
    try:
        before = sockets(s.proc.pid)
        conns = []
        start = time.perf_counter()  # before the first connection: the server cuts none before start + MANY_TIMEOUT
        for _ in range(300):
            sock = socket.create_connection(("127.0.0.1", s.port), timeout=30)
            sock.sendall(f"GET /health HTTP/1.1\r\nHost: 127.0.0.1:{s.port}\r\n".encode())
            sock.setblocking(False)
            conns.append(sock)
        made = time.perf_counter()
        status, _, _, _ = http(s.port, "GET", "/health", timeout=30)
        answered = time.perf_counter() - start
        assert status == 200
        # "meanwhile": none of the 300 has been cut yet (nor can have been, before the timeout)
        assert answered < MANY_TIMEOUT, f"/health answered after {answered:.2f} s, when the slow ones may be cut"
        held = sum(_still_open(sock) for sock in conns)
        assert held == len(conns), f"only {held} of {len(conns)} slow connections open when /health answered"
        open_ = set(range(len(conns)))
        while open_ and time.perf_counter() - made < MANY_TIMEOUT + LATE + 1.0:  # + 1 s: polled every 0.2 s
            for i in list(open_):
                try:
                    conns[i].send(b"X")
                    if conns[i].recv(65536) == b"":
                        open_.discard(i)
                except BlockingIOError:
                    pass
                except OSError:  # reset or broken pipe: closed by the server
                    open_.discard(i)
            time.sleep(0.2)
        elapsed = time.perf_counter() - start
        for sock in conns:
            sock.close()
        assert not open_, f"{len(open_)} of {len(conns)} slow connections still open after {elapsed:.1f} s"
        assert http(s.port, "GET", "/health")[0] == 200
        after = sockets(s.proc.pid)  # the /health connection just answered may still be closing: wait for it
        deadline = time.monotonic() + 30.0
        while after > before and time.monotonic() < deadline:
            time.sleep(0.1)
            after = sockets(s.proc.pid)
        assert after <= before, f"the server holds {after} sockets, {before} before the slow clients"
    finally:
        s.stop()


def _still_open(sock: socket.socket) -> bool:
    """Whether the server has neither closed nor answered ``sock`` (non-blocking; reads nothing)."""
    try:
        sock.recv(1, socket.MSG_PEEK)
    except BlockingIOError:  # nothing to read: still waiting for the rest of its request
        return True
    except OSError:  # reset
        return False
    return False  # the 408 or the end of the stream


def test_the_timeout_reaches_every_worker() -> None:
    """With 2 workers (the setting travels to each worker process): 4 keep-alive connections, each asked once for
    /health (which names the worker that answered), then silent: each gets 408 after the timeout."""
    s = Server("--workers", "2", "--request-timeout", str(TIMEOUT))
    try:
        conns = [socket.create_connection(("127.0.0.1", s.port), timeout=10) for _ in range(4)]
        pids = set()
        for sock in conns:
            sock.sendall(f"GET /health?verbose HTTP/1.1\r\nHost: 127.0.0.1:{s.port}\r\n\r\n".encode())
            status, _, body = read_response(sock)
            assert status == 200
            pids.add(json.loads(body)["pid"])
        assert len(pids) == 2, f"the 4 connections went to workers {pids}"
        start = time.perf_counter()
        for sock in conns:
            got = b""
            while chunk := sock.recv(65536):
                got += chunk
            elapsed = time.perf_counter() - start
            assert _timeout_error(got)["parameter"] == "headers" and elapsed <= TIMEOUT + LATE, elapsed
            sock.close()
    finally:
        s.stop()


def test_a_long_handler_is_not_cut_off(slow_server: Server) -> None:
    """The clock stops once the request is in: a solve that takes longer than the timeout is answered."""
    # dt = 10 µs: about 81 400 samples (under the 100 000 cap), several seconds with the checks even on an idle machine
    # (at 30 µs an idle machine could answer within the 1 s timeout, leaving nothing tested)
    body = json.dumps({"arm": "anthropomorphic", "dt": 1e-5, "validate": True}).encode()
    # 600 s only bounds a hang: the solve took 10-32 s at load 7-11 (a few seconds idle)
    status, _, response, elapsed = http(slow_server.port, "POST", "/solve", body, timeout=600)
    assert status == 200 and json.loads(response)["arm"] == "anthropomorphic"
    assert elapsed > TIMEOUT, f"the solve took {elapsed:.2f} s: not longer than the timeout, nothing was tested"


def _server_end(port: int, client_port: int) -> tuple[str, int] | None:
    """The server's end of the loopback connection from ``client_port``: its TCP state (hex, as /proc/net/tcp
    writes it: 01 established) and the bytes in its send queue; None once the server holds no such socket."""
    for row in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        fields = row.split()
        local, remote, state, queues = fields[1], fields[2], fields[3], fields[4]
        if int(local.split(":")[1], 16) == port and int(remote.split(":")[1], 16) == client_port:
            return state, int(queues.split(":")[0], 16)
    return None


# dt = 10 µs: about 81 400 samples of the SCARA with their columns, ~22 MB of JSON (~10 MB of CSV): more than the
# kernel's socket buffers (tcp_wmem/rmem up to 4 MB each here) and uvicorn's 64 KiB high-water mark together hold.
BIG_SOLVE = json.dumps({"arm": "scara", "dt": 1e-5, "samples": True, "validate": False}).encode()


@pytest.mark.parametrize("accept", ["application/json", "text/csv"])
def test_a_client_that_never_reads_is_dropped_after_the_timeout(slow_server: Server, accept: str) -> None:
    """A client sends a large /solve and reads nothing: the server's end of the connection fills up and is reset
    within the timeout of the worker's writing stopping, its unsent bytes dropped (the client can read only what
    the kernel had passed on, short of the body), while /health answers on other connections to the same (only)
    worker. Without the write deadline uvicorn held the connection and ~20 MB for as long as the client waited."""
    port = slow_server.port
    head = (
        f"POST /solve HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
        f"Accept: {accept}\r\nContent-Length: {len(BIG_SOLVE)}\r\n\r\n"
    ).encode()
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # the client's kernel takes little on its behalf
        sock.connect(("127.0.0.1", port))
        client_port = sock.getsockname()[1]
        sock.sendall(head + BIG_SOLVE)
        deadline = time.monotonic() + 120  # the solve itself: seconds on a loaded machine
        while (end := _server_end(port, client_port)) is None or end[1] == 0:
            assert time.monotonic() < deadline, f"the response never started: {end}"
            time.sleep(0.02)
        stalled = time.monotonic()  # the server has bytes it cannot send: the worker's writing is paused
        for _ in range(3):
            status, _, _, answered = http(port, "GET", "/health", timeout=5)
            assert status == 200 and answered < 1.0, answered
        while (end := _server_end(port, client_port)) is not None:
            held = time.monotonic() - stalled
            assert held <= TIMEOUT + LATE, f"the server still holds the connection after {held:.2f} s: {end}"
            time.sleep(0.02)
        got = b""
        sock.settimeout(5)
        try:
            while chunk := sock.recv(1 << 20):
                got += chunk
        except ConnectionResetError:
            pass
    head_part, _, body = got.partition(b"\r\n\r\n")
    assert head_part.startswith(b"HTTP/1.1 200 ")
    assert len(body) < 5_000_000, f"read {len(body)} bytes: more than the kernel could have held for the client"
    # A client that reads gets all of it, with the same timeout (its writing never stays paused that long).
    status, headers, body, _ = http(port, "POST", "/solve", BIG_SOLVE, extra=f"Accept: {accept}\r\n", timeout=120)
    assert status == 200
    samples = math.floor(0.813681 / 1e-5) + 2  # t = 0, dt, 2 dt, …, and t_e (the paper's example: 0.813681 s)
    if accept == "text/csv":
        assert body.count(b"\n") == 1 + samples  # the header, then every sample
    else:
        assert len(body) == int(headers["content-length"]) and len(json.loads(body)["samples"]["t"]) == samples
    assert http(port, "GET", "/health")[0] == 200


# ----------------------------------------------------------------------------------------------------------------
# Stopping


STOPS = [(signal.SIGINT, 1), (signal.SIGTERM, 1), (signal.SIGINT, 2), (signal.SIGTERM, 2)]


@pytest.mark.parametrize(("signum", "count"), STOPS, ids=["INT-1", "TERM-1", "INT-2", "TERM-2"])
def test_signals_stop_it_with_nothing_left(signum: int, count: int) -> None:
    s = Server("--workers", str(count))
    try:
        assert len(workers(s.proc.pid)) == (0 if count == 1 else count)
        pids = [s.proc.pid, *children(s.proc.pid)]
        assert {x for pid in pids for x in listening(pid)} == {("127.0.0.1", s.port)}
        s.proc.send_signal(signum)
        # one status however many workers: 130, as every interrupted loopkin command (with 2 workers it was 0)
        assert s.proc.wait(timeout=30) == 130, "".join(s.output)
        assert all(gone(pid, timeout=10.0) for pid in pids), f"processes left: {pids}"
        assert port_free(s.port)
        with pytest.raises(ConnectionRefusedError):
            socket.create_connection(("127.0.0.1", s.port), timeout=2).close()
        assert "Traceback" not in "".join(s.output), "".join(s.output)
    finally:
        s.stop(signal.SIGKILL)


def test_bad_options_are_one_line_and_status_2() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        busy = taken.getsockname()[1]
        for argv, words in [
            (["--port", str(busy)], "cannot listen on 127.0.0.1"),
            (["--port", "70000"], "port"),
            (["--workers", "0"], "workers"),
            (["--port", "eighty"], "--port"),
        ]:
            proc = spawn("serve", *argv, script=True, timeout=60)
            assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and words in proc.stderr, proc.stderr


def test_another_host_needs_a_token_and_is_served_only_with_a_warning(tmp_path: Path) -> None:
    """Beyond loopback a token is required: without one, ``serve`` refuses at once (one line, status 2, nothing
    bound); with one, the warning comes first, then the bind fails (192.0.2.1, TEST-NET-1, is not an address of this
    machine), so the test never listens beyond loopback."""
    env = {k: v for k, v in os.environ.items() if k != "LOOPKIN_TOKEN"}
    for host in ("192.0.2.1", "0.0.0.0", "::"):
        proc = spawn("serve", "--host", host, "--port", "0", script=True, timeout=60, env=env)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert "--token-file" in proc.stderr and "LOOPKIN_TOKEN" in proc.stderr and host in proc.stderr
    token = tmp_path / "token"
    token.write_text("0123456789abcdef0123456789abcdef\n")
    for extra, variables in ((["--token-file", str(token)], {}), ([], {"LOOPKIN_TOKEN": "0123456789abcdef01"})):
        proc = spawn(
            "serve", "--host", "192.0.2.1", "--port", "0", *extra, script=True, timeout=60, env={**env, **variables}
        )
        lines = proc.stderr.splitlines()
        assert len(lines) == 2 and "warning" in lines[0] and "needs the token" in lines[0], proc.stderr
        assert proc.returncode == 2 and "cannot listen on 192.0.2.1" in lines[1]
