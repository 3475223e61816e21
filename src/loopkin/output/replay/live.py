"""The live replay: the motion streamed in real time to a meshcat server (the one
:mod:`loopkin.output.replay.server` starts on the loopback address, or one the user gives), then the scene kept until
Ctrl-C or SIGTERM, with no server process or port left behind."""

from __future__ import annotations

import contextlib
import io
import signal
import threading
import time
import webbrowser
from collections.abc import Iterator, Sequence
from types import FrameType
from typing import Any

import numpy as np

from loopkin.errors import ServerError
from loopkin.inputs import FloatArray
from loopkin.output.replay.motion import DEFAULT_FPS, ReplayArm, ReplayLayout, ReplayMotion
from loopkin.output.replay.scene import (
    build_animation,
    build_scene,
    import_meshcat,
    overlay_settings,
    prepare_scene,
    publish_time,
    show_frame,
)
from loopkin.output.replay.server import SERVER_TIMEOUT, ServerProcess, ask_web_url

#: How often a waiting live replay looks whether its meshcat server is still alive [s].
_SERVER_POLL = 0.2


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

    Without ``zmq_url`` a meshcat server is started on 127.0.0.1 only (see
    :func:`~loopkin.output.replay.server.run_loopback_server`); with it, the server at that ZMQ URL is used (and left
    running). Prints the web URL; with ``wait_for_browser`` the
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
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(SERVER_TIMEOUT * 1000))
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


def _server_died(server: ServerProcess | None) -> None:
    """Raise :class:`ServerError` when the server this replay started has exited."""
    if server is not None and server.proc.poll() is not None:
        raise ServerError(
            f"zmq_url: the meshcat server exited (status {server.proc.returncode}) while the replay "
            "was running; start the replay again"
        )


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
