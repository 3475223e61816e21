"""The real ``loopkin serve`` as a subprocess for the tests (:class:`Server`), and a raw HTTP/1.1 client that
shows every byte of the answer (:func:`http`, :func:`raw`): status, headers (lower-case names), body."""

from __future__ import annotations

import json
import os
import queue
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Iterator

from cli_run import LOOPKIN

STARTUP_SECONDS = 90.0  # importing Pinocchio and FastAPI in each worker on a loaded 2-core machine


class Server:
    """A ``loopkin serve --port 0`` subprocess; its output lines are collected by a thread."""

    def __init__(self, *args: str, env: dict[str, str] | None = None, headers: str = "") -> None:
        self.args = args
        self.headers = headers  # sent with each /health while waiting for the workers (e.g. a token)
        self.proc = subprocess.Popen(
            [LOOPKIN, "serve", "--port", "0", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=None if env is None else {**os.environ, **env},
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        self.port = self._wait_for_port()
        self._wait_for_health()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.output.append(line)
            self.lines.put(line)

    def _wait_for_port(self) -> int:
        deadline = time.monotonic() + STARTUP_SECONDS
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            if "listening on http://127.0.0.1:" in line:
                return int(line.split("http://127.0.0.1:")[1].split()[0])
        raise AssertionError(f"no listening line: {''.join(self.output)}")

    def _wait_for_health(self) -> None:
        """Until every worker has answered /health (a worker still starting takes no connections)."""
        count = int(self.args[self.args.index("--workers") + 1]) if "--workers" in self.args else 1
        seen: set[int] = set()
        deadline = time.monotonic() + STARTUP_SECONDS
        while len(seen) < count:
            try:
                status, _, body, _ = http(self.port, "GET", "/health?verbose", timeout=2.0, extra=self.headers)
                if status == 200:
                    seen.add(json.loads(body)["pid"])
            except OSError:
                time.sleep(0.2)
            if time.monotonic() > deadline:
                raise AssertionError(f"workers {seen} of {count} answered: {''.join(self.output)}")

    def stop(self, signum: int = signal.SIGTERM) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signum)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def read_response(sock: socket.socket) -> tuple[int, dict[str, str], bytes]:
    """Status, headers and body of one HTTP/1.1 response (Content-Length or read to close)."""
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(65536)
        if not chunk:
            raise ConnectionError(f"closed before a response: {data!r}")
        data += chunk
    head, body = data.split(b"\r\n\r\n", 1)
    status_line, *header_lines = head.decode("latin-1").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, v in (h.split(":", 1) for h in header_lines)}
    length = int(headers.get("content-length", -1))
    chunked = headers.get("transfer-encoding") == "chunked"
    received = bytearray(body)  # appended in place: a 20 MB body read without quadratic copying
    while (length < 0 and not (chunked and received.endswith(b"0\r\n\r\n"))) or len(received) < length:
        chunk = sock.recv(1 << 20)
        if not chunk:
            break
        received += chunk
    return int(status_line.split()[1]), headers, _dechunk(bytes(received)) if chunked else bytes(received)


def _dechunk(data: bytes) -> bytes:
    out, rest = b"", data
    while rest:
        size_line, rest = rest.split(b"\r\n", 1)
        size = int(size_line, 16)
        if size == 0:
            break
        out, rest = out + rest[:size], rest[size + 2 :]
    return out


def raw(
    port: int, request: bytes, *, stream: Iterator[bytes] | None = None, timeout: float = 10.0
) -> tuple[int, dict[str, str], bytes, float]:
    """Send ``request`` bytes (then ``stream``'s chunks from a thread); return status, headers, body and the
    seconds until the response was read."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as sock:
        start = time.perf_counter()
        sock.sendall(request)
        sender = None
        if stream is not None:

            def send_all() -> None:
                try:
                    for chunk in stream:
                        sock.sendall(chunk)
                except OSError:  # the server answered and closed: expected for a refused body
                    pass

            sender = threading.Thread(target=send_all, daemon=True)
            sender.start()
        status, headers, body = read_response(sock)
        elapsed = time.perf_counter() - start
    if sender is not None:
        sender.join(timeout=10)
    return status, headers, body, elapsed


def http(
    port: int,
    method: str,
    path: str,
    body: bytes | None = None,
    *,
    content_type: str | None = "application/json",
    extra: str = "",
    timeout: float = 10.0,
) -> tuple[int, dict[str, str], bytes, float]:
    lines = [f"{method} {path} HTTP/1.1", f"Host: 127.0.0.1:{port}", "Connection: close"]
    if content_type:
        lines.append(f"Content-Type: {content_type}")
    if body is not None:
        lines.append(f"Content-Length: {len(body)}")
    head = ("\r\n".join(lines) + "\r\n" + extra + "\r\n").encode()
    return raw(port, head + (body or b""), timeout=timeout)
