"""``loopkin serve``: the HTTP/JSON API (``loopkin.service``) on loopback, until Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
from typing import Any

from loopkin.cli.common import Parsers, parse_number, parse_whole
from loopkin.service.run import DEFAULT_REQUEST_TIMEOUT


def run(args: argparse.Namespace) -> int:
    from loopkin.service.run import serve

    serve(args.host, args.port, args.workers, request_timeout=args.request_timeout)
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    serve = commands.add_parser("serve", help="serve the HTTP/JSON API (plan, solve, replay) on loopback")
    serve.add_argument("--host", default="127.0.0.1", metavar="ADDR",
                       help="address to listen on (default 127.0.0.1; the API has no authentication)")  # fmt: skip
    serve.add_argument("--port", type=parse_whole, default=8000, metavar="PORT", help="TCP port (default 8000; 0: any)")
    serve.add_argument("--workers", type=parse_whole, default=1, metavar="N", help="worker processes (default 1)")
    serve.add_argument("--request-timeout", type=parse_number, default=DEFAULT_REQUEST_TIMEOUT, metavar="S",
                       help="seconds a client has to send each whole request, headers and body (a slower one gets "
                       "408 and is disconnected), and to read on while its response waits to be sent (one that "
                       f"does not is disconnected) (default {DEFAULT_REQUEST_TIMEOUT:g})")  # fmt: skip
    serve.set_defaults(run=run)
