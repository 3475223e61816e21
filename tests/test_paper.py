"""The paper's numerical example (§3, Table 1) at the paper's printed precision.

Two printed values do not follow from the others; they are pinned at the values that do follow, and the reason
is in the README ("Two numbers in the paper") and here:
- p_BM is printed 4.46156e4 m/s⁹; Eq. (9) gives 4.46516e4 (the printed value swaps two digits). Eq. (6) holds for
  4.46516e4 (peak speed exactly v_max), not for 4.46156e4.
- t_e is printed 0.815 s; Eq. (14) gives 0.81368 s. 0.815 is the sum of the printed, already rounded times
  0.328 + 0.072 + 0.146 + 0.072 + 0.197.
"""

import math

import numpy as np
import pytest

from loopkin import plan_loop
from loopkin.timing import PEAK_SPEED_FACTOR

#: Table 1 as printed in the paper: the one place the tests type the corner (the others take it from
#: loopkin.paper through tests/paper_corner.py; test_the_library_holds_table_1 ties the two).
PAPER = {"B": (0.5, 0.5, 1.0), "M": (0.54, 0.53, 1.0), "E": (0.54, 0.5, 1.0)}
PAPER_DELTA, PAPER_VMAX = 0.02, 0.25  # [m], [m/s]


@pytest.fixture(scope="module")
def plan():
    return plan_loop(PAPER["B"], PAPER["M"], PAPER["E"], vmax=PAPER_VMAX, delta=PAPER_DELTA)


def test_the_library_holds_table_1():
    """loopkin.paper (every command's default; tests/paper_corner.py) is Table 1 exactly, as typed above."""
    import paper_corner
    from loopkin import paper

    assert (PAPER["B"], PAPER["M"], PAPER["E"]) == (paper.PAPER_B, paper.PAPER_M, paper.PAPER_E)
    assert (paper.PAPER_DELTA, paper.PAPER_VMAX) == (PAPER_DELTA, PAPER_VMAX)
    assert (PAPER["B"], PAPER["M"], PAPER["E"]) == paper_corner.CORNER
    assert (paper_corner.DELTA, paper_corner.VMAX) == (PAPER_DELTA, PAPER_VMAX)


def printed(value: float, text: str) -> bool:
    """True when ``value`` rounds to the printed decimal ``text`` (half a unit in its last digit)."""
    mantissa = text.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    return abs(value - float(text)) <= 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9)


@pytest.mark.parametrize(
    ("point", "xyz"),
    [("T1", ("0.554", "0.541", "1")), ("T2", ("0.54", "0.548", "1")), ("O1", ("0.549", "0.548", "1"))],
)
def test_table1_points(plan, point, xyz):
    value = getattr(plan.geometry, point)
    assert all(printed(v, text) for v, text in zip(value, xyz, strict=True)), (point, value)


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("R", "8.944e-3"),
        ("beta", "4.069"),
        ("beta_b", "1.107"),
        ("ds_BM", "0.05"),
        ("ds_MT1", "0.0179"),
        ("ds_T2M", "0.0179"),
        ("ds_ME", "0.03"),
        ("total", "0.152"),
        ("arc", "0.036"),  # the paper's "path on the loop" Δs^A = βR, the arc T1→T2
    ],
)
def test_geometry_numbers(plan, name, text):
    assert printed(getattr(plan.geometry, name), text), (name, getattr(plan.geometry, name))


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("t_BM", "0.328"),
        ("t_MT1", "0.072"),
        ("t_A", "0.146"),
        ("t_T2M", "0.072"),
        ("t_ME", "0.197"),
        ("p_ME", "2.65844e6"),
        ("tau", "0.42"),
    ],
)
def test_timing_numbers(plan, name, text):
    assert printed(getattr(plan.timing, name), text), (name, getattr(plan.timing, name))


def test_p_BM_is_a_digit_swap_of_the_printed_value(plan):
    p = plan.timing.p_BM
    assert not printed(p, "4.46156e4")
    assert printed(p, "4.46516e4")
    # Independent check: with p_BM the peak speed of Eq. (6) is v_max; with the printed value it is not.
    t_f = 2 * plan.timing.t_BM
    assert p * t_f**8 / PEAK_SPEED_FACTOR == pytest.approx(PAPER_VMAX, rel=1e-12)
    assert abs(4.46156e4 * t_f**8 / PEAK_SPEED_FACTOR - PAPER_VMAX) > 1e-4  # the printed value misses v_max by 2e-4


def test_t_e_is_the_sum_of_rounded_times(plan):
    tm = plan.timing
    assert not printed(tm.t_e, "0.815")
    assert printed(tm.t_e, "0.8137")
    assert math.fsum([0.328, 0.072, 0.146, 0.072, 0.197]) == pytest.approx(0.815, abs=1e-12)


def test_passes_through_M_twice(plan):
    tm = plan.timing
    samples = plan.sample([tm.t_M1, tm.t_M2])
    np.testing.assert_allclose(samples.position, [PAPER["M"]] * 2, atol=1e-15)  # atol: rounding of O(1) m values
    assert tm.t_M2 - tm.t_M1 == pytest.approx(tm.t_MT1 + tm.t_A + tm.t_T2M, abs=1e-15)
