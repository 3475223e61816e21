"""The 7th-degree polynomial law (Eqs. 1-3, 6, 7, 9) against the paper's closed forms and finite differences."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from loopkin.timing import ConstantSpeedLaw, Poly7Law

lengths = st.floats(min_value=1e-3, max_value=5.0)
speeds = st.floats(min_value=1e-2, max_value=5.0)


def paper_profiles(p, t_f, t):
    """Eqs. (1)-(3) typed in as the paper prints them."""
    a = -p * t**2 * (t - 0.5 * t_f) ** 3 * (t - t_f) ** 2
    v = -p * (
        t**8 / 8
        - t_f * t**7 / 2
        + 19 * t_f**2 * t**6 / 24
        - 5 * t_f**3 * t**5 / 8
        + t_f**4 * t**4 / 4
        - t_f**5 * t**3 / 24
    )
    s = -p * (
        t**9 / 72
        - t_f * t**8 / 16
        + 19 * t_f**2 * t**7 / 168
        - 5 * t_f**3 * t**6 / 48
        + t_f**4 * t**5 / 20
        - t_f**5 * t**4 / 96
    )
    return s, v, a


@given(lengths, speeds)
def test_matches_the_printed_polynomials(length, v_max):
    law = Poly7Law.for_segment(length, v_max)
    t = np.linspace(0.0, law.t_f, 101)
    s, v, a, _ = law.sample(t)
    s_ref, v_ref, a_ref = paper_profiles(law.p, law.t_f, t)
    # Tolerances: 1e-10 of each quantity's scale. The expanded forms of Eqs. (2)-(3) cancel terms of size ~p t_f^9
    # near t_f, so they carry ~1e3 ulp of rounding; our normalised form carries ~10.
    np.testing.assert_allclose(s, s_ref, atol=1e-10 * 2 * length)
    np.testing.assert_allclose(v, v_ref, atol=1e-10 * v_max)
    np.testing.assert_allclose(a, a_ref, atol=1e-10 * v_max / law.t_half)


@given(lengths, speeds)
def test_half_profile_covers_the_segment_at_peak_v_max(length, v_max):
    law = Poly7Law.for_segment(length, v_max)
    s, v, a, j = law.sample(np.array([0.0, law.t_half, law.t_f]))
    np.testing.assert_allclose(s, [0.0, length, 2 * length], rtol=1e-12, atol=0)  # Eq. (6)/(7)
    np.testing.assert_allclose(v, [0.0, v_max, 0.0], rtol=0, atol=1e-12 * v_max)  # Eq. (6)
    # a and jerk vanish at both ends and at the middle (roots of multiplicity 2, 3, 2 in Eq. 1).
    np.testing.assert_allclose(a, 0.0, atol=1e-12 * v_max / law.t_half)
    np.testing.assert_allclose(j, 0.0, atol=1e-12 * v_max / law.t_half**2)
    # Eq. (4): the speed never exceeds v_max.
    v_all = law.sample(np.linspace(0, law.t_f, 1001))[1]
    assert np.all(v_all <= v_max * (1 + 1e-12)) and np.all(v_all >= -1e-12 * v_max)


@given(lengths, speeds)
def test_derivatives_match_finite_differences(length, v_max):
    law = Poly7Law.for_segment(length, v_max)
    h = 1e-5 * law.t_f
    t = np.linspace(h, law.t_f - h, 57)
    lo, mid, hi = law.sample(t - h), law.sample(t), law.sample(t + h)
    fd = (hi - lo) / (2 * h)  # central difference, error ≈ h²/6 · next derivative
    scales = [length, v_max, v_max / law.t_half, v_max / law.t_half**2, v_max / law.t_half**3]
    for order in range(3):
        # Tolerance 1e-6 of the derivative's scale: h²/6 · |d³x| / scale ≈ 1e-10 · 100, plus rounding.
        np.testing.assert_allclose(fd[order], mid[order + 1], atol=1e-6 * scales[order + 1])


def test_constant_speed_law():
    out = ConstantSpeedLaw(0.3).sample(np.array([0.0, 1.0, 2.5]))
    np.testing.assert_array_equal(out, [[0.0, 0.3, 0.75], [0.3] * 3, [0.0] * 3, [0.0] * 3])


def test_eq7_and_eq9_for_the_paper_segment():
    law = Poly7Law.for_segment(0.05, 0.25)
    assert law.t_half == pytest.approx(105 / 64 * 0.05 / 0.25, rel=1e-15)
    assert law.p == pytest.approx(315 * 0.05 / (8 * law.t_half**9), rel=1e-15)
