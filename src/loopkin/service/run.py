"""Run the app under uvicorn: bind the socket first (so a busy port is a one-line error and port 0 works), then
serve it from one process or from ``workers`` processes sharing the socket. Stops on SIGINT or SIGTERM."""

from __future__ import annotations

import ipaddress
import socket
import sys
from collections.abc import Callable
from typing import Any

from loopkin.errors import InvalidInput

#: The import string uvicorn's worker processes load the app from (a factory: arms are loaded in each worker).
APP = "loopkin.service.app:create_app"
MAX_WORKERS = 64


def is_loopback(host: str) -> bool:
    """``host`` names only this machine (127.0.0.0/8, ::1 or localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def bind(host: str, port: int, count: int = 1) -> list[socket.socket]:
    """``count`` TCP sockets bound to ``host``:``port`` (0: any free port, the same one for all), with SO_REUSEPORT
    when there are several, so that the kernel spreads new connections over them; :class:`InvalidInput` if the
    address cannot be used."""
    if not 0 <= port <= 65535:
        raise InvalidInput("port", f"{port} is not a TCP port", "a port in 0..65535 (0: any free port)")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, proto=socket.IPPROTO_TCP)
    except (socket.gaierror, UnicodeError) as error:
        raise InvalidInput("host", f"cannot resolve {host!r} ({error})", "an IP address or host name") from None
    family, kind, proto, _, address = infos[0]
    sockets: list[socket.socket] = []
    try:
        for _ in range(count):
            sock = socket.socket(family, kind, proto)
            sockets.append(sock)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if count > 1:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            sock.bind(address)
            address = sock.getsockname()  # port 0 resolved: the others take the same port
    except OSError as error:
        for sock in sockets:
            sock.close()
        raise InvalidInput("port", f"cannot listen on {host}:{port} ({error.strerror})",
                           "a free port on an address of this machine") from None  # fmt: skip
    return sockets


def _supervisor(config: Any, sockets: list[socket.socket]) -> Any:
    """uvicorn's worker supervisor (restarts dead workers, stops them on SIGINT/SIGTERM), but each worker listens on
    its own SO_REUSEPORT socket. With one shared socket the worker that wakes first accepts every waiting
    connection (asyncio accepts in bursts), so under load one worker served nearly all requests and the other
    idled; the kernel's spreading over several sockets keeps both busy."""
    from uvicorn.supervisors.multiprocess import Multiprocess, Process

    class Supervisor(Multiprocess):
        def init_processes(self) -> None:
            for sock in sockets:
                process = Process(self.config, [sock])
                process.start()
                self.processes.append(process)

        def keep_subprocess_alive(self) -> None:
            # uvicorn's own check replaces a dead worker with Process(config, self.sockets): point self.sockets at
            # the dead worker's socket before each replacement can happen.
            for idx in range(len(self.processes)):
                self.sockets = [sockets[idx]]
                alive, self.processes = self.processes, [self.processes[idx]]
                try:
                    super().keep_subprocess_alive()
                finally:
                    alive[idx] = self.processes[0]
                    self.processes = alive

        def restart_all(self) -> None:  # SIGHUP: replace each worker, on its own socket
            for idx in range(len(self.processes)):
                self.sockets = [sockets[idx]]
                alive, self.processes = self.processes, [self.processes[idx]]
                try:
                    super().restart_all()
                finally:
                    alive[idx] = self.processes[0]
                    self.processes = alive

    return Supervisor(config, sockets=sockets)


def serve(host: str = "127.0.0.1", port: int = 8000, workers: int = 1, *,
          announce: Callable[[str], None] | None = None) -> None:  # fmt: skip
    """Serve the API on ``host``:``port`` with ``workers`` processes until SIGINT or SIGTERM. ``announce`` gets
    one line with the address once the sockets are bound (default: stderr)."""
    import uvicorn

    say = announce or (lambda line: print(line, file=sys.stderr, flush=True))
    if not 1 <= workers <= MAX_WORKERS:
        raise InvalidInput("workers", f"{workers} workers", f"1..{MAX_WORKERS} worker processes")
    if not is_loopback(host):
        say(f"loopkin serve: warning: listening on {host}, reachable from other machines; the API has no "
            "authentication")  # fmt: skip
    sockets = bind(host, port, workers)
    bound_host, bound_port = sockets[0].getsockname()[:2]
    config = uvicorn.Config(APP, factory=True, host=bound_host, port=bound_port, workers=workers,
                            access_log=False, log_level="warning", timeout_graceful_shutdown=5)  # fmt: skip
    shown = f"[{bound_host}]" if ":" in bound_host else bound_host
    say(f"loopkin serve: listening on http://{shown}:{bound_port} ({workers} worker{'s' * (workers > 1)}; "
        "API docs at /docs); Ctrl-C to stop")  # fmt: skip
    try:
        if workers > 1:
            _supervisor(config, sockets).run()
        else:
            uvicorn.Server(config).run(sockets=sockets)
    finally:
        for sock in sockets:
            sock.close()
