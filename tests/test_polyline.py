"""Polylines with a strategy at every corner (issue 11): invariants over random 3-D polylines, fixed cases, errors.

Tolerances are written beside each assertion; "scale" means the path's own v_max, peak |a| or peak |jerk|.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import paper_corner
from cli_run import run, run_json
from loopkin import DegenerateCorner, InvalidInput, LoopkinError
from loopkin.paths.polyline import plan_polyline
from loopkin.trajectory import plan_loop
from paper_corner import CORNER, DELTA, VMAX

ON_PATH = 1e-12  # [m]


@st.composite
def polylines(draw, transition=None):
    """4-6 waypoints in a 2 m cube, legs ≥ 0.3 m, corner angles 20°-160°, small loops and blends."""
    n = draw(st.integers(4, 6))
    coordinate = st.floats(-1.0, 1.0, allow_nan=False)
    points = [np.array(draw(st.tuples(coordinate, coordinate, coordinate))) for _ in range(n)]
    for j in range(n - 1):
        assume(np.linalg.norm(points[j + 1] - points[j]) > 0.3)
    for k in range(1, n - 1):
        a, e = points[k] - points[k - 1], points[k + 1] - points[k]
        cosine = -(a @ e) / (np.linalg.norm(a) * np.linalg.norm(e))  # of the angle at the corner
        assume(math.cos(math.radians(160)) < cosine < math.cos(math.radians(20)))
    corners = draw(st.lists(st.sampled_from(["loop", "blend", "stop"]), min_size=n - 2, max_size=n - 2))
    transition = transition or draw(st.sampled_from(["none", "clothoid"]))
    v_max = draw(st.floats(0.05, 2.0))
    size = (
        {"radius": draw(st.floats(0.005, 0.03))}
        if draw(st.booleans())
        else {"tolerance": draw(st.floats(0.001, 0.005))}
    )
    try:
        return plan_polyline(points, corners, vmax=v_max, transition=transition, **size)
    except LoopkinError:  # a blend that does not fit a short leg: refused, as it must be (tested below)
        assume(False)


def scales(plan):
    """v_max, peak |a| and peak |jerk|, from 4001 uniform samples and 101 on every piece: a corner can be far shorter
    than the uniform step (a 0.3 mm clothoid blend at 1 m/s lasts 1 ms, its v²/R ≈ 3000 m/s² unseen by 4001 samples
    over 5 s, which once made the continuity tolerance 1000 times too tight)."""
    bounds = plan.path.boundaries
    per_piece = np.linspace(bounds[:-1], bounds[1:], 101).ravel()
    s = plan.sample(np.union1d(np.linspace(0.0, plan.duration, 4001), per_piece))
    return plan.v_max, np.linalg.norm(s.acceleration, axis=1).max(), np.linalg.norm(s.jerk, axis=1).max()


def after(t):
    return np.nextafter(t, math.inf)


@settings(max_examples=25)
@given(polylines())
def test_continuity_and_acceleration_jumps_only_where_the_path_says(plan):
    joins = plan.path.boundaries[1:-1]
    left, right = plan.sample(joins), plan.sample(after(joins))
    v, a, j = scales(plan)
    step = (after(joins) - joins).max()
    np.testing.assert_allclose(right.position, left.position, atol=ON_PATH + v * step)  # [m]
    np.testing.assert_allclose(right.velocity, left.velocity, atol=1e-12 * v + a * step)  # [m/s]
    jump = np.linalg.norm(right.acceleration - left.acceleration, axis=1)
    flagged = np.isin(joins, plan.acceleration_jumps)
    assert np.all(jump[~flagged] <= 1e-9 * a + j * step)  # continuous except at the jumps (1e-9 of peak |a|)
    assert np.all(jump[flagged] > 1e-9 * a)
    if plan.options.transition == "clothoid":
        assert plan.acceleration_jumps.size == 0


@settings(max_examples=25)
@given(polylines())
def test_speed_rest_and_corner_passages(plan):
    s = plan.sample(np.linspace(0.0, plan.duration, 4001))
    speed = np.linalg.norm(s.velocity, axis=1)
    on_corner = np.array([name.startswith("c") for name in s.segment_names])
    np.testing.assert_allclose(speed[on_corner], plan.v_max, rtol=1e-12)  # |v| = v_max on loops and blends
    assert np.all(speed <= plan.v_max * (1 + 1e-12))
    v, a, j = scales(plan)
    rests = [0.0, plan.duration] + [c.passages[0] for c in plan.corners if c.strategy == "stop"]
    at = plan.sample(np.array(rests))
    np.testing.assert_allclose(at.velocity, 0.0, atol=1e-12 * v)
    np.testing.assert_allclose(at.acceleration, 0.0, atol=1e-12 * a)
    np.testing.assert_allclose(at.jerk, 0.0, atol=1e-12 * j)
    np.testing.assert_allclose(
        at.position,
        [plan.waypoints[0], plan.waypoints[-1]] + [c.point for c in plan.corners if c.strategy == "stop"],
        atol=ON_PATH,
    )
    for c in plan.corners:
        p = plan.sample(np.array(c.passages)).position
        if c.strategy == "loop":  # through the corner point twice
            assert len(c.passages) == 2 and np.linalg.norm(p - c.point, axis=1).max() <= ON_PATH
        if c.strategy == "blend":  # misses it by the tolerance (when sized by it)
            tolerance = plan.options.tolerance
            if tolerance is not None:
                assert np.linalg.norm(p[0] - c.point) == pytest.approx(tolerance, abs=ON_PATH)
            around = plan.sample(np.linspace(*c.span, 2001)).position  # the passage is the closest approach
            assert np.linalg.norm(around - c.point, axis=1).min() >= np.linalg.norm(p[0] - c.point) - ON_PATH


@settings(max_examples=20)
@given(polylines())
def test_samples_lie_on_their_segments(plan):
    s = plan.sample(np.linspace(0.0, plan.duration, 3001))
    starts = plan.path.starts
    for k, piece in enumerate(plan.path.pieces):
        mine = s.segment == k
        if not mine.any():
            continue
        seg, p = piece.segment, s.position[mine]
        if seg.kind == "line":  # distance to the infinite line, and between its ends
            off = np.linalg.norm(np.cross(p - seg.origin, seg.direction), axis=1)
            along = (p - seg.origin) @ seg.direction
            assert off.max() <= ON_PATH * 4 and along.min() >= -ON_PATH and along.max() <= seg.length + ON_PATH
        elif seg.kind == "arc":
            normal = seg.rotation[:, 2]
            off = np.hypot(np.linalg.norm(p - seg.origin, axis=1) - seg.rho, (p - seg.origin) @ normal)
            assert off.max() <= ON_PATH * 4
        else:  # clothoid: the point at the travelled arc length, from the segment's own call
            np.testing.assert_allclose(p, seg(s.distance[mine] - starts[k]), atol=1e-11)


@settings(max_examples=20)
@given(polylines())
def test_finite_differences_away_from_jumps(plan):
    """Central differences (step h) of position, velocity, acceleration against velocity, acceleration, jerk.
    Stencils across any join are left out (the jerk steps at every join of different laws or curvature rates)."""
    bounds = plan.path.boundaries
    h = 1e-4 * min(plan.shortest_segment, 1.0)
    t = np.linspace(2 * h, plan.duration - 2 * h, 3001)
    t = t[np.min(np.abs(t[:, None] - bounds), axis=1) > 2 * h]
    lo, mid, hi = plan.sample(t - h), plan.sample(t), plan.sample(t + h)
    v, a, j = scales(plan)
    # Error h²/6 |next derivative| (≤ 1e-8 of the scale for h = 1e-4 of the shortest piece) plus rounding ε|x|/h.
    for f, df, scale in (("position", "velocity", v), ("velocity", "acceleration", a), ("acceleration", "jerk", j)):
        fd = (getattr(hi, f) - getattr(lo, f)) / (2 * h)
        np.testing.assert_allclose(fd, getattr(mid, df), atol=1e-5 * scale + 1e-9 * np.abs(getattr(mid, f)).max() / h)


@settings(max_examples=20)
@given(polylines())
def test_length_is_the_integral_of_speed(plan):
    """∫|v| dt over each piece by 16-node Gauss-Legendre: exact for the polynomial speeds (degree 8) and the
    constant ones, so the sum is the path length to rounding."""
    bounds = plan.path.boundaries
    nodes, weights = np.polynomial.legendre.leggauss(16)
    total = 0.0
    for k in range(len(plan.path.pieces)):
        half = 0.5 * (bounds[k + 1] - bounds[k])
        t = np.clip(bounds[k] + half * (nodes + 1.0), bounds[k], bounds[k + 1])
        total += half * (weights @ np.linalg.norm(plan.sample(t).velocity, axis=1))
    assert total == pytest.approx(plan.length, rel=1e-12)
    d = plan.sample(bounds).distance
    np.testing.assert_allclose(d, plan.path.starts, rtol=1e-12, atol=1e-15)


@settings(max_examples=20)
@given(polylines(transition="clothoid"))
def test_clothoid_peak_jerk(plan):
    """At constant speed v on a clothoid jerk = v³(κ′ n − κ² t): its peak v³ √(1/(R L)² + 1/R⁴) is reached
    where the clothoid meets the arc."""
    v = plan.v_max
    bounds = plan.path.boundaries
    for c in plan.corners:
        if c.strategy == "stop":
            continue
        R, L = c.geometry["R"], c.geometry["clothoid_length"]
        k = plan.path.segment_names.index(f"{c.name}.clothoid1")
        t = np.linspace(bounds[k], bounds[k + 1], 2001)
        jerk = np.linalg.norm(plan.sample(t).jerk, axis=1)
        expected = v**3 * math.sqrt(1 / (R * L) ** 2 + 1 / R**4)
        assert jerk.max() == pytest.approx(expected, rel=1e-6)
        assert jerk.argmax() == t.size - 1


def test_clothoid_loop_geometry_by_integrating_the_curvature():
    """The Fresnel closed form (corners.turn) against integrating κ(s): heading ψ = ∫κ ds, position = ∫(cos ψ,
    sin ψ) ds in the plane of the corner (Gauss-Legendre, 64 nodes per piece, exact to rounding here)."""
    plan = plan_polyline(CORNER, "loop", vmax=VMAX, radius=0.01, transition="clothoid", clothoid_length=0.012)
    pieces = {p.name: p.segment for p in plan.path.pieces}
    mt1 = pieces["c1.MT1"]
    x_hat = mt1.direction
    turn_frame = pieces["c1.clothoid1"].rotation
    n_hat = turn_frame[:, 1]
    R, L = 0.01, 0.012
    nodes, weights = np.polynomial.legendre.leggauss(64)

    def integrate(f, a, b):
        s = 0.5 * (b - a) * nodes + 0.5 * (a + b)
        return 0.5 * (b - a) * (weights @ f(s))

    # κ: 0 → 1/R over L, 1/R over the arc, 1/R → 0 over L; ψ(s) in closed form of that piecewise-linear κ.
    arc = pieces["c1.arc"].length

    def heading(s):
        s = np.asarray(s)
        return np.where(
            s <= L,
            s**2 / (2 * R * L),
            np.where(
                s <= L + arc,
                L / (2 * R) + (s - L) / R,
                L / (2 * R) + arc / R + (s - L - arc) / R - (s - L - arc) ** 2 / (2 * R * L),
            ),
        )

    def point(s_end):
        total = np.zeros(2)
        for a, b in ((0, min(s_end, L)), (L, min(s_end, L + arc)), (L + arc, s_end)):
            if b > a:
                total += [integrate(lambda s: np.cos(heading(s)), a, b), integrate(lambda s: np.sin(heading(s)), a, b)]
        return mt1.end + total[0] * x_hat + total[1] * n_hat

    for name, s_end in (("c1.clothoid1", L), ("c1.arc", L + arc), ("c1.clothoid2", 2 * L + arc)):
        np.testing.assert_allclose(point(s_end), pieces[name].point(pieces[name].length), atol=1e-12)  # [m]
    t2m = pieces["c1.T2M"]
    np.testing.assert_allclose(t2m.point(t2m.length), plan.waypoints[1], atol=1e-12)  # back through M


def test_plain_turn_reproduces_the_papers_loop():
    """corners.turn with L = 0 against the paper's fit (geometry.corner_geometry): O1, T1, T2, Δ."""
    from loopkin.paths.corners import turn

    B, M, E = np.array(paper_corner.B), np.array(paper_corner.M), np.array([0.54, 0.5, 1.2])  # E lifted 0.2 m
    paper = plan_loop(B, M, E, vmax=VMAX, radius=0.01).geometry
    t = turn(M, (M - B) / np.linalg.norm(M - B), (E - M) / np.linalg.norm(E - M), 0.01, 0.0, long_way=True)
    np.testing.assert_allclose([t.centre, t.TS, t.ST], [paper.O1, paper.T1, paper.T2], atol=1e-15)  # [m]
    assert t.centre_distance == pytest.approx(paper.delta, rel=1e-14)
    assert t.arc_angle == pytest.approx(paper.beta, rel=1e-14)


