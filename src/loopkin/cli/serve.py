"""``loopkin serve``: the HTTP/JSON API (``loopkin.service``) on loopback, until Ctrl-C or SIGTERM (status 130,
with one worker or several: the connections drained first)."""

from __future__ import annotations

import argparse
from typing import Any

from loopkin.cli.common import Parsers, parse_number, parse_whole
from loopkin.service.run import DEFAULT_REQUEST_TIMEOUT
from loopkin.service.security import DEFAULT_CPU_SECONDS, TOKEN_VARIABLE


def run(args: argparse.Namespace) -> int:
    from loopkin.service.run import serve
    from loopkin.service.security import read_token

    serve(args.host, args.port, args.workers, request_timeout=args.request_timeout, token=read_token(args.token_file),
          cpu_seconds=args.cpu_limit, allow_hosts=args.allow_host)  # fmt: skip
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    serve = commands.add_parser("serve", help="serve the HTTP/JSON API (plan, solve, replay) on loopback")
    serve.add_argument("--host", default="127.0.0.1", metavar="ADDR",
                       help="address to listen on (default 127.0.0.1; any other address needs a token: "
                       "--token-file)")  # fmt: skip
    serve.add_argument("--port", type=parse_whole, default=8000, metavar="PORT", help="TCP port (default 8000; 0: any)")
    serve.add_argument("--workers", type=parse_whole, default=1, metavar="N", help="worker processes (default 1)")
    serve.add_argument("--request-timeout", type=parse_number, default=DEFAULT_REQUEST_TIMEOUT, metavar="S",
                       help="seconds a client has to send each whole request, headers and body (a slower one gets "
                       "408 and is disconnected), and to read on while its response waits to be sent (one that "
                       f"does not is disconnected) (default {DEFAULT_REQUEST_TIMEOUT:g})")  # fmt: skip
    serve.add_argument("--token-file", metavar="PATH",
                       help="a file whose first line is the bearer token every operation needs (Authorization: "
                       f"Bearer TOKEN; at least 16 characters); default: the environment variable {TOKEN_VARIABLE}, "
                       "else none. Required when --host is not loopback")  # fmt: skip
    serve.add_argument("--cpu-limit", type=parse_number, default=DEFAULT_CPU_SECONDS, metavar="S",
                       help="CPU seconds one request's work may use; a request that needs more is stopped and "
                       f"answered 422 (default {DEFAULT_CPU_SECONDS:g})")  # fmt: skip
    serve.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                       help="a Host header to answer besides localhost, 127.0.0.1, [::1] and the bound address "
                       "(name, or name:port; repeatable), e.g. the name of a reverse proxy")  # fmt: skip
    serve.set_defaults(run=run)
