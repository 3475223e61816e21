"""The 3-point loop on the path machinery reproduces main's output byte for byte (issue 11).

Two references, both made by main's code before the path rewrite: golden files of ``loopkin plan --json --csv``
(tests/golden, written by tests/golden/make_golden.py at commit 3530b4a) and a frozen copy of main's planner
(tests/legacy_loop.py), compared on random 3-D corners.
"""

import io
import json
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import legacy_loop
from loopkin.cli import main
from loopkin.output.records import PLAN_CSV_HEADER, plan_record, write_plan_csv, write_table
from loopkin.trajectory import plan_loop
from strategies import corners

GOLDEN = Path(__file__).parent / "golden"
sys.path.insert(0, str(GOLDEN))
from make_golden import CASES  # noqa: E402


@pytest.mark.parametrize(("name", "options"), CASES, ids=[c[0] for c in CASES])
def test_plan_json_and_csv_are_byte_identical_to_main(name, options, tmp_path, capsys):
    csv = tmp_path / "plan.csv"
    assert main(["plan", "--json", "--csv", str(csv), *options]) == 0
    assert capsys.readouterr().out == (GOLDEN / f"{name}.json").read_text()
    assert csv.read_bytes() == (GOLDEN / f"{name}.csv").read_bytes()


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
    old, new = legacy_loop.plan_loop(B, M, E, v_max=v_max, **kwargs), plan_loop(B, M, E, v_max=v_max, **kwargs)
    assert json.dumps(plan_record(new)) == json.dumps(plan_record(old))
    dt = old.timing.t_e / 400  # ~400 samples, every segment hit
    handle = io.StringIO()
    write_plan_csv(handle, new.sample_uniform(dt))
    assert handle.getvalue() == legacy_csv(old, dt)