def test_three_point_loop_as_a_polyline_matches_the_paper_plan():
    paper = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    poly = plan_polyline(CORNER, "loop", vmax=VMAX, delta=DELTA)
    assert poly.path.segment_names == ("leg1", "c1.MT1", "c1.arc", "c1.T2M", "leg2")
    assert poly.duration == pytest.approx(paper.timing.t_e, rel=1e-15)
    t = paper.times(0.001)
    a, b = paper.sample(t), poly.sample(t)
    np.testing.assert_allclose(b.position, a.position, atol=1e-15)
    np.testing.assert_allclose(b.acceleration, a.acceleration, atol=1e-12)
    assert poly.corners[0].passages == pytest.approx((paper.timing.t_M1, paper.timing.t_M2), rel=1e-15)


def test_leg_laws():
    """0→0: the full rest-to-rest profile (peak v_max at mid-leg); v→v: constant; 0→v and v→0: the halves."""
    W = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (2, 1, 0)]
    plan = plan_polyline(W, ["stop", "stop"], vmax=0.5)
    legs = [p for p in plan.path.pieces if p.name == "leg2"]
    assert [type(p.law).__name__ for p in legs] == ["StartUp", "Braking"]
    mid = plan.path.boundaries[plan.path.pieces.index(legs[1])]
    np.testing.assert_allclose(np.linalg.norm(plan.sample([mid]).velocity), 0.5, rtol=1e-12)
    plan = plan_polyline(W, ["blend", "blend"], vmax=0.5, tolerance=0.01)
    laws = {p.name: type(p.law).__name__ for p in plan.path.pieces}
    assert laws == {
        "leg1": "StartUp",
        "c1.arc": "Constant",
        "leg2": "Constant",
        "c2.arc": "Constant",
        "leg3": "Braking",
    }


