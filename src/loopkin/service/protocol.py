"""uvicorn's HTTP protocol with a deadline for receiving each request (against slow clients: slowloris) and one for
a client that does not read its response.

uvicorn closes a keep-alive connection that stays silent for ``timeout_keep_alive`` seconds, but any byte that
arrives cancels that timer, and a new connection has none: a client that sends its request line, its headers or its
body a byte at a time holds its connection (and the request's memory) forever, and a few hundred such clients use
up the worker's file descriptors. Here every request has to arrive whole, headers and body, within
``request_timeout`` seconds of the connection opening or of the previous response on it. A request still incomplete
then gets ``408`` with the usual ``{"error": {...}}`` body (when no response has started) and the connection is
closed; the request's handler, if it is waiting for the body, sees the client as gone. The time a handler takes
after the request has arrived is not limited (the deadline stops when the last byte of the body is in).

The write side has a deadline too. uvicorn stops writing when the transport's buffer passes its high-water mark
(64 KiB, beyond what the kernel's socket buffer holds) and waits, without a timeout, until the client has read it
down; its keep-alive timer then only calls ``close()``, which waits for the buffer to be sent. A client that sends a
request and never reads the answer (a 20 MB ``/solve`` with samples) held the connection and the unsent bytes in
the worker for ever. Here a connection whose writing stays paused for ``request_timeout`` seconds (the client read
less than the 48 KiB between the high- and low-water marks in that time) is aborted: the buffer dropped, the
socket reset (with linger 0, so that the kernel drops its queue too), the handler's further sends dropped (uvicorn
sees the client as gone).

Mixed into uvicorn's httptools protocol (:class:`HttpToolsWithDeadline`, what ``loopkin serve`` runs): it reads the
request in progress as ``self.cycle`` and its body's end as ``cycle.more_body = False``, which uvicorn's h11
protocol holds alike (untested there).
"""

from __future__ import annotations

import asyncio
import socket
import struct
from collections.abc import Callable
from typing import Any

import orjson
from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from loopkin.service import security
from loopkin.service.defaults import DEFAULT_REQUEST_TIMEOUT

#: Called when a connection closes, in a worker that the supervisor hands connections to
#: (:mod:`loopkin.service.workers`: it counts each worker's open connections).
connection_closed: Callable[[], None] | None = None


def timeout_response(seconds: float, *, headers_received: bool) -> bytes:
    """The raw HTTP/1.1 408, written to the socket directly (there may be no parsed request to answer)."""
    part = "body" if headers_received else "headers"
    problem = f"the request's {part} did not arrive within {seconds:g} s"
    fields = {
        "kind": "RequestTimeout",
        "parameter": part,
        "problem": problem,
        "expected": f"the whole request (headers and body) within {seconds:g} s",
        "message": f"{part}: {problem}",
    }
    body = orjson.dumps({"error": fields})
    head = (
        b"HTTP/1.1 408 Request Timeout\r\ncontent-type: application/json\r\nconnection: close\r\n"
        + security.header_lines()
        + b"content-length: "
        + str(len(body)).encode()
        + b"\r\n\r\n"
    )
    return head + body


class RequestDeadline:
    """Mixin over a uvicorn HTTP protocol: the deadline described in the module docstring. The seconds come from
    ``config.request_timeout`` (set by :func:`loopkin.service.run.serve`; the config travels to the workers)."""

    # Attributes of the uvicorn protocol this mixes into.
    cycle: Any
    transport: asyncio.Transport
    loop: asyncio.AbstractEventLoop

    def __init__(self, config: Any, *args: Any, **kwargs: Any) -> None:
        super().__init__(config, *args, **kwargs)  # type: ignore[call-arg]
        self.request_timeout = float(getattr(config, "request_timeout", DEFAULT_REQUEST_TIMEOUT))
        self._deadline: asyncio.TimerHandle | None = None
        self._received: Any = None  # the last request whose body arrived whole
        self._stalled: asyncio.TimerHandle | None = None  # while writing is paused: when to give up

    def _arm(self) -> None:
        self._disarm()
        self._deadline = self.loop.call_later(self.request_timeout, self._expired)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def _update(self) -> None:
        """After every event: the clock runs while the connection waits for a request's headers or body, and
        stops while a request that arrived whole is being handled."""
        if self.transport.is_closing():
            self._disarm()
            return
        cycle = self.cycle
        if cycle is not None and cycle is not self._received and not cycle.more_body:
            self._received = cycle  # its body is in
            if cycle.response_complete:  # answered before its body was read: the next request's clock
                self._arm()
                return
        waiting = cycle is None or cycle is not self._received or cycle.response_complete
        if not waiting:
            self._disarm()
        elif self._deadline is None:
            self._arm()

    def _expired(self) -> None:
        self._deadline = None
        if self.transport.is_closing():
            return
        cycle = self.cycle
        if cycle is None or (cycle is self._received and cycle.response_complete):  # no headers yet
            self.transport.write(timeout_response(self.request_timeout, headers_received=False))
        elif cycle is not self._received:  # headers in, body not
            if not cycle.response_started:
                self.transport.write(timeout_response(self.request_timeout, headers_received=True))
            cycle.disconnected = True  # the handler's receive() returns http.disconnect; its sends are dropped
            cycle.message_event.set()
        else:  # a request that arrived whole is being handled: not timed here
            return
        self.transport.close()

    def pause_writing(self) -> None:
        """The transport's buffer is over its high-water mark: the client has until the timeout to read it down."""
        super().pause_writing()  # type: ignore[misc]
        if self._stalled is None:
            self._stalled = self.loop.call_later(self.request_timeout, self._write_stalled)

    def resume_writing(self) -> None:
        super().resume_writing()  # type: ignore[misc]
        self._unstall()

    def _unstall(self) -> None:
        if self._stalled is not None:
            self._stalled.cancel()
            self._stalled = None

    def _write_stalled(self) -> None:
        """Writing stayed paused for the timeout: drop the connection and what it still buffers (``close()`` would
        wait for the client to read it)."""
        self._stalled = None
        sock = self.transport.get_extra_info("socket")
        if sock is not None:  # linger 0: the kernel resets the connection and frees its send queue at once (a plain
            # close leaves the socket orphaned in FIN-WAIT-1, still holding its megabytes, until TCP gives up)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        self.transport.abort()  # connection_lost follows: the cycle is marked disconnected, its drain released

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        super().connection_made(transport)  # type: ignore[misc]
        self._update()

    def data_received(self, data: bytes) -> None:
        super().data_received(data)  # type: ignore[misc]
        self._update()

    def on_response_complete(self) -> None:
        super().on_response_complete()  # type: ignore[misc]
        self._update()  # the clock for the next request (or for a pipelined one that arrived meanwhile)

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        self._unstall()
        super().connection_lost(exc)  # type: ignore[misc]
        if connection_closed is not None:
            connection_closed()


class HttpToolsWithDeadline(RequestDeadline, HttpToolsProtocol):
    """uvicorn's httptools protocol (llhttp, C) with the request deadline, and its answer to a request it cannot
    parse in the API's form: JSON ``{"error": {...}}`` with the security headers (uvicorn's is plain text)."""

    def send_400_response(self, msg: str) -> None:
        body = security.error_body("MalformedRequest", None, msg.rstrip("."), "an HTTP/1.1 request")
        head = (
            b"HTTP/1.1 400 Bad Request\r\ncontent-type: application/json\r\nconnection: close\r\n"
            + security.header_lines()
            + b"content-length: "
            + str(len(body)).encode()
            + b"\r\n\r\n"
        )
        self.transport.write(head + body)
        self.transport.close()
