"""The meshcat server of the live replay, bound to the loopback address only: the subprocess's entry point (meshcat
0.3.2's ZMQ/WebSocket bridge with the workarounds it needs, serving loopkin's page), the parent's handle on that
subprocess (:class:`ServerProcess`: start, the URLs, stop) and the question a running server answers (its web URL).
The replay streamed to it is :mod:`loopkin.output.replay.live`."""

from __future__ import annotations

import contextlib
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from loopkin.errors import ServerError
from loopkin.output.replay.motion import LOOPBACK
from loopkin.output.replay.scene import import_meshcat

#: How long to wait for the meshcat server to start or answer [s].
SERVER_TIMEOUT = 20.0

#: The live page: meshcat's viewer from the server's own static files, connected to its websocket, with the overlay.
_LIVE_VIEWER = '<script src="main.min.js"></script>'
_LIVE_SCENE = """try {
    viewer.connect();
} catch (e) {
    console.info("Not connected to the meshcat websocket server: ", e);
}"""


def run_loopback_server() -> None:
    """Entry point of the server subprocess: meshcat's ZMQ/WebSocket bridge, bound to 127.0.0.1 only.

    meshcat 0.3.2 binds its ZMQ socket to the ``host`` it is given but its web server to every interface
    (``app.listen(port)``); the application class below forces the loopback address. Both ports are free ones the
    system picks (not meshcat's fixed 6000 and 7000, which another server may hold). The web server's page
    (``/static/``) is loopkin's: meshcat's viewer plus the overlay (camera presets, labels, clock) the HTML file has.
    Prints ``zmq_url=`` and ``web_url=`` lines, then serves until SIGTERM/SIGINT or until its stdin closes (the
    parent died), so it never outlives the replay.
    """
    import tornado.httpserver
    import tornado.netutil
    import tornado.web
    import tornado.websocket
    import umsgpack
    import zmq

    import_meshcat()
    from meshcat.servers import zmqserver
    from meshcat.servers.tree import find_node

    from loopkin.output.replay.page import page

    live_page = page("loopkin replay (live)", _LIVE_VIEWER, _LIVE_SCENE).encode("utf-8")

    class LoopbackApplication(tornado.web.Application):
        port = 0

        def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
            sockets = tornado.netutil.bind_sockets(port, address=LOOPBACK)
            server = tornado.httpserver.HTTPServer(self, **kwargs)
            server.add_sockets(sockets)
            self.port = sockets[0].getsockname()[1]
            return server

    class PageHandler(tornado.web.RequestHandler):
        def get(self) -> None:
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(live_page)

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):  # type: ignore[misc]
        def make_app(self) -> tornado.web.Application:
            static = {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}
            return LoopbackApplication(
                [
                    (r"/static/(?:index\.html)?", PageHandler),
                    (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache, static),
                    (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
                ]
            )

        def handle_zmq(self, frames: Sequence[bytes]) -> None:
            # meshcat keeps every set_property it is sent, to replay to each new page: the live clock's 30 per
            # second would pile up. Keep the last value of each property of a node only.
            if len(frames) == 3 and frames[0] == b"set_property":
                node = find_node(self.tree, [part for part in frames[1].decode("utf-8").split("/") if part])
                name = umsgpack.unpackb(frames[2])["property"]
                node.properties = [p for p in node.properties if umsgpack.unpackb(p)["property"] != name]
            super().handle_zmq(frames)

        def wait_for_websockets(self) -> None:
            # meshcat's version replies on the raw socket from a timer; ZMQStream then misses the next request
            # (edge-triggered events) and the client hangs on its next command. Reply through the stream instead.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

        def forward_to_websockets(self, frames: Sequence[bytes]) -> None:
            # meshcat's version raises when a browser has just closed its page, and the command then never gets
            # its ZMQ reply: the client would wait forever. Skip (and forget) closed connections instead.
            for websocket in list(self.websocket_pool):
                try:
                    websocket.write_message(frames[2], binary=True)
                except tornado.websocket.WebSocketClosedError:
                    self.websocket_pool.discard(websocket)

    bridge = LoopbackBridge(zmq_url=f"tcp://{LOOPBACK}:*", host=LOOPBACK, port=0)
    bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)  # the port ZMQ picked for '*'
    bridge.fileserver_port = bridge.app.port
    bridge.web_url = f"http://{LOOPBACK}:{bridge.fileserver_port}/static/"
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- the bridge prints per message; nobody reads it any more
    loop = bridge.ioloop.asyncio_loop
    for signum in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(signum, bridge.ioloop.stop)

    def on_stdin() -> None:
        if not os.read(sys.stdin.fileno(), 4096):
            bridge.ioloop.stop()

    with contextlib.suppress(OSError, ValueError):  # stdin not a pipe (run by hand): no parent to watch
        loop.add_reader(sys.stdin.fileno(), on_stdin)
    bridge.run()
    bridge.zmq_socket.close(linger=0)


