"""``loopkin plan``: plan the loop trajectory and print or write it."""

from __future__ import annotations

import argparse
import json
from typing import Any

from loopkin import api
from loopkin.cli.common import Parsers, budget_from_args, emit, plan_request
from loopkin.paths.polyline import PolylinePlan


def vec(p: Any) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"


def polyline_summary(plan: PolylinePlan) -> str:
    lines = [f"polyline plan: {len(plan.waypoints)} waypoints, {len(plan.corners)} corners, transition "
             f"{plan.options.transition}, v_max {plan.v_max:.6g} m/s"]  # fmt: skip
    for c in plan.corners:
        geo = c.geometry
        size = f"  R {geo['R']:.6g} m" if "R" in geo else ""
        size += f"  L {geo['clothoid_length']:.6g} m" if "clothoid_length" in geo else ""
        size += f"  misses it by {geo['miss']:.6g} m" if c.strategy == "blend" else ""
        times = ", ".join(f"{t:.6g}" for t in c.passages)
        lines.append(f"  {c.name} {c.strategy} at {vec(c.point)} m{size}; passes at t = {times} s")
    lines.append(f"  length {plan.length:.6g} m, t_e {plan.duration:.6g} s, {len(plan.path.pieces)} segments, "
                 f"acceleration jumps at {len(plan.acceleration_jumps)} joins")  # fmt: skip
    return "\n".join(lines)


def plan_summary(plan: Any) -> str:
    if isinstance(plan, PolylinePlan):
        return polyline_summary(plan)
    g, tm = plan.geometry, plan.timing

    lines = [
        "loop-corner plan",
        f"  B {vec(g.B)}  M {vec(g.M)}  E {vec(g.E)} m",
        f"  O1 {vec(g.O1)}  T1 {vec(g.T1)}  T2 {vec(g.T2)} m",
        f"  R {g.R:.6g} m  delta {g.delta:.6g} m  beta {g.beta:.6g} rad  beta_b {g.beta_b:.6g} rad",
        f"  lengths [m]: BM {g.ds_BM:.6g}  MT1 {g.ds_MT1:.6g}  arc {g.arc:.6g}  T2M {g.ds_T2M:.6g}"
        f"  ME {g.ds_ME:.6g}  total {g.total:.6g}",
        f"  times [s]: t_BM {tm.t_BM:.6g}  t_MT1 {tm.t_MT1:.6g}  t_A {tm.t_A:.6g}  t_T2M {tm.t_T2M:.6g}"
        f"  t_ME {tm.t_ME:.6g}",
        f"  p_BM {tm.p_BM:.6g} m/s^9  p_ME {tm.p_ME:.6g} m/s^9  tau {tm.tau:.6g} s",
        f"  t_e {tm.t_e:.6g} s; passes through M at t_M1 {tm.t_M1:.6g} s and t_M2 {tm.t_M2:.6g} s",
        f"  v_max {plan.v_max:.6g} m/s",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from loopkin.errors import InvalidInput
    from loopkin.output.files import STDOUT, write_output

    if args.csv == STDOUT and args.json:
        raise InvalidInput("csv", "the CSV and the JSON cannot both go to standard output", "--csv PATH with --json")
    result = api.plan(plan_request(args), budget=budget_from_args(args))
    where = None
    if args.csv is not None:
        where = write_output(args.csv, lambda h: h.writelines(result.csv_chunks()), parameter="csv",
                             overwrite=args.force)  # fmt: skip
    if args.json:
        emit(json.dumps(result.record()))
    elif args.csv != STDOUT:  # the CSV on stdout is the whole output
        emit(plan_summary(result.trajectory))
        emit(f"  {len(result.times)} samples at dt {args.dt:g} s" + (f", written to {where}" if where else ""))
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    plan = commands.add_parser("plan", parents=[parsers.plan], help="plan the loop trajectory (paper §2)")
    plan.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")
    plan.add_argument("--csv", metavar="PATH", help="write one row per sample to PATH (- for stdout)")
    plan.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    plan.set_defaults(run=run)
