"""``loopkin serve``: the HTTP/JSON API (``loopkin.service``) on loopback, until Ctrl-C or SIGTERM (status 130,
with one worker or several: the connections drained first)."""

from __future__ import annotations

import argparse
from typing import Any

from loopkin.cli.common import Parsers
from loopkin.params.serve import SERVE_ROWS


def run(args: argparse.Namespace) -> int:
    from loopkin.service.run import serve
    from loopkin.service.security import read_token

    serve(
        args.host,
        args.port,
        args.workers,
        request_timeout=args.request_timeout,
        token=read_token(args.token_file),
        cpu_seconds=args.cpu_limit,
        allow_hosts=args.allow_host,
    )
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    serve = commands.add_parser("serve", help="serve the HTTP/JSON API (plan, solve, replay) on loopback")
    for row in SERVE_ROWS:  # the options' rows: loopkin.params.serve
        row.add_to(serve)
    serve.set_defaults(run=run)
