"""``loopkin place``: the base position and yaw that maximise the fastest feasible speed (or manipulability)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin.cli.common import Parsers, arms_from_args, solve_request
from loopkin.params import PARAMS


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.output.feasibility import place_text

    arms_from_args(args)  # checks --arm/--base/--limits/--urdf/--home/--hold, in the CLI's words, and that they load
    results = api.place(
        solve_request(args),
        objective=args.objective,
        reach=args.reach,
        yaw_range=args.yaw_range,
        seed=args.seed,
        maxiter=args.maxiter,
        popsize=args.popsize,
    )
    if args.json:
        records = [r.record() for r in results]
        print(json.dumps(records if args.arm == "all" and args.urdf is None else records[0]))
    else:
        print(place_text(results))
    return 0 if all(r.best[0].score > 0 for r in results) else 1


def register(commands: Any, parsers: Parsers) -> None:
    place = commands.add_parser(
        "place", parents=[parsers.plan, parsers.arm], help="base placement that maximises the fastest feasible speed"
    )
    group = place.add_argument_group("search")
    for name in ("objective", "reach", "yaw_range", "seed", "maxiter", "popsize"):
        PARAMS[name].add_to(group)
    place.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    place.set_defaults(run=run)
