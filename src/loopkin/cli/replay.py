"""``loopkin replay``: the motion in meshcat, live on loopback or as a self-contained HTML file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from loopkin.cli.common import Parsers, emit, parse_number
from loopkin.cli.solve import add_speed_options, solve_with_speed
from loopkin.params import PARAMS


def run(args: argparse.Namespace) -> int:
    from loopkin.api.solve import replay_motion
    from loopkin.errors import InvalidInput
    from loopkin.output.replay import serve_live, write_replay_html

    if args.html is None and args.force:
        raise InvalidInput("force", "--force only applies to --html", "--force together with --html PATH")
    result = solve_with_speed(args, validate=False)  # the replay shows the motion only: no cross-checks
    arms, t = replay_motion(result)  # one clock (the fastest law: each arm's own duration)
    if args.html is not None:
        path = write_replay_html(
            arms, t, args.html, slowdown=args.slowdown, overwrite=args.force, view=args.view, at=args.at
        )
        emit(f"replay written to {path}")
    else:
        serve_live(arms, t, slowdown=args.slowdown, zmq_url=args.zmq_url, view=args.view, at=args.at)
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    replay = commands.add_parser("replay", parents=[parsers.plan, parsers.arm], help="replay the motion in meshcat")
    replay.add_argument("--html", type=Path, metavar="PATH", help="write a self-contained HTML file instead")
    PARAMS["slowdown"].add_to(replay)
    replay.add_argument(
        "--view",
        default="scene",
        metavar="NAME",
        help="camera preset shown first: scene or loop-<arm> (a button for each)",
    )
    replay.add_argument(
        "--at",
        type=parse_number,
        default=None,
        metavar="S",
        help="open the page paused at trajectory time S [s] (or #t=S in its URL); live: nothing "
        "is streamed, the page opens paused there",
    )
    replay.add_argument("--zmq-url", metavar="URL", help="use a running meshcat server (tcp://127.0.0.1:6000)")
    replay.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    add_speed_options(replay)
    replay.set_defaults(run=run)