def test_with_v_max_keeps_the_geometry():
    W = [(0, 0, 0), (0.4, 0, 0.1), (0.4, 0.4, 0), (0.8, 0.5, 0.2)]
    plan = plan_polyline(W, ["loop", "blend"], vmax=0.3, tolerance=0.004, transition="clothoid", jerk_max=2000.0)
    faster = plan.with_vmax(0.6)
    assert faster.length == pytest.approx(plan.length, rel=1e-13)
    assert faster.duration < plan.duration
    for a, b in zip(plan.corners, faster.corners, strict=True):
        assert b.geometry["R"] == a.geometry["R"] and b.geometry["clothoid_length"] == a.geometry["clothoid_length"]
        np.testing.assert_allclose(b.geometry["centre"], a.geometry["centre"], atol=1e-15)


@pytest.mark.parametrize(
    ("waypoints", "corners", "options", "match"),
    [
        ([(0, 0, 0), (1, 0, 0), (1, 0, 0), (2, 1, 0)], "loop", {}, "waypoints 1 and 2 coincide"),
        ([(0, 0, 0), (1, 0, 0), (2, 0, 0)], "blend", {}, r"corner c1 \(waypoint 1\): the legs are collinear"),
        ([(0, 0, 0), (1, 0, 0), (0, 0, 0)], "loop", {}, "full reversal"),
        (
            [(0, 0, 0), (1, 0, 0), (1.01, 0.01, 0), (1.02, 0, 0)],
            "blend",
            {"tolerance": 0.01},
            "the blends at c1 and c2 overlap on leg2",
        ),
        ([(0, 0, 0), (0.01, 0, 0), (0.01, 1, 0)], "blend", {"tolerance": 0.05}, "the blend at c1 overruns leg1"),
        ([(0, 0, 0), (1, 0, 0), (1, 1, 0)], ["loop", "stop"], {}, "2 strategies for 1 corners"),
        ([(0, 0, 0), (1, 0, 0), (1, 1, 0)], "curl", {}, "unknown strategy 'curl'"),
        (
            [(0, 0, 0), (1, 0, 0), (1, 1, 0)],
            "blend",
            {"radius": 0.1, "transition": "clothoid", "clothoid_length": 1.0},
            "exceeds R Θ",
        ),
        (
            [(0, 0, 0), (1, 0, 0), (1, 1, 0)],
            "loop",
            {"radius": 0.1, "transition": "clothoid", "jerk_max": 1e-3},
            "jerk_max=0.001 m/s³ is below",
        ),
        ([(0, 0, 0), (1, 0, 0)], "loop", {}, "N ≥ 3"),
    ],
)
def test_refusals_name_the_corner(waypoints, corners, options, match):
    with pytest.raises((InvalidInput, DegenerateCorner), match=match):
        plan_polyline(waypoints, corners, vmax=0.25, **options)


