"""Issue 23, a newcomer's first hour: the Panda runs out of the box, refusals end with a command that works, the
fit's infeasible rows speak in the limit's own units, and the text tables fit 100 columns."""

from __future__ import annotations

import json
import re
import shlex

import pytest

from cli_run import run, run_json

WIDTH = 100  # [characters] the widest line a table may print (issue 23)


def _backticked_command(text: str) -> list[str]:
    """The last `loopkin …` command quoted in ``text``, as argv without the program name."""
    commands = re.findall(r"`loopkin ([^`]+)`", text)
    assert commands, text
    return shlex.split(commands[-1])


def test_panda_solves_out_of_the_box(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "solve", "--arm", "panda", "--json")
    assert doc["passed"] and doc["arm"] == "panda", doc.get("error")


def test_arms_states_the_panda_defaults_and_the_fit_allows_them(capsys: pytest.CaptureFixture[str]) -> None:
    code, text, _ = run(capsys, "arms")
    assert code == 0
    (line,) = [line for line in text.splitlines() if line.strip().startswith("panda: --")]
    stated = dict(zip(*[iter(line.split(":", 1)[1].split())] * 2, strict=True))
    assert stated == {"--transition": "clothoid", "--vmax": "0.14"}, line
    # independent of the default: the fit with those options explicitly finds a faster feasible speed
    code, out, _ = run(capsys, "fit", "--arm", "panda", "--transition", "clothoid", "--json")
    fitted = json.loads(out)
    assert code == 0 and fitted["feasible"] and fitted["v_max"] >= float(stated["--vmax"]), fitted["v_max"]
    # and the defaults apply only where nothing is given: --transition none still refuses (jerk impulse)
    assert run(capsys, "solve", "--arm", "panda", "--transition", "none")[0] == 1


@pytest.mark.parametrize(
    "argv",
    [
        ("--transition", "none"),  # a jerk impulse: no speed works without clothoid transitions
        ("--vmax", "0.25"),
    ],  # an acceleration limit: the speed is too high
)
def test_a_refusal_ends_with_a_command_that_works(argv: tuple[str, ...], capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "solve", "--arm", "panda", *argv)
    assert code == 1 and len(err.strip().splitlines()) == 1, err
    assert err.rstrip().endswith("`"), err  # the line ends with the command
    command = _backticked_command(err)
    assert command[:3] == ["solve", "--arm", "panda"] and "--vmax" in command, command
    code, out, err = run(capsys, *command, "--json")
    assert code == 0 and json.loads(out)["passed"], err


def test_fit_infeasible_row_in_the_limits_own_units(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "fit", "--arm", "panda", "--transition", "none")
    assert code == 1
    header, row = out.splitlines()[:2]
    assert header.split()[:2] == ["arm", "v_max"], header
    code, limits, _ = run(capsys, "arms", "--limits", "panda", "--json")
    joint1 = next(j for j in json.loads(limits)["joints"] if j["joint"] == "panda_joint1")
    assert f"{joint1['jerk']:g} rad/s³" in row, row  # the limit, in its units, as `arms --limits` gives it
    assert "unbounded" in row and "335.86" not in row, row  # not the jump in q″ [1/m²] against rad/s³
    command = _backticked_command(out)  # the fix line: a command that runs
    assert "--transition" in command and run(capsys, *command)[0] == 0, command


def _widest(text: str) -> int:
    return max(len(line) for line in text.splitlines())


def test_arms_table_fits_and_keeps_the_limits_sources(capsys: pytest.CaptureFixture[str]) -> None:
    code, text, _ = run(capsys, "arms")
    assert code == 0 and _widest(text) <= WIDTH, _widest(text)
    records = {r["name"]: r for r in json.loads(run(capsys, "arms", "--json")[1])}
    flat = " ".join(text.split())
    for quantity in ("velocity", "effort"):  # the UR3's sources, unwrapped, are all there
        assert records["ur3"]["limits_source"][quantity] in flat, quantity
    for name, record in records.items():
        assert name in text and record["tool_frame"] in text


def test_compare_table_fits_and_verbose_has_every_joint_peak(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ("compare", "--arm", "ur5", "--samples", "200", "--strategies", "loop,stop")
    code, text, _ = run(capsys, *argv)
    assert code == 0 and _widest(text) <= WIDTH, _widest(text)
    assert "impulse in jerk" in text
    code, verbose, _ = run(capsys, *argv, "--verbose")
    assert code == 0 and _widest(verbose) <= WIDTH, _widest(verbose)
    rows = json.loads(run(capsys, *argv, "--json")[1])["rows"]
    lines = {tuple(line.split()[:4]): line.split()[4:7] for line in verbose.splitlines() if line.startswith("ur5 ")}
    for r in rows:  # each joint's peaks as --json has them (4 significant digits, 1e-3 relative)
        for joint, qdd in r["joint_acceleration"].items():
            cells = [float(c) for c in lines[(r["arm"], r["strategy"], r["speed"], joint)]]
            expected = [qdd, r["joint_jerk"][joint], r["torque"][joint]]
            assert cells == pytest.approx(expected, rel=1e-3, abs=1e-12), (joint, cells, expected)
