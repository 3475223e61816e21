"""Run the app under uvicorn: bind the socket first (so a busy port is a one-line error and port 0 works), then
serve it from one process, or from ``workers`` processes to which the supervisor hands the connections
(:mod:`loopkin.service.workers`). Stops on SIGINT or SIGTERM, with one and with several workers alike: the
connections drained, then :class:`KeyboardInterrupt` (``loopkin serve`` exits 130, as every interrupted command).

A server that listens beyond loopback needs a token (:mod:`loopkin.service.security`); its settings (the Host names
it answers to, the token, the CPU-time cap of one request) reach the workers in the environment."""

from __future__ import annotations

import ipaddress
import math
import os
import socket
import sys
from collections.abc import Callable, Sequence

from loopkin.errors import InvalidInput
from loopkin.service.defaults import DEFAULT_REQUEST_TIMEOUT

#: The import string uvicorn's worker processes load the app from (a factory: arms are loaded in each worker).
APP = "loopkin.service.app:create_app"
#: uvicorn's httptools protocol (llhttp, in C) with a deadline for receiving each request (slow clients).
PROTOCOL = "loopkin.service.protocol:HttpToolsWithDeadline"
MAX_WORKERS = 64
MAX_REQUEST_TIMEOUT = 3600.0

__all__ = [
    "APP",
    "DEFAULT_REQUEST_TIMEOUT",
    "MAX_REQUEST_TIMEOUT",
    "MAX_WORKERS",
    "PROTOCOL",
    "bind",
    "is_loopback",
    "serve",
]


def is_loopback(host: str) -> bool:
    """``host`` names only this machine (127.0.0.0/8, ::1 or localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def bind(host: str, port: int) -> socket.socket:
    """A TCP socket bound to ``host``:``port`` (0: any free port); :class:`InvalidInput` if the address cannot be
    used."""
    if not 0 <= port <= 65535:
        raise InvalidInput("port", f"{port} is not a TCP port", "a port in 0..65535 (0: any free port)")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, proto=socket.IPPROTO_TCP)
    except (socket.gaierror, UnicodeError) as error:
        raise InvalidInput("host", f"cannot resolve {host!r} ({error})", "an IP address or host name") from None
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError as error:
        sock.close()
        raise InvalidInput(
            "port", f"cannot listen on {host}:{port} ({error.strerror})", "a free port on an address of this machine"
        ) from None
    return sock


def serve(
    host: str = "127.0.0.1",
    port: int = 8000,
    workers: int = 1,
    *,
    request_timeout: float = DEFAULT_REQUEST_TIMEOUT,
    token: str | None = None,
    cpu_seconds: float | None = None,
    allow_hosts: Sequence[str] = (),
    announce: Callable[[str], None] | None = None,
) -> None:
    """Serve the API on ``host``:``port`` with ``workers`` processes until SIGINT or SIGTERM (then
    :class:`KeyboardInterrupt`). A client has ``request_timeout`` seconds to send each whole request
    (:mod:`loopkin.service.protocol`). ``token``: the bearer token every operation needs (required when ``host``
    is not loopback). ``cpu_seconds``: the CPU time one request may use [s] (default
    :data:`~loopkin.service.security.DEFAULT_CPU_SECONDS`). ``allow_hosts``: ``Host`` names answered besides the
    loopback names and the bound address. ``announce`` gets one line with the address once the sockets are bound
    (default: stderr)."""
    import uvicorn

    from loopkin.service import security

    say = announce or (lambda line: print(line, file=sys.stderr, flush=True))
    if not 1 <= workers <= MAX_WORKERS:
        raise InvalidInput("workers", f"{workers} workers", f"1..{MAX_WORKERS} worker processes")
    if not (math.isfinite(request_timeout) and 0 < request_timeout <= MAX_REQUEST_TIMEOUT):
        raise InvalidInput(
            "request_timeout", f"{request_timeout:g} s", f"a number of seconds > 0 and <= {MAX_REQUEST_TIMEOUT:g}"
        )
    cpu_seconds = security.check_cpu_seconds(security.DEFAULT_CPU_SECONDS if cpu_seconds is None else cpu_seconds)
    for name in allow_hosts:
        if not name or any(c.isspace() or c in "/,@" for c in name):
            raise InvalidInput("allow_host", f"{name!r} is not a host name", "a name or name:port (no spaces)")
    if not is_loopback(host):
        if token is None:
            raise InvalidInput(
                "host",
                f"{host} is reachable from other machines, and no token was given",
                f"a token (token_file, or the environment variable {security.TOKEN_VARIABLE}) or a "
                "loopback address such as 127.0.0.1",
                related=("token_file",),
            )
        say(
            f"loopkin serve: warning: listening on {host}, reachable from other machines; every operation needs "
            "the token"
        )
    sock = bind(host, port)
    bound_host, bound_port = sock.getsockname()[:2]
    settings = security.server_settings(
        bound_host, bound_port, token=token, cpu_seconds=cpu_seconds, extra_hosts=allow_hosts
    )
    previous = os.environ.get(security.SETTINGS_VARIABLE)
    os.environ[security.SETTINGS_VARIABLE] = settings.to_environment()  # read by create_app, in each worker
    config = uvicorn.Config(
        APP,
        factory=True,
        host=bound_host,
        port=bound_port,
        workers=workers,
        http=PROTOCOL,
        access_log=False,
        log_level="warning",
        timeout_graceful_shutdown=5,
    )
    config.request_timeout = request_timeout  # type: ignore[attr-defined]  # read by the protocol, in each worker
    shown = f"[{bound_host}]" if ":" in bound_host else bound_host
    say(
        f"loopkin serve: listening on http://{shown}:{bound_port} ({workers} worker{'s' * (workers > 1)}; "
        f"requests must arrive within {request_timeout:g} s; API docs at /docs); Ctrl-C to stop"
    )
    try:
        if workers > 1:  # the supervisor accepts and hands each connection to the least busy worker
            from loopkin.service.workers import Dispatcher

            dispatcher = Dispatcher(config, sock)
            dispatcher.run()
            if dispatcher.stopped_by is not None:  # as one worker does (uvicorn raises the signal again)
                raise KeyboardInterrupt
        else:
            uvicorn.Server(config).run(sockets=[sock])
    finally:
        sock.close()
        if previous is None:
            os.environ.pop(security.SETTINGS_VARIABLE, None)
        else:
            os.environ[security.SETTINGS_VARIABLE] = previous
