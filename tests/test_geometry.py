"""Loop geometry (§2.2) against its defining properties, and refusal of degenerate corners."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from loopkin import DegenerateCorner, InvalidInput, corner_geometry
from strategies import corners

sizes = st.floats(min_value=1e-3, max_value=1.0)
ATOL = 1e-12  # [m] rounding of coordinates of order 1 m through a few products


def line_distance(p, origin, direction):
    return np.linalg.norm(np.cross(p - origin, direction))


@given(corners(), sizes)
def test_loop_is_tangent_to_both_lines(corner, delta):
    B, M, E = corner
    g = corner_geometry(B, M, E, delta=delta)
    assert np.linalg.norm(g.O1 - g.M) == pytest.approx(delta, rel=1e-12)
    # O1 on the bisector: equally far from both lines, at distance R.
    assert line_distance(g.O1, g.M, g.a_hat) == pytest.approx(g.R, abs=ATOL)
    assert line_distance(g.O1, g.M, g.d_hat) == pytest.approx(g.R, abs=ATOL)
    # T1 on the extension of BM beyond M, T2 on the extension of EM beyond M, both at distance R and tangent.
    for T, u in ((g.T1, g.a_hat), (g.T2, g.d_hat)):
        assert line_distance(T, g.M, u) < ATOL and (T - g.M) @ u > 0
        assert np.linalg.norm(T - g.O1) == pytest.approx(g.R, abs=ATOL)
        assert abs((T - g.O1) @ u) < ATOL
    angle = math.acos(np.clip(g.a_hat @ g.d_hat, -1, 1))
    assert g.beta == pytest.approx(math.pi + angle, abs=1e-9)
    assert g.beta_b == pytest.approx(math.pi - g.beta / 2, abs=1e-15)


@given(corners(), sizes)
def test_local_frame_maps_the_loop_start_and_end(corner, delta):
    B, M, E = corner
    g = corner_geometry(B, M, E, delta=delta)
    np.testing.assert_allclose(g.rotation.T @ g.rotation, np.eye(3), atol=1e-14)
    assert np.linalg.det(g.rotation) == pytest.approx(1.0, abs=1e-14)
    for phi, T in ((g.beta_b, g.T1), (g.beta_b + g.beta, g.T2)):
        local = np.array([g.R * math.cos(phi), g.R * math.sin(phi), 0.0, 1.0])  # Ξ of Eq. (12)
        np.testing.assert_allclose((g.T @ local)[:3], T, atol=ATOL)


@given(corners(), sizes)
def test_radius_input_gives_the_same_loop(corner, delta):
    B, M, E = corner
    by_delta = corner_geometry(B, M, E, delta=delta)
    by_radius = corner_geometry(B, M, E, radius=by_delta.R)
    assert by_radius.delta == pytest.approx(delta, rel=1e-12)
    np.testing.assert_allclose(by_radius.O1, by_delta.O1, atol=ATOL)


P = (0.5, 0.5, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "parameter", "words"),
    [
        ({"B": P, "M": P, "E": (0, 0, 0), "delta": 0.1}, "B", "coincide"),
        ({"B": (0, 0, 0), "M": P, "E": P, "delta": 0.1}, "E", "coincide"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (2, 0, 0), "delta": 0.1}, "E", "straight through"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (0.5, 0, 0), "delta": 0.1}, "E", "lies back"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (-3, 0, 0), "delta": 0.1}, "E", "lies back"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.0}, "delta", "positive"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "radius": -1.0}, "radius", "positive"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": math.inf}, "delta", "finite"),
        ({"B": (0, 0, math.nan), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.1}, "B", "finite"),
        ({"B": (0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.1}, "B", "three numbers"),
        ({"B": (1e300, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.1}, "B", "out of range"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 1e300}, "delta", "out of range"),
        ({"B": "abc", "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.1}, "B", "numeric"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0)}, "delta", "exactly one"),
        ({"B": (0, 0, 0), "M": (1, 0, 0), "E": (1, 1, 0), "delta": 0.1, "radius": 0.1}, "delta", "exactly one"),
    ],
)
def test_refuses_bad_corners(kwargs, parameter, words):
    kwargs = dict(kwargs)
    with pytest.raises(InvalidInput) as info:
        corner_geometry(kwargs.pop("B"), kwargs.pop("M"), kwargs.pop("E"), **kwargs)
    assert info.value.parameter == parameter
    assert words in str(info.value)
    if words in ("coincide", "straight through", "lies back"):
        assert isinstance(info.value, DegenerateCorner)


# Issue 8 (corner geometry): derived sizes bounded like the inputs; near-reversal corners refused when the loop frame
# loses orthonormality or the loop speed would leave v_max. Each case is accepted by main's planner before the fix
# (tests/legacy_loop.py), which is what makes these tests fail on the old main.


def _legacy():
    import legacy_loop

    return legacy_loop


def test_derived_delta_is_bounded_like_the_inputs():
    B, M, E = (0, 0, 0), (1, 0, 0), (0.99, 1.5e-11, 0)
    old = _legacy().plan_loop(B, M, E, v_max=1000, radius=1)
    assert old.geometry.delta > 1e9  # main accepted Δ = 1.33e9 m (O1 a million km away)
    with pytest.raises(DegenerateCorner, match=r"radius: the corner gives Δ = 1.33e\+09 m, out of range"):
        corner_geometry(B, M, E, radius=1)
    with pytest.raises(InvalidInput, match="delta"):  # the same Δ given directly was always refused
        corner_geometry(B, M, E, delta=1.3e9)


def test_near_reversal_corner_whose_frame_is_not_orthonormal_is_refused():
    B, M, E = (0, 0, 0), (1, 0, 0), (0.99, 1.5e-11, 0)
    old = _legacy().plan_loop(B, M, E, v_max=1, radius=1e-4).geometry
    error = np.abs(old.rotation.T @ old.rotation - np.eye(3)).max()
    assert error > 1e-10  # main accepted a frame off orthonormal by 7.5e-10 (Δ = 1.3e5 m is within range)
    with pytest.raises(DegenerateCorner, match=r"loop frame is off orthonormal by 7\.5e-10"):
        corner_geometry(B, M, E, radius=1e-4)


def test_near_reversal_corner_whose_loop_speed_leaves_v_max_is_refused():
    B, M, E = (
        [-0.066, 0.385, -0.339],
        [0.526, -0.054, -0.369],
        [0.02224190309780094, 0.3195638596450205, -0.34347171724769326],
    )
    old = _legacy().plan_loop(B, M, E, v_max=1, radius=1e-4)
    arc = old.sample(np.linspace(*old.timing.boundaries[2:4], 2001))
    assert np.abs(np.linalg.norm(arc.velocity, axis=1) - 1.0).max() > 1e-7  # main: |v| off v_max by 3e-7
    with pytest.raises(DegenerateCorner, match=r"loop speed would leave v_max by 3e-07 relative"):
        corner_geometry(B, M, E, radius=1e-4)
