"""``loopkin arms``: every arm loopkin knows, with its DOF, tool frame, limits source and IK solvers;
``loopkin arms --limits NAME``: one arm's joint-limits table."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin.cli.common import ARM_CHOICES, Parsers
from loopkin.params import ALL_ARMS, ARM_ALIASES, arm_name

ARM_COLUMNS = ("arm", "source", "dof", "tool frame", "ik", "orientation")
#: Width of ``loopkin arms``'s text [characters]: the notes under the table wrap to it.
WIDTH = 100
#: The limit quantities named in the notes, and the ones the URDF gives (not repeated per arm when it does).
QUANTITIES = ("position", "velocity", "acceleration", "jerk", "effort")
URDF_QUANTITIES = ("position", "velocity", "effort")


def rows(records: list[dict[str, Any]]) -> list[tuple[str, ...]]:
    """One row of :data:`ARM_COLUMNS` per arm record (:func:`loopkin.api.arm_record`); the long texts (limits
    sources, locked joints, the arm's own defaults) are in :func:`notes`."""
    return [
        (r["name"], r["source"], str(r["dof"]), r["tool_frame"], "+".join(r["ik"]), r["default_orientation"])
        for r in records
    ]


def _limited(record: dict[str, Any], quantity: str) -> bool:
    bounds = record["limits"]
    values = bounds["position_lower"] + bounds["position_upper"] if quantity == "position" else bounds[quantity]
    return any(v is not None for v in values)


def notes(records: list[dict[str, Any]], plan_defaults: dict[str, dict[str, Any]]) -> list[str]:
    """The notes under ``loopkin arms``'s table, each wrapped to :data:`WIDTH`: where each arm's limits come from
    (beyond the URDF's position, velocity and effort), its locked joints, and the path options it runs with where
    the user gives none (``plan_defaults``: arm → option → value, :attr:`loopkin.arms.base.ArmSpec.plan_defaults`)."""
    import textwrap

    def wrap(text: str) -> str:
        return textwrap.fill(text, WIDTH, initial_indent="  ", subsequent_indent="    ", break_on_hyphens=False)

    sources = []
    for r in records:
        named = [
            f"{q}: {r['limits_source'][q]}"
            for q in QUANTITIES
            if _limited(r, q) and (q not in URDF_QUANTITIES or r["limits_source"].get(q) != "URDF")
        ]
        if named:
            sources.append(wrap(f"{r['name']}: " + "; ".join(named)))
    locked = [
        f"{r['name']}: " + ", ".join(f"{k}={v:g}" for k, v in r["locked"].items()) for r in records if r["locked"]
    ]
    defaults = [
        f"{name}: " + " ".join(f"--{k} {v}" for k, v in sorted(own.items()))
        for name, own in plan_defaults.items()
        if own
    ]
    out = [
        textwrap.fill(
            "limits: position, velocity and effort from the URDF, acceleration and jerk not limited, "
            "unless stated here (the values: `loopkin arms --limits ARM`):",
            WIDTH,
        ),
        *sources,
    ]
    if locked:
        out += ["locked joints (removed from the model, fixed at these values):", wrap("; ".join(locked))]
    if defaults:
        out += [
            "path options these arms run with unless you give them (the paper's speed or corner exceeds limits):",
            *(wrap(d) for d in defaults),
        ]
    return out


LIMIT_COLUMNS = ("joint", "lower", "upper", "velocity", "acceleration", "jerk", "effort", "units")


def limit_rows(table: dict[str, Any]) -> list[tuple[str, ...]]:
    """One row of :data:`LIMIT_COLUMNS` per joint of a limits table (:func:`loopkin.api.limits_table`)."""

    def cell(value: float | None) -> str:
        return "-" if value is None else f"{value:g}"

    return [
        (
            r["joint"],
            *(cell(r[k]) for k in LIMIT_COLUMNS[1:-1]),
            " ".join(dict.fromkeys(r["units"][q] for q in ("position", "velocity", "acceleration", "jerk", "effort"))),
        )
        for r in table["joints"]
    ]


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
        import textwrap

        from loopkin.robots import arm_spec

        own = {name: dict(arm_spec(name).plan_defaults) for name in api.registry_names()}
        aliases = "aliases: " + ", ".join(f"{alias} = {name}" for alias, name in ARM_ALIASES.items())
        print(
            "\n".join([text_table(ARM_COLUMNS, rows(records)), textwrap.fill(aliases, WIDTH), "", *notes(records, own)])
        )
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    arms = commands.add_parser("arms", help="list every arm: DOF, tool frame, limits source, IK solvers")
    arms.add_argument(
        "--json",
        action="store_true",
        help="print one JSON list of the arms' records (with --limits: the limits table as one JSON object)",
    )
    arms.add_argument(
        "--limits",
        metavar="ARM",
        type=arm_name,
        choices=[a for a in ARM_CHOICES if a != ALL_ARMS],
        help="the joint-limits table of one arm: position, velocity, acceleration, jerk, effort and "
        "where each comes from",
    )
    arms.set_defaults(run=run)
