"""The 3-point loop on the path machinery reproduces main's output (issue 11).

Two references, both made by main's code before the path rewrite: a frozen copy of main's planner
(tests/legacy_loop.py), run here and compared byte for byte on the golden cases and on random 3-D corners; and golden
files of ``loopkin plan --json --csv`` (tests/golden, written by tests/golden/make_golden.py at commit 3530b4a on
an Intel Xeon), compared number by number.

Why not the golden files byte for byte: numpy picks its sin/cos/exp kernels by CPU (on the AMD EPYC of 2026-12-21,
AVX512_ICL), so the same code prints some numbers one digit apart in the 15th significant figure on another
machine. There the frozen planner differs from the golden files exactly as the new one does (checked: the paper's
CSV from legacy_loop.py and from the new planner are identical there, and both differ from tests/golden/paper.csv in
65 of 815 rows). Measured there, the largest difference: 1.3e-14 of a CSV column's largest magnitude, 1.0e-14
relative in the JSON (corner4's ``timing.tau``); the tolerance is 1e-13 of each.
"""

import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import legacy_loop
from cli_run import run_json
from loopkin.output.records import PLAN_CSV_HEADER, plan_record, write_plan_csv, write_table
from loopkin.trajectory import loop_record, plan_loop
from paper_corner import VMAX
from strategies import corners

GOLDEN = Path(__file__).parent / "golden"
sys.path.insert(0, str(GOLDEN))
from make_golden import CASES  # noqa: E402

#: Golden numbers: the largest difference allowed, relative to the number (JSON) or to its CSV column's largest |value|.
GOLDEN_RTOL = 1e-13


def _leaves(doc, path=""):
    """(path, value) of every number, string and flag in a JSON document, in order."""
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from _leaves(value, f"{path}.{key}")
    elif isinstance(doc, list):
        for k, value in enumerate(doc):
            yield from _leaves(value, f"{path}[{k}]")
    else:
        yield path, doc


def _table(text):
    """The header, the segment column and the numbers (N, 13) of a plan CSV."""
    header, *rows = (line.split(",") for line in text.splitlines())
    numbers = np.array([[float(v) for k, v in enumerate(r) if k != 1] for r in rows])
    return header, [r[1] for r in rows], numbers


@pytest.mark.parametrize(("name", "options"), CASES, ids=[c[0] for c in CASES])
def test_plan_json_and_csv_match_main_golden_files(name, options, tmp_path, capsys):
    csv = tmp_path / "plan.csv"
    new = list(_leaves(run_json(capsys, "plan", "--json", "--csv", str(csv), *options)))
    old = list(_leaves(json.loads((GOLDEN / f"{name}.json").read_text())))
    assert [p for p, _ in new] == [p for p, _ in old]  # the same keys, in the same order
    for (path, a), (_, b) in zip(new, old, strict=True):
        if isinstance(b, float):
            assert a == pytest.approx(b, rel=GOLDEN_RTOL, abs=0), path
        else:
            assert a == b and type(a) is type(b), path
    (h1, s1, x1), (h2, s2, x2) = _table(csv.read_text()), _table((GOLDEN / f"{name}.csv").read_text())
    assert h1 == h2 and s1 == s2 and x1.shape == x2.shape
    scale = np.abs(x2).max(axis=0)
    assert (np.abs(x1 - x2) <= GOLDEN_RTOL * scale).all(), np.abs(x1 - x2).max(axis=0) / np.maximum(scale, 1e-300)


@pytest.mark.parametrize(("name", "options"), CASES, ids=[c[0] for c in CASES])
def test_plan_json_and_csv_are_byte_identical_to_the_frozen_planner(name, options, tmp_path, capsys):
    """The golden cases, planned by main's frozen planner on this machine: the CLI's files byte for byte."""
    csv = tmp_path / "plan.csv"
    doc = run_json(capsys, "plan", "--json", "--csv", str(csv), *options)
    g = doc["geometry"]  # the corner points and loop size as planned (JSON floats read back exactly)
    size = {"radius": g["R"]} if "--radius" in options else {"delta": g["delta"]}
    old = legacy_loop.plan_loop(g["B"], g["M"], g["E"], v_max=_option(options, "--vmax", VMAX), **size)
    assert json.dumps(loop_record(old.geometry, old.timing)) == json.dumps(doc)  # main's planner, main's record
    assert csv.read_text() == legacy_csv(old, _option(options, "--dt", 0.001))


def _option(options, flag, default):
    """The number after ``flag`` in the golden case's ``options``, or ``default``."""
    return float(options[options.index(flag) + 1]) if flag in options else default


def legacy_csv(plan, dt):
    s = plan.sample_uniform(dt)
    handle = io.StringIO()
    columns = [s.t, *s.position.T, *s.velocity.T, *s.acceleration.T, *s.jerk.T]
    write_table(handle, PLAN_CSV_HEADER, columns, segment=s.segment)
    return handle.getvalue()


@settings(max_examples=40)
@given(corners(), st.floats(0.01, 5.0), st.floats(1e-3, 0.5), st.booleans())
def test_random_corners_are_byte_identical_to_main(corner, v_max, size, by_radius):
    B, M, E = corner
    kwargs = {"radius" if by_radius else "delta": size}
    old, new = legacy_loop.plan_loop(B, M, E, v_max=v_max, **kwargs), plan_loop(B, M, E, vmax=v_max, **kwargs)
    assert json.dumps(plan_record(new)) == json.dumps(loop_record(old.geometry, old.timing))
    dt = old.timing.t_e / 400  # ~400 samples, every segment hit
    handle = io.StringIO()
    write_plan_csv(handle, new.sample_uniform(dt))
    assert handle.getvalue() == legacy_csv(old, dt)
