"""``loopkin place``: the base position and yaw that maximise the fastest feasible speed (or manipulability)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin.cli.common import Parsers, arms_from_args, parse_number, parse_whole, solve_request


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.output.feasibility import place_text

    arms_from_args(args)  # checks --arm/--base/--limits/--urdf/--home/--hold, in the CLI's words, and that they load
    results = api.place(solve_request(args), objective=args.objective, reach=args.reach, yaw_range=args.yaw_range,
                        seed=args.seed, maxiter=args.maxiter, popsize=args.popsize)  # fmt: skip
    if args.json:
        records = [r.record() for r in results]
        print(json.dumps(records if args.arm == "all" and args.urdf is None else records[0]))
    else:
        print(place_text(results))
    return 0 if all(r.best[0].score > 0 for r in results) else 1


def _count(text: str) -> int:
    return parse_whole(text, 1, 1000)


def register(commands: Any, parsers: Parsers) -> None:
    place = commands.add_parser("place", parents=[parsers.plan, parsers.arm],
                                help="base placement that maximises the fastest feasible speed")  # fmt: skip
    group = place.add_argument_group("search")
    group.add_argument("--objective", choices=("vmax", "manipulability"), default="vmax",
                       help="maximise the fastest feasible v_max (default) or the smallest manipulability")  # fmt: skip
    group.add_argument("--reach", type=parse_number, default=0.15, metavar="D",
                       help="search x, y, z within D m of --base or the default base (default 0.15)")  # fmt: skip
    group.add_argument("--yaw-range", type=parse_number, default=1.5707963267948966, metavar="A",
                       help="search yaw within A rad of the base's (default pi/2)")  # fmt: skip
    group.add_argument("--seed", type=int, default=0, help="seed of the differential evolution (default 0)")
    group.add_argument("--maxiter", type=_count, default=12, metavar="N", help="generations (default 12)")
    group.add_argument("--popsize", type=_count, default=6, metavar="K", help="population per dimension (default 6)")
    place.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    place.set_defaults(run=run)
