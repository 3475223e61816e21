"""``loopkin arms``: every arm loopkin knows, with its DOF, tool frame, limits source and IK solvers;
``loopkin arms --limits NAME``: one arm's joint-limits table."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin.cli.common import ARM_CHOICES, Parsers
from loopkin.params import ALL_ARMS, ARM_ALIASES, arm_name

ARM_COLUMNS = ("arm", "source", "dof", "tool frame", "ik", "orientation", "limits", "locked")


def rows(records: list[dict[str, Any]]) -> list[tuple[str, ...]]:
    """One row of :data:`ARM_COLUMNS` per arm record (:func:`loopkin.api.arm_record`)."""

    def limits(r: dict[str, Any]) -> str:
        sources = r["limits_source"]
        return ", ".join(f"{k}: {v}" for k, v in sources.items() if k in ("position", "velocity", "effort"))

    return [
        (r["name"], r["source"], str(r["dof"]), r["tool_frame"], "+".join(r["ik"]), r["default_orientation"],
         limits(r), ", ".join(f"{k}={v:g}" for k, v in r["locked"].items()) or "-")
        for r in records
    ]  # fmt: skip


LIMIT_COLUMNS = ("joint", "lower", "upper", "velocity", "acceleration", "jerk", "effort", "units")


def limit_rows(table: dict[str, Any]) -> list[tuple[str, ...]]:
    """One row of :data:`LIMIT_COLUMNS` per joint of a limits table (:func:`loopkin.api.limits_table`)."""

    def cell(value: float | None) -> str:
        return "-" if value is None else f"{value:g}"

    return [
        (r["joint"], *(cell(r[k]) for k in LIMIT_COLUMNS[1:-1]),
         " ".join(dict.fromkeys(r["units"][q] for q in ("position", "velocity", "acceleration", "jerk", "effort"))))
        for r in table["joints"]
    ]  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.output.records import text_table

    if args.limits is not None:
        table = api.limits_table(args.limits)
        if args.json:
            print(json.dumps(table))
        else:
            sources = "\n".join(f"  {q}: {s or 'not known'}" for q, s in table["sources"].items())
            print(f"{text_table(LIMIT_COLUMNS, limit_rows(table))}\n(-: no limit known)\nsources:\n{sources}")
        return 0
    records = [api.arm_record(name) for name in api.registry_names()]
    if args.json:
        print(json.dumps(records))
    else:
        print(text_table(ARM_COLUMNS, rows(records)))
        print("aliases: " + ", ".join(f"{alias} = {name}" for alias, name in ARM_ALIASES.items()))
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    arms = commands.add_parser("arms", help="list every arm: DOF, tool frame, limits source, IK solvers")
    arms.add_argument("--json", action="store_true", help="print one JSON list of the arms' records (with --limits: "
                      "the limits table as one JSON object)")  # fmt: skip
    arms.add_argument("--limits", metavar="ARM", type=arm_name, choices=[a for a in ARM_CHOICES if a != ALL_ARMS],
                      help="the joint-limits table of one arm: position, velocity, acceleration, jerk, effort and "
                      "where each comes from")  # fmt: skip
    arms.set_defaults(run=run)
