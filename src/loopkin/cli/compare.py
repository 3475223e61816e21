"""``loopkin compare``: the corner strategies, each at its own fastest feasible speed and all at a common speed;
the loop's fastest speed and cycle time against its radius; with ``--speed-law fastest``, each strategy under both
speed laws (the paper's at its fastest feasible speed, the time-optimal one) beside each other."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from loopkin.cli.common import Parsers, arms_from_args, budget_from_args, solve_request
from loopkin.cli.fit import add_fit_options
from loopkin.cli.solve import add_speed_options, in_speed_words, speed_request
from loopkin.params import PARAMS

# The strategies' own options (--tolerance for blends, --clothoid-length / --jerk-max for the clothoid loop) are the
# plan options of issue 11; --corner, --corners and --transition are refused by loopkin.api.compare (its one rule):
# --strategies says which to compare.


def run(args: argparse.Namespace) -> int:
    from loopkin import api
    from loopkin.errors import InvalidInput
    from loopkin.output.compare_tables import compare_text, write_compare_csv
    from loopkin.output.feasibility_figures import fig_radius, fig_tradeoff
    from loopkin.output.files import OutputSet
    from loopkin.output.plots import DPI

    if args.transition is None:  # not the arm's own (ArmSpec.plan_defaults): each strategy is planned itself
        args = argparse.Namespace(**{**vars(args), "transition": "none"})
    arms = arms_from_args(args, csv_holds_one_arm=False)  # the table holds every arm
    request = replace(solve_request(args), speed=speed_request(args))
    try:
        answer = api.compare(
            request,
            strategies=args.strategies,
            radii=args.radii,
            sweep=args.radius_figure is not None,
            fit_samples=args.fit_samples,
            jerk_impulses=args.jerk_impulses,
            arms=arms,
            budget=budget_from_args(args),
        )
    except InvalidInput as error:
        if error.parameter == "radii" and args.radii is None:  # the sweep was asked for by --radius-figure
            raise InvalidInput("radius_figure", error.problem, "--strategies with loop") from None
        raise in_speed_words(error) from None
    result, sweeps, paper_radius = answer.comparison, answer.sweeps, answer.loop_radius
    laws = answer.laws if answer.speed is not None else None  # the table of both laws: --speed-law fastest only
    with OutputSet() as outputs:  # every file or none (a full disk on the second leaves no first)
        if args.csv is not None:
            outputs.add(args.csv, lambda h: write_compare_csv(h, result, laws), parameter="csv", overwrite=args.force)
        if args.figure is not None:
            figure = fig_tradeoff(result)
            outputs.add(
                args.figure,
                lambda h: figure.savefig(h, format="png", dpi=DPI),
                parameter="figure",
                overwrite=args.force,
                binary=True,
            )
        if args.radius_figure is not None:
            assert paper_radius is not None  # the sweep was made: a loop was planned
            radius = fig_radius(sweeps, paper_radius)
            outputs.add(
                args.radius_figure,
                lambda h: radius.savefig(h, format="png", dpi=DPI),
                parameter="radius_figure",
                overwrite=args.force,
                binary=True,
            )
    if args.json:
        print(json.dumps(answer.record()))
    else:
        from loopkin.output.records import text_table

        print(compare_text(result, verbose=args.verbose, laws=laws))
        if sweeps:
            rows: list[tuple[str, ...]] = [
                (s.arm, f"{r * 1e3:.3g}", f"{v:.4g}", f"{c:.4g}")
                for s in sweeps
                for r, v, c in zip(s.radius, s.v_max, s.cycle_time, strict=True)
            ]
            print(
                "\nfastest feasible speed and cycle time by loop radius:\n"
                + text_table(("arm", "R [mm]", "v_max [m/s]", "cycle [s]"), rows)
            )
        for what, path in (("CSV", args.csv), ("figure", args.figure), ("radius figure", args.radius_figure)):
            if path is not None:
                print(f"{what} written to {path}")
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    compare = commands.add_parser(
        "compare",
        parents=[parsers.plan, parsers.arm],
        help="corner strategies at their fastest feasible speed and at --vmax",
    )
    add_fit_options(compare)
    add_speed_options(compare)
    group = compare.add_argument_group("compare")
    PARAMS["strategies"].add_to(group)
    PARAMS["radii"].add_to(group)
    group.add_argument("--csv", type=Path, metavar="PATH", help="write the table as CSV")
    group.add_argument("--figure", type=Path, metavar="PNG", help="write cycle time vs corner deviation")
    group.add_argument("--radius-figure", type=Path, metavar="PNG", help="write v_max and cycle time vs loop radius")
    group.add_argument("--force", action="store_true", help="overwrite existing output files")
    compare.add_argument("--json", action="store_true", help="print one JSON object")
    compare.add_argument("--verbose", action="store_true", help="also the joint peaks, one row per joint")
    compare.set_defaults(run=run)
