"""The live replay: a meshcat server bound to the loopback address only (with the meshcat 0.3.2 workarounds),
streaming the motion in real time."""

from __future__ import annotations

import contextlib
import io
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import webbrowser
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from loopkin.errors import ServerError
from loopkin.inputs import FloatArray
from loopkin.output.replay.motion import (
    DEFAULT_FPS,
    LOOPBACK,
    ReplayArm,
    ReplayLayout,
    ReplayMotion,
)
from loopkin.output.replay.scene import (
    build_animation,
    build_scene,
    import_meshcat,
    overlay_settings,
    prepare_scene,
    publish_time,
    show_frame,
)

#: How long to wait for the meshcat server to start or answer [s].
_SERVER_TIMEOUT = 20.0

# --------------------------------------------------------------------------------------------------------------------
# Live server on the loopback address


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
    """The meshcat server subprocess started by :func:`serve_live` (:meth:`start`): its ``zmq_url`` and
    ``web_url``, and :meth:`stop`. Public for the tests and tools that start a loopback server of their own."""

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
        code = "from loopkin.output.replay.live import run_loopback_server; run_loopback_server()"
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
        deadline = time.monotonic() + _SERVER_TIMEOUT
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
    after a timeout; :func:`serve_live` does it for a ``zmq_url`` the user gives."""
    import zmq

    socket: Any = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(_SERVER_TIMEOUT * 1000))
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


class _Stop(Exception):
    """Raised by the SIGINT/SIGTERM handler to leave :func:`serve_live` through its clean-up."""


@contextlib.contextmanager
def _signals_stop() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`_Stop` while inside.

    SIGINT is handled even where it was ignored (a process started in the background by a shell), so that Ctrl-C
    or ``kill -INT`` always stops the replay. Main thread only: Python delivers signals there alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise _Stop

    previous = {signum: signal.signal(signum, handler) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, action in previous.items():
            signal.signal(signum, action)


def serve_live(
    arms: Sequence[ReplayArm],
    t: Any,
    *,
    slowdown: float = 1.0,
    zmq_url: str | None = None,
    open_browser: bool = False,
    offsets: Any = None,
    wait_for_browser: bool = True,
    fps: float = DEFAULT_FPS,
    view: str = "scene",
    at: float | None = None,
) -> None:
    """Replay the arms live in meshcat, then keep the scene until Ctrl-C or SIGTERM.

    Without ``zmq_url`` a meshcat server is started on 127.0.0.1 only (see :func:`run_loopback_server`); with it,
    the server at that ZMQ URL is used (and left running). Prints the web URL; with ``wait_for_browser`` the
    playback waits until a browser has the page open, on the server started here only: meshcat 0.3.2's own server
    stops answering after such a wait, so with ``zmq_url`` the replay starts at once. The motion is streamed at
    ``fps`` frames per second in real time, ``slowdown`` times slower; afterwards the scene also holds it as an
    animation that the page's "Animations → play" button replays. Ctrl-C or SIGTERM ends the call (it returns
    normally) after stopping the server it started, so no server process or port is left behind.

    The page of the server started here (or of another loopkin server) has the HTML file's camera presets (``view``
    is the one it opens with; a button for each, and ``#view=NAME`` in its URL), labels and clock: the clock shows
    the trajectory time of the frame last sent, and the time of the page's animation once that is played. A plain
    ``meshcat-server`` shows the scene without them. With ``at`` (a trajectory time [s] in [t_0, t_N]) nothing is
    streamed and no browser waited for: the arms are placed at the key frame nearest ``at`` and the page opens
    paused at ``at`` as the HTML file does (its animation moved there; "Animations → play" plays on from there, and
    ``#t=SECONDS`` in its URL moves it). Other parameters as :func:`write_replay_html`.
    """
    import zmq

    meshcat = import_meshcat()
    motions, layout, tau = prepare_scene(arms, t, slowdown, offsets, fps)
    times = np.asarray(t, dtype=float)
    span = (float(times[0]), float(times[-1]))
    # seek: the page's animation is the playback (only when paused at ``at``: otherwise the stream moves the arms)
    config = overlay_settings(arms, layout, span, float(slowdown), view, at, seek=at is not None)
    shown = np.minimum(span[0] + tau / float(slowdown), span[1])  # [s] the trajectory time of each key frame
    server: ServerProcess | None = None
    window = None
    with _signals_stop():
        try:
            if zmq_url is None:
                server = ServerProcess.start()
                zmq_url, web_url = server.zmq_url, server.web_url
            else:
                web_url = ask_web_url(zmq_url)
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            window = vis.window
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(_SERVER_TIMEOUT * 1000))
            print(f"meshcat replay: open {web_url}  (Ctrl-C to stop)", flush=True)
            build_scene(vis, arms, motions, layout, config)
            if at is None:
                publish_time(vis, span[0])
            else:  # for a plain meshcat page; loopkin's page moves the animation to ``at`` itself
                nearest = int(np.argmin(np.abs(shown - at)))
                for motion, label in zip(motions, layout.labels, strict=True):
                    show_frame(vis, f"loopkin/{label}", motion, nearest)
                publish_time(vis, float(at))
            if open_browser:
                webbrowser.open(web_url, new=2)
            if at is None and wait_for_browser and server is not None:
                print("waiting for a browser to open the page ...", flush=True)
                _wait_for_browser(window, server)
            if at is None:
                _stream(vis, motions, layout, tau, shown)
            vis.set_animation(build_animation(motions, layout, tau, fps), play=False)
            if at is None:
                print(f"replayed {tau[-1]:.3f} s; the scene stays until Ctrl-C", flush=True)
            else:
                print(f"paused at t = {at:g} s; the scene stays until Ctrl-C", flush=True)
            while True:  # keep the scene; notice a server that dies meanwhile
                time.sleep(_SERVER_POLL)
                _server_died(server)
        except (KeyboardInterrupt, _Stop):
            pass
        except zmq.ZMQError as error:
            raise ServerError(
                f"zmq_url: the meshcat server at {zmq_url} stopped answering ({error}); restart it or leave zmq_url out"
            ) from None
        finally:
            if window is not None:
                window.zmq_socket.close(linger=0)
            if server is not None:
                server.stop()


#: How often a waiting live replay looks whether its meshcat server is still alive [s].
_SERVER_POLL = 0.2


def _server_died(server: ServerProcess | None) -> None:
    """Raise :class:`ServerError` when the server this replay started has exited."""
    if server is not None and server.proc.poll() is not None:
        raise ServerError(f"zmq_url: the meshcat server exited (status {server.proc.returncode}) while the replay "
                          "was running; start the replay again")  # fmt: skip


def _wait_for_browser(window: Any, server: ServerProcess | None = None) -> None:
    """Block until the server has a browser connected (meshcat's ``wait``, without its receive timeout), looking
    every :data:`_SERVER_POLL` s whether the server started here is still alive."""
    import zmq

    socket = window.zmq_socket
    socket.send(b"wait")
    while not socket.poll(int(_SERVER_POLL * 1000), zmq.POLLIN):
        _server_died(server)
    socket.recv()


def _stream(
    vis: Any, motions: Sequence[ReplayMotion], layout: ReplayLayout, tau: FloatArray, shown: FloatArray
) -> None:
    """Send the key frames at their playback times ``tau`` [s] in real time (a late frame is skipped rather than sent
    behind time), each followed by the trajectory time ``shown`` [s] it shows, for the page's clock."""
    start = time.monotonic()
    last = tau.size - 1
    for f in range(tau.size):
        delay = start + float(tau[f]) - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)
        elif f < last and start + float(tau[f + 1]) < time.monotonic():
            continue
        for motion, label in zip(motions, layout.labels, strict=True):
            show_frame(vis, f"loopkin/{label}", motion, f)
        publish_time(vis, float(shown[f]))
