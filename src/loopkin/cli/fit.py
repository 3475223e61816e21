"""``loopkin fit``: the fastest feasible loop speed of one arm or all three (closed form in v, refined)."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from typing import Any

from loopkin.cli.common import Parsers, arms_from_args, budget_from_args, solve_request
from loopkin.cli.solve import add_speed_options, in_speed_words, speed_request
from loopkin.errors import InvalidInput
from loopkin.params import PARAMS


def add_fit_options(parser: Any) -> None:
    """The options of the speed fit, shared by fit and compare (``--fit-samples``, old spelling ``--samples``)."""
    group = parser.add_argument_group("fit")
    PARAMS["fit_samples"].add_to(group)
    PARAMS["jerk_impulses"].add_to(group)


def fastest_text(fits: Any) -> str:
    """One paragraph per arm of ``fit --speed-law fastest``: the cycle time and where each limit binds."""
    blocks = []
    for f in fits:
        lines = [f"{f.arm}: fastest law, cycle time {f.cycle_time:.6g} s, peak tool speed {f.tool_speed:.6g} m/s"]
        for b in f.binding:
            where = ", ".join(f"{lo:.4g}-{hi:.4g} m" for lo, hi in b["stretches"])
            what = b["quantity"] if b["joint"] == "tool" else f"{b['joint']} {b['quantity']}"  # not "tool tool speed"
            lines.append(f"  {what} (limit {b['limit']:g}) binds at s = {where}")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.output.feasibility import fit_text

    arms = arms_from_args(args)  # the arm options checked in the CLI's words
    request = replace(solve_request(args), speed=speed_request(args))
    try:
        fits = api.fit(
            request,
            fit_samples=args.fit_samples,
            jerk_impulses=args.jerk_impulses,
            arms=arms,
            budget=budget_from_args(args),
        )
    except InvalidInput as error:
        raise in_speed_words(error) from None
    if args.json:
        records = [f.record() for f in fits]
        print(json.dumps(records if args.arm == "all" and args.urdf is None else records[0]))
    elif request.speed.speed_law != "paper":
        print(fastest_text(fits))
    else:
        units = {
            (arm.name, joint): f"{'rad' if revolute else 'm'}/s³"
            for arm in arms
            for joint, revolute in zip(arm.spec.joint_names, arm.spec.revolute, strict=True)
        }
        print(fit_text(fits, units, _advice(args, fits)))
    return 0 if all(f.feasible for f in fits) else 1


def _advice(args: argparse.Namespace, fits: list[Any]) -> dict[str, str]:
    """Per infeasible registry arm, the options that make it feasible and the speed they allow (computed by
    :func:`loopkin.cli.advice.working_options`), as a line of the report."""
    from loopkin.cli.advice import working_options

    out: dict[str, str] = {}
    for f in fits:
        if f.feasible or args.urdf is not None:
            continue
        working = working_options(args, f.arm)
        if working is not None:
            changed = " ".join(f"{flag} {value}" for flag, value in working.options[:-1])
            out[f.arm] = (
                f"fix: with {changed} the fastest feasible speed is {working.fitted:.7g} m/s: "
                f"`{working.command('solve')}` runs"
            )
    return out


def register(commands: Any, parsers: Parsers) -> None:
    fit = commands.add_parser(
        "fit",
        parents=[parsers.plan, parsers.arm],
        help="fastest feasible v_max: which joint and limit bind it, utilisation",
    )
    add_fit_options(fit)
    add_speed_options(fit)
    fit.add_argument("--json", action="store_true", help="print one JSON object (a list for --arm all)")
    fit.set_defaults(run=run)
