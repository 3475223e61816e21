"""``loopkin arms``: every arm loopkin knows, with its DOF, tool frame, limits source and IK solvers."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin.cli.common import Parsers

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


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.output.records import text_table

    records = [api.arm_record(name) for name in api.registry_names()]
    if args.json:
        print(json.dumps(records))
    else:
        print(text_table(ARM_COLUMNS, rows(records)))
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    arms = commands.add_parser("arms", help="list every arm: DOF, tool frame, limits source, IK solvers")
    arms.add_argument("--json", action="store_true", help="print one JSON list of the arms' records")
    arms.set_defaults(run=run)
