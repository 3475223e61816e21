"""Segments answer toppra's ``segment(s, order)``: derivatives against finite differences, curvature and its rate
against the closed forms (line 0, arc 1/R, clothoid κ linear 0 → 1/R)."""

import math

import numpy as np
import pytest

from loopkin.paths.segments import Arc, Clothoid, Line

R, L = 0.05, 0.03
FRAME = np.linalg.qr(np.array([[0.3, -0.2, 0.9], [0.5, 0.8, 0.1], [-0.7, 0.4, 0.3]]))[0]  # a rotation (Q of QR)
if np.linalg.det(FRAME) < 0:
    FRAME[:, 2] *= -1
A, THETA_L = Clothoid.canonical_parameter(R, L)
SEGMENTS = {
    "line": Line.between(np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.6, 0.3]), np.array([0.6, 0.8, 0.0]), 0.5),
    "arc": Arc(length=1.2 * R, origin=np.array([0.2, -0.1, 0.5]), rotation=FRAME, rho=R, theta_start=0.4),
    "clothoid_in": Clothoid(length=L, origin=np.array([0.0, 0.1, 0.2]), rotation=FRAME, rho=A, theta_start=0.0),
    "clothoid_out": Clothoid(
        length=L, origin=np.array([0.0, 0.1, 0.2]), rotation=FRAME, rho=A, theta_start=THETA_L, sense=-1.0
    ),
}


@pytest.mark.parametrize("name", SEGMENTS)
def test_derivatives_match_finite_differences(name):
    seg = SEGMENTS[name]
    h = 1e-5 * seg.length
    s = np.linspace(2 * h, seg.length - 2 * h, 101)
    for order in range(3):
        fd = (seg(s + h, order) - seg(s - h, order)) / (2 * h)
        scale = np.abs(seg(s, order + 1)).max() + 1.0 / R**order
        # Central difference error h²/6·|next derivative| ≲ 1e-10 of the scale, rounding ε|x|/h ≲ 1e-9.
        np.testing.assert_allclose(fd, seg(s, order + 1), atol=1e-7 * scale)


@pytest.mark.parametrize("name", SEGMENTS)
def test_unit_speed_and_curvature(name):
    seg = SEGMENTS[name]
    s = np.linspace(0.0, seg.length, 101)
    np.testing.assert_allclose(np.linalg.norm(seg.tangent(s), axis=1), 1.0, atol=1e-14)  # arc-length parameter
    expected = {
        "line": 0 * s,
        "arc": np.full(s.size, 1 / R),
        "clothoid_in": s / (R * L),
        "clothoid_out": (L - s) / (R * L),
    }[name]
    np.testing.assert_allclose(seg.curvature(s), expected, atol=1e-12 / R)
    rate = (seg.curvature(s[2:]) - seg.curvature(s[:-2])) / (s[2] - s[0])
    np.testing.assert_allclose(seg.curvature_rate(s[1:-1]), rate, atol=1e-9 / (R * L))


def test_clothoid_heading_change_is_L_over_2R():
    seg = SEGMENTS["clothoid_in"]
    t0, t1 = seg.tangent([0.0])[0], seg.tangent([L])[0]
    assert math.acos(np.clip(t0 @ t1, -1, 1)) == pytest.approx(L / (2 * R), rel=1e-12)


@pytest.mark.parametrize("law_name", ["constant", "startup", "braking"])
def test_line_fast_path_is_the_chain_rule_bit_for_bit(law_name):
    # The sampler's line path (paths.path._line_into) leaves out chain()'s identity operations (×1, +0, no
    # rotation); its samples and distances must be chain()'s to the bit, signed zeros included.
    from loopkin.paths.path import _line_into, _plain_line, chain
    from loopkin.paths.timing import Braking, Constant, StartUp

    rng = np.random.default_rng(11)
    for _ in range(200):
        start, end = rng.uniform(-2.0, 2.0, 3), rng.uniform(-2.0, 2.0, 3)
        if rng.random() < 0.5:  # an axis-parallel leg: exact zeros in d
            k = rng.integers(3)
            end[k] = start[k]
        d = end - start
        length = float(np.linalg.norm(d))
        if length < 1e-6:
            continue
        direction = d / length
        direction[np.abs(direction) < 0.2] = rng.choice([0.0, -0.0])  # exact (signed) zeros in û
        line = Line.between(start, end, direction, length)
        v = float(rng.uniform(0.01, 5.0))
        law = {"constant": Constant(v, length), "startup": StartUp.over(length, v), "braking": Braking.over(length, v)}
        law = law[law_name]
        elapsed = np.sort(rng.uniform(0.0, law.duration, 257))
        elapsed[0], elapsed[-1] = 0.0, law.duration
        remaining = law.duration - elapsed
        assert _plain_line(line)
        expected, along = chain(line, law, elapsed, remaining)
        out = np.empty((4, elapsed.size, 3))
        got = _line_into(line, law, elapsed, remaining, out)
        assert out.tobytes() == expected.tobytes() and got.tobytes() == along.tobytes()