@dataclass
class ServerProcess:
    """The meshcat server subprocess started by :func:`~loopkin.output.replay.live.serve_live` (:meth:`start`): its
    ``zmq_url`` and ``web_url``, and :meth:`stop`. Public for the tests and tools that start a loopback server of their
    own."""

    proc: subprocess.Popen[bytes]
    zmq_url: str
    web_url: str
    log: Any = field(repr=False)

    @classmethod
    def start(cls) -> ServerProcess:
        import loopkin

        env = dict(os.environ)
        src = str(Path(loopkin.__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
        log = tempfile.TemporaryFile()  # noqa: SIM115 -- the server's stderr, closed by stop(); a file never blocks it
        code = "from loopkin.output.replay.server import run_loopback_server; run_loopback_server()"
        proc = subprocess.Popen(
            [sys.executable, "-u", "-c", code],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            bufsize=0,  # unbuffered: select() on the pipe must see every line that readline() has not read
            stderr=log,
            env=env,
            start_new_session=True,  # a Ctrl-C in the terminal reaches us, and we stop the server ourselves
        )
        server = cls(proc, "", "", log)
        try:
            lines = server._read_urls()
        except BaseException:
            server.stop()
            raise
        server.zmq_url, server.web_url = lines["zmq_url"], lines["web_url"]
        return server

    def _read_urls(self) -> dict[str, str]:
        assert self.proc.stdout is not None
        found: dict[str, str] = {}
        deadline = time.monotonic() + SERVER_TIMEOUT
        while len(found) < 2:
            remaining = deadline - time.monotonic()
            ready, _, _ = select.select([self.proc.stdout], [], [], max(0.0, remaining))
            line = self.proc.stdout.readline().decode("utf-8", "replace").strip() if ready else ""
            if "=" in line:
                key, value = line.split("=", 1)
                found[key] = value
            elif not ready or self.proc.poll() is not None:
                self.log.seek(0)
                detail = self.log.read().decode("utf-8", "replace").strip().splitlines()[-1:] or ["no output"]
                state = "did not start in time" if not ready else f"exited with status {self.proc.returncode}"
                raise ServerError(
                    f"zmq_url: the meshcat server {state} ({detail[0]}); give the zmq_url of a running one"
                )
        return found

    def stop(self) -> None:
        """Terminate the server and wait for it (kill it after 5 s); its ports are free when this returns."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            if stream is not None:
                stream.close()
        self.log.close()


def ask_web_url(zmq_url: str) -> str:
    """Ask the meshcat server at ``zmq_url`` (``tcp://HOST:PORT``) for its web URL, or raise :class:`ServerError`
    after a timeout; :func:`~loopkin.output.replay.live.serve_live` does it for a ``zmq_url`` the user gives."""
    import zmq

    socket: Any = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(SERVER_TIMEOUT * 1000))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        return bytes(socket.recv()).decode("utf-8")
    except zmq.ZMQError as error:
        raise ServerError(
            f"zmq_url: no meshcat server answered at {zmq_url} ({error}); start one with meshcat-server or leave "
            "zmq_url out"
        ) from None
    finally:
        socket.close()
