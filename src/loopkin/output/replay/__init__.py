"""Replay a joint trajectory in meshcat: a self-contained HTML file, or a live server on the loopback address.

The scene holds, for each arm, its URDF visuals, the planned tool path (a line), spheres at the corner points B, M,
E, T1, T2, O1 and a sphere riding on the tool frame. Several arms stand side by side along the world x axis, each
following its own copy of the path. meshcat is imported lazily, only by the functions that need it.

meshcat's camera always orbits the world origin, so the scene under ``/meshcat`` (and meshcat's grid and axes) is
shifted by ``-centre``, the middle of the paths: the camera then looks (and zooms) there, frames every arm, and the
grid and axes still mark the world's ``z = 0`` plane and origin.

The package follows the pipeline: :mod:`.motion` (the arms and their motion, no meshcat), :mod:`.scene` (the
meshcat scene and animation), :mod:`.page` (the page both replays show: meshcat's viewer and loopkin's overlay of
camera presets, labels and clock), :mod:`.html` (the self-contained page), :mod:`.server` (the meshcat server on
the loopback address) and :mod:`.live` (the live replay streamed to it).
"""

from loopkin.output.replay.html import replay_html, write_replay_html
from loopkin.output.replay.live import serve_live
from loopkin.output.replay.motion import (
    DEFAULT_FPS,
    DEFAULT_SPACING,
    LOOPBACK,
    MARKER_COLOURS,
    MARKER_NAMES,
    MAX_FRAMES,
    PATH_COLOUR,
    TOOL_COLOUR,
    ReplayArm,
    replay_arms,
)
from loopkin.output.replay.scene import SceneRecorder
from loopkin.output.replay.server import ServerProcess, ask_web_url, run_loopback_server

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_SPACING",
    "LOOPBACK",
    "MARKER_COLOURS",
    "MARKER_NAMES",
    "MAX_FRAMES",
    "PATH_COLOUR",
    "TOOL_COLOUR",
    "ReplayArm",
    "SceneRecorder",
    "ServerProcess",
    "ask_web_url",
    "replay_arms",
    "replay_html",
    "run_loopback_server",
    "serve_live",
    "write_replay_html",
]