FIVE = "0.45,0.35,0.95;0.55,0.4,1.0;0.5,0.55,1.05;0.4,0.5,1.0;0.45,0.42,0.95;0.55,0.5,1.0;0.6,0.45,1.05"


def test_cli_plan_polyline_json_and_csv(tmp_path, capsys):
    csv = tmp_path / "p.csv"
    argv = [
        "plan",
        "--waypoints",
        FIVE,
        "--corners",
        "loop,blend,stop,loop,blend",
        "--transition",
        "clothoid",
        "--radius",
        "0.01",
        "--vmax",
        "0.1",
        "--json",
        "--csv",
        str(csv),
    ]
    doc = run_json(capsys, *argv)
    assert [c["strategy"] for c in doc["corners"]] == ["loop", "blend", "stop", "loop", "blend"]
    assert [len(c["passages"]) for c in doc["corners"]] == [2, 1, 1, 2, 1]
    assert doc["totals"]["acceleration_jumps"] == [] and doc["totals"]["length"] > 0
    names = {row.split(",")[1] for row in csv.read_text().splitlines()[1:]}
    assert {"leg1", "c1.MT1", "c1.clothoid1", "c1.arc", "c1.clothoid2", "c1.T2M", "leg2", "c2.arc", "leg6"} <= names
    assert "c3.arc" not in names  # a stop has no segments of its own


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--corners", "loop,blend"], "corners: 2 strategies for 5 corners"),
        (["--corner", "blend", "--tolerance", "0.2"], "corners: the blend at c1 overruns leg1"),
        (["--corner", "loop", "--clothoid-length", "0.01"], "transition: --clothoid-length / --jerk-max given"),
    ],
)
def test_cli_refusals_are_one_line(extra, message, capsys):
    code, _, err = run(capsys, "plan", "--waypoints", FIVE, *extra)
    assert code == 2 and err.count("\n") == 1 and message in err, err


def test_five_corner_clothoid_polyline_solves_on_every_arm_with_every_check_passing(arms):
    """The issue's "done when": loop, blend, stop, loop, blend in 3-D with clothoid transitions, on the three
    arms, every cross-check (FK, numerical IK, FK velocity/acceleration, finite differences with no excluded jump,
    RNEA vs CRBA, power balance) within its tolerance."""
    from loopkin.pipeline import solve_arm

    points = [tuple(float(c) for c in p.split(",")) for p in FIVE.split(";")]
    plan = plan_polyline(
        points, ["loop", "blend", "stop", "loop", "blend"], vmax=0.1, radius=0.01, transition="clothoid"
    )
    assert plan.acceleration_jumps.size == 0
    samples = plan.sample_uniform(0.004)  # ≥ 4 samples on the shortest piece (a 6.4 mm clothoid, 64 ms)
    assert plan.shortest_segment / 0.004 >= 4
    for arm in arms.values():
        solution = solve_arm(plan, samples, arm)
        failed = [(c.name, c.max_error, c.tolerance) for c in solution.checks if not c.passed]
        assert solution.passed and len(solution.checks) >= 10, (arm.name, failed)
