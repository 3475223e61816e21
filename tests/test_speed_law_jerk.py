"""The jerk-limited ``fastest`` law with a held corner speed and a tool speed bound (issue 24).

What is checked, and against what:

- ``corner_speed`` V with ``corner_hold`` D on the Panda (its own jerk table) with clothoid transitions: the tool
  speed composed from the path and the law is V to 1e-9 m/s on both held stretches; every limit (velocity,
  acceleration, jerk, effort) holds at 20 µs steps to 1e-9 relative; s̈ is continuous at every node, the motion
  starts and ends at rest with zero acceleration; the cycle is not shorter than the jerk-free law's under the same
  hold (a second algorithm, with fewer limits);
- the same request through ``solve``: every cross-check and the limit check pass, the solved tool's speed on the
  held stretches is V (1e-9), and joint jerk by differences of the solved q̈ stays within the table;
- ``tool_speed_max``: the composed tool speed stays below it (1e-9 relative) and reaches it (1e-3);
- infeasible corner speeds are one line naming ``corner_speed`` and the binding joint and limit, exit 2 (HTTP 422).

Why V = 0.1 m/s, D = 0.01 m on the Panda with clothoids: the brief's values; they are feasible (the Panda runs the
paper's corner through its loop with clothoids, and 0.1 m/s is well under the 0.81 m/s its joint 1 velocity allows
at M); 50 m/s is refused by its velocity limits.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from cli_run import run as cli  # the in-process CLI runner beside the tests
from loopkin import api
from loopkin.errors import InvalidInput
from loopkin.output.speed_law_tables import law_binds
from loopkin.paths.polyline import PolylinePlan, plan_polyline
from loopkin.robots import Arm, load_arm
from loopkin.speedlaw import SmoothLaw, SpeedLawInfeasible, cartesian, fastest, fastest_jerk, held_stretches, jerk_use
from loopkin.speedlaw.jerk_check import ACTIVE, POWERS, JerkUse, check_times

#: The paper's corner B, M, E [m].
CORNER = [[0.5, 0.5, 1.0], [0.54, 0.53, 1.0], [0.54, 0.5, 1.0]]
V, D = 0.1, 0.01
#: Grid of the laws solved here directly (the API's default is 300).
GRID = 100
#: Relative slack of a limit: the law holds every limit strictly below it.
EXCESS = 1e-9


@pytest.fixture(scope="module")
def panda() -> Arm:
    return load_arm("panda")


@pytest.fixture(scope="module")
def clothoid() -> PolylinePlan:
    return plan_polyline(CORNER, "loop", vmax=0.25, delta=0.02, transition="clothoid")


@pytest.fixture(scope="module")
def held_law(clothoid: PolylinePlan, panda: Arm) -> SmoothLaw:
    return fastest_jerk(clothoid, panda, gridpoints=GRID, corner_speed=V, corner_hold=D)


def _inside(distance: np.ndarray, stretches: tuple[tuple[float, float], ...]) -> np.ndarray:
    inside = np.zeros(distance.size, dtype=bool)
    for lo, hi in stretches:
        inside |= (distance > lo + 1e-9) & (distance < hi - 1e-9)
    return inside


def test_held_corner_speed_is_exact(clothoid: PolylinePlan, held_law: SmoothLaw) -> None:
    """The tool speed |p′(s)| ṡ composed at 10 µs steps is V to 1e-9 m/s on both held stretches (each sampled)."""
    held = held_stretches(clothoid, V, D)
    assert held is not None and len(held.stretches) == 2
    tool = cartesian(clothoid, held_law, held_law.times_uniform(1e-5))
    for stretch in held.stretches:
        inside = _inside(tool.distance, (stretch,))
        assert inside.sum() > 100
        np.testing.assert_allclose(np.linalg.norm(tool.velocity[inside], axis=1), V, rtol=0.0, atol=1e-9)


def test_held_law_holds_the_jerk_table_and_is_smooth(clothoid: PolylinePlan, panda: Arm, held_law: SmoothLaw) -> None:
    """Every limit at 20 µs steps ≤ limit·(1 + 1e-9), q‴ by differences of the chain's q″, and some limit within 1 %
    of its bound (time-optimal: it binds); s̈ continuous at every node (1e-6 of its peak across ±1e-9 s, the held
    stretches' ends included); ṡ = s̈ = 0 at both ends (1e-12); not faster than the jerk-free law under the same
    hold (which has fewer limits)."""
    use = jerk_use(clothoid, panda, held_law, held_law.times_uniform(2e-5))
    assert use.worst <= 1.0 + EXCESS, {q: float(r.max()) for q, r in use.ratio.items()}
    assert use.worst >= 0.99
    nodes = held_law.times[1:-1]
    peak = np.abs(held_law(held_law.times_uniform(1e-4), 2)).max()
    np.testing.assert_allclose(held_law(nodes - 1e-9, 2), held_law(nodes + 1e-9, 2), rtol=0.0, atol=1e-6 * peak)
    ends = np.array([0.0, held_law.duration])
    for order in (1, 2):
        np.testing.assert_allclose(held_law(ends, order), 0.0, atol=1e-12)
    free = fastest(clothoid, panda, corner_speed=V, corner_hold=D)
    assert held_law.duration >= free.duration  # measured 0.93 s against 0.76 s


def test_held_corner_speed_through_solve(panda: Arm) -> None:
    """``solve`` of the Panda with clothoids and the held corner: every cross-check and the limit check pass at the
    law's 0.1 ms; the solved tool speed (checked by fk_velocity against the plan to 1e-10 m/s) is V to 1e-9 on the
    held stretches; joint jerk by differences of the solved q̈ ≤ limit·(1 + 1e-9) + 1e-6 rad/s³ (a difference
    quotient is a mean of q⃛; 1e-6: q̈'s rounding over dt = 1e-4 s)."""
    path = api.PlanRequest(waypoints=CORNER, transition="clothoid")
    speed = api.SpeedRequest(speed_law="fastest", corner_speed=V, corner_hold=D)
    result = api.solve(api.SolveRequest(path=path, arm="panda", speed=speed))
    (solution,) = result.solutions
    assert solution.passed, [c.name for c in solution.checks if not c.passed]
    held = held_stretches(path.trajectory(), V, D)
    assert held is not None
    inside = _inside(solution.samples.distance, held.stretches)
    assert inside.sum() > 100
    np.testing.assert_allclose(np.linalg.norm(solution.samples.velocity[inside], axis=1), V, rtol=0.0, atol=1e-9)
    m = solution.motion
    jerk = np.diff(m.qdd, axis=0) / np.diff(m.t)[:, None]
    assert np.all(np.abs(jerk) <= panda.limits.jerk * (1 + EXCESS) + 1e-6)
    assert result.records()[0]["speed_law"]["corner_speed"] == V


def test_tool_speed_bound_with_jerk_limits(clothoid: PolylinePlan, panda: Arm) -> None:
    """``tool_speed_max`` 0.2 m/s: the composed tool speed at 10 µs ≤ 0.2·(1 + 1e-9) and ≥ 0.2·(1 − 1e-3) somewhere
    (it binds: the Panda's corner alone reaches 0.29 m/s); the law's own check counts it too."""
    law = fastest_jerk(clothoid, panda, gridpoints=GRID, tool_speed_max=0.2)
    speed = np.linalg.norm(cartesian(clothoid, law, law.times_uniform(1e-5)).velocity, axis=1)
    assert speed.max() <= 0.2 * (1 + EXCESS)
    assert speed.max() >= 0.2 * (1 - 1e-3)
    use = jerk_use(clothoid, panda, law, law.times_uniform(2e-5), tool_speed_max=0.2)
    assert use.worst <= 1.0 + EXCESS and "tool speed" in use.ratio


UR5_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


def test_infeasible_corner_speed_names_the_binding_joint(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The UR5 with 5 rad/s³ on every joint cannot reach 0.25 m/s in the 0.03 m before the held stretch nor stop
    from it in the 0.01 m after (a jerk-limited stop from 0.25 m/s at ~1 m/s³ of tool jerk takes ~0.1 m); the
    Panda's velocity limits allow at most 0.81 m/s at M, so 50 m/s is refused: each one line naming --corner-speed
    and the binding joint and limit, exit 2, nothing on stdout or in the CSV asked for."""
    limits = tmp_path / "jerk.toml"
    limits.write_text("".join(f"[joints.{j}]\njerk = 5.0\n" for j in UR5_JOINTS))
    out_csv = tmp_path / "motion.csv"
    cases = (
        (
            ["--arm", "ur5", "--limits", str(limits), "--corner-hold", "0.02", "--corner-speed", "0.25"],
            "jerk limit 5 [rad/s³ or m/s³] binds",
        ),
        (
            ["--arm", "panda", "--transition", "clothoid", "--corner-hold", "0.01", "--corner-speed", "50"],
            "50 m/s is above what panda_joint1 velocity limit 2.175",
        ),
    )
    for options, expected in cases:
        code, out, err = cli(capsys, "solve", "--speed-law", "fastest", "--csv", str(out_csv), *options)
        assert code == 2 and out == "", (code, out, err)
        assert err.count("\n") == 1 and "--corner-speed: " in err and expected in err, err
        assert not out_csv.exists()


def test_infeasible_corner_speed_is_422() -> None:
    from loopkin.service.app import create_app

    body = {
        "arm": "ur5",
        "limits": {"joints": [{"joint": j, "jerk": 5.0} for j in UR5_JOINTS]},
        "speed_law": "fastest",
        "corner_speed": 0.25,
        "corner_hold": 0.02,
    }
    with TestClient(create_app(), base_url="http://127.0.0.1") as client:
        answer = client.post("/solve", json=body)
    assert answer.status_code == 422, answer.text
    error = answer.json()["error"]
    assert error["parameter"] == "corner_speed" and "jerk limit 5 [rad/s³ or m/s³] binds" in error["message"], error


def test_corner_jerk_on_the_held_stretch_is_refused(panda: Arm, clothoid: PolylinePlan) -> None:
    """A jerk table so low that V³ |q‴| on the held stretch (where x′ = x″ = 0) exceeds it: refused before any LP,
    naming corner_speed, the joint and the largest V it allows; just below that V the check passes (the law may
    still find no way to reach it: SpeedLawInfeasible, not this refusal)."""
    weak = dataclasses.replace(panda.limits, jerk=np.full(panda.limits.jerk.size, 1e-3))
    with pytest.raises(InvalidInput) as caught:
        fastest_jerk(clothoid, panda, gridpoints=GRID, limits=weak, corner_speed=V, corner_hold=D)
    message = caught.value.message
    assert caught.value.parameter == "corner_speed" and "jerk limit 0.001" in message and "\n" not in message
    allowed = float(message.rsplit("corner_speed <= ", 1)[1].split()[0])
    assert 0.0 < allowed < V
    with pytest.raises(SpeedLawInfeasible):
        fastest_jerk(clothoid, panda, gridpoints=GRID, limits=weak, corner_speed=0.999 * allowed, corner_hold=D)


def test_final_check_differences_agree_with_the_stencil(
    clothoid: PolylinePlan, panda: Arm, held_law: SmoothLaw
) -> None:
    """The law's own final check takes q‴ by differences of q″ between its dense check samples (one IK solve per
    sample); the ±step stencil (three per sample, as the tests' checks) gives the same largest use of every limit
    per joint within 1e-7 (a tenth of the check's safety margin 1e-6), on the same samples."""
    t = check_times(held_law)
    stencil = jerk_use(clothoid, panda, held_law, t)
    differences = jerk_use(clothoid, panda, held_law, t, stencil=False)
    assert differences.path is not None and stencil.path is not None
    assert not np.array_equal(differences.path.dddq, stencil.path.dddq)  # two computations
    for q in stencil.ratio:
        np.testing.assert_allclose(differences.ratio[q], stencil.ratio[q], rtol=0.0, atol=1e-7, err_msg=q)


# --- where each limit binds, and the tool acceleration bound (issue 24) -------------------------------------------


@pytest.fixture(scope="module")
def free_law(clothoid: PolylinePlan, panda: Arm) -> SmoothLaw:
    return fastest_jerk(clothoid, panda, gridpoints=GRID)


#: Resolution of the binding comparison: an interval's largest use measured on the law's own check samples (24 per
#: interval and the parabola peaks) and on 10 µs samples (~600 per interval) may differ by this (relative to a
#: limit) where a peak lies between check samples; on the Panda's corner no interval differs at all (measured).
RESOLUTION = 1e-4


def _interval_peaks(law: SmoothLaw, use: JerkUse, quantity: str) -> np.ndarray:
    """(I, K) the largest use of ``quantity`` per grid interval [s_i, s_i+1] (closed: the quantity is continuous)
    and column among ``use``'s samples; for jerk (x″ steps at the nodes) per interval the samples are in."""
    per = use.per[quantity]
    peak = np.zeros((law.s.size - 1, per.shape[1]))
    if quantity == "jerk":
        np.maximum.at(peak, use.interval, per)
        return peak
    for i in range(peak.shape[0]):
        inside = (use.s >= law.s[i] - 1e-12) & (use.s <= law.s[i + 1] + 1e-12)
        peak[i] = per[inside].max(axis=0, initial=0.0)
    return peak


def test_binding_of_the_jerk_law_matches_dense_sampling(
    clothoid: PolylinePlan, panda: Arm, free_law: SmoothLaw
) -> None:
    """The Panda with clothoids: the law reports where each limit binds (before: nothing), and an independent
    measurement agrees. At 10 µs steps (q‴ by the ±step stencil, not the law's differences between its check
    samples), per grid interval (closed, but for jerk) and limit, the largest use is at or above the level
    (1 − ACTIVE) × scale^(1/p) exactly in the intervals the law reports, up to RESOLUTION (an interval whose
    measured peak is within 1e-4 of the level may fall either way). Joint 2's acceleration and jerk both bind
    (the law is time-optimal under them); no velocity or effort limit comes within 1 % (measured peaks 0.61 and
    0.26 of their limits)."""
    law = free_law
    t = np.unique(np.concatenate([law.times_uniform(1e-5), law.times]))
    use = jerk_use(clothoid, panda, law, t)
    reported = {(b.joint, b.quantity): b for b in law.binding}
    table = panda.limits
    seen = 0
    for quantity in ("velocity", "acceleration", "jerk", "effort"):
        level = (1.0 - ACTIVE) * law.scale ** (1.0 / POWERS[quantity])
        peak = _interval_peaks(law, use, quantity)
        for j, joint in enumerate(table.names):
            on = np.zeros(law.s.size - 1, dtype=bool)
            if (joint, quantity) in reported:
                b = reported[(joint, quantity)]
                assert b.limit == float(table.bounds(quantity)[1][j])
                mid = 0.5 * (law.s[:-1] + law.s[1:])
                for lo, hi in b.stretches:
                    on |= (mid > lo) & (mid < hi)
                seen += 1
            measured = peak[:, j] >= level
            differ = on != measured
            assert np.all(np.abs(peak[differ, j] - level) <= RESOLUTION), (joint, quantity, peak[differ, j], level)
    assert seen == len(law.binding)
    assert {("panda_joint2", "acceleration"), ("panda_joint2", "jerk")} <= set(reported)
    assert not any(q in ("velocity", "effort") for _, q in reported)


def test_fit_reports_the_jerk_law_binding() -> None:
    """``fit --speed-law fastest`` on the Panda (jerk limits) lists the law's binding limits (before: an empty list),
    each with its stretches [m] within the path, and ``compare``'s table names them (before: ``-``)."""
    path = api.PlanRequest(waypoints=CORNER, transition="clothoid")
    request = api.SolveRequest(path=path, arm="panda", speed=api.SpeedRequest(speed_law="fastest"))
    (fit,) = api.fit(request)
    record = fit.record()
    assert record["binding"], record
    length = path.trajectory().path.starts[-1]
    for b in record["binding"]:
        assert set(b) == {"joint", "quantity", "limit", "stretches"}
        assert all(0.0 <= lo < hi <= length + 1e-12 for lo, hi in b["stretches"]), b
    assert ("panda_joint2", "jerk") in {(b["joint"], b["quantity"]) for b in record["binding"]}
    # compare --speed-law fastest's table column (before: "-")
    assert "jerk panda_joint2" in law_binds(record["binding"])


TOOL_ACC = 3.0  # [m/s²]: the Panda's jerk-limited law reaches 5.08 m/s² at the tool on the clothoid corner


def test_tool_acceleration_bound_with_jerk_limits(clothoid: PolylinePlan, panda: Arm, free_law: SmoothLaw) -> None:
    """``tool_acc_max`` 3 m/s² on the Panda with clothoids (jerk limits): |p̈| composed from the path and the law at
    10 µs steps and on both sides of every node (1e-10 s) ≤ 3·(1 + 1e-9); it binds (≥ 3·(1 − 1e-3) somewhere,
    measured 1.4e-4 below) and costs time against the free law; every joint limit (jerk included) holds at 20 µs
    (1e-9); the binding list names it once; s̈ stays continuous at the nodes (1e-6 of its peak)."""
    law = fastest_jerk(clothoid, panda, gridpoints=GRID, tool_acc_max=TOOL_ACC)
    t = np.concatenate(
        [law.times_uniform(1e-5), np.clip(np.concatenate([law.times - 1e-10, law.times + 1e-10]), 0.0, law.duration)]
    )
    a = np.linalg.norm(cartesian(clothoid, law, t).acceleration, axis=1)
    assert a.max() <= TOOL_ACC * (1 + EXCESS)
    assert a.max() >= TOOL_ACC * (1 - 1e-3)
    free = np.linalg.norm(cartesian(clothoid, free_law, free_law.times_uniform(1e-5)).acceleration, axis=1)
    assert free.max() > 1.5 * TOOL_ACC  # the bound is not idle
    assert law.duration > free_law.duration
    use = jerk_use(clothoid, panda, law, law.times_uniform(2e-5), tool_acc_max=TOOL_ACC)
    assert use.worst <= 1.0 + EXCESS, {q: float(r.max()) for q, r in use.ratio.items()}
    assert [(b.joint, b.quantity) for b in law.binding].count(("tool", "tool acceleration")) == 1
    nodes = law.times[1:-1]
    peak = np.abs(law(law.times_uniform(1e-4), 2)).max()
    np.testing.assert_allclose(law(nodes - 1e-9, 2), law(nodes + 1e-9, 2), rtol=0.0, atol=1e-6 * peak)
