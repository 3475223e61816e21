"""``POST /fit`` (how fast one arm can go along the path) and ``POST /compare`` (which corner strategy) through
FastAPI's test client: the bodies equal to ``loopkin fit --json`` and ``loopkin compare --json`` for the same
inputs; the fitted speed checked over HTTP with ``/solve`` (passes at it, fails just above on the named limit); the
scaling of the speed with a velocity limit sent in the body; the loop strategy of /compare and its radius sweep at
the plan's radius against /fit of the same loop; an infeasible path; every bad input as one line naming the field."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from cli_run import run as cli  # the in-process CLI runner beside the tests
from cli_run import run_json
from loopkin.feasibility import STRATEGIES
from loopkin.robots import ARM_NAMES, arm_spec
from loopkin.service import models
from loopkin.service.app import create_app


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    # the context runs the lifespan (the arms are loaded); 127.0.0.1: a Host the app answers to (not "testserver")
    with TestClient(create_app(), base_url="http://127.0.0.1") as c:
        yield c


@pytest.mark.parametrize("name", [*ARM_NAMES, "ur5"])
def test_fit_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str], name: str) -> None:
    code, out, err = cli(capsys, "fit", "--json", "--arm", name)
    r = client.post("/fit", json={"arm": name})
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)  # the same numbers, bit for bit
    doc = models.FitResponse.model_validate(r.json())  # the documented schema holds (extra fields forbidden)
    joints = arm_spec(name).joint_names if name in ARM_NAMES else list(doc.utilisation)
    assert doc.feasible and doc.v_max > 0 and doc.binding.joint in joints and doc.samples >= 1500


def test_fit_with_options_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "--arm",
        "anthropomorphic",
        "--branch",
        "front_elbow_up",
        "--base",
        "0.1,0.12,0.67,0.7",
        "--radius",
        "0.012",
        "--samples",
        "400",
        "--jerk-impulses",
        "ignore",
    ]
    body = {
        "arm": "anthropomorphic",
        "branch": "front_elbow_up",
        "base": [0.1, 0.12, 0.67, 0.7],
        "radius": 0.012,
        "fit_samples": 400,
        "jerk_impulses": "ignore",
    }
    code, out, err = cli(capsys, "fit", "--json", *argv)
    r = client.post("/fit", json=body)
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)
    assert r.json()["base"]["option"] == "0.1,0.12,0.67,0.7" and r.json()["samples"] >= 400


def _binding_error(client: TestClient, body: dict[str, Any]) -> dict[str, Any] | None:
    r = client.post("/solve", json={**body, "validate": False})
    if r.status_code == 200:
        return None
    assert r.status_code == 422, r.text
    error: dict[str, Any] = r.json()["error"]
    return error


@pytest.mark.parametrize("name", ARM_NAMES)
def test_solve_passes_at_the_fitted_speed_and_fails_just_above(client: TestClient, name: str) -> None:
    """The speed /fit gives, sent to /solve (dt 0.1 ms: the sampled peak is within ~1e-5 of the true one, well
    inside the 1e-3 step): passes at it, fails at 1.001× it on the joint and quantity /fit names."""
    fitted = client.post("/fit", json={"arm": name}).json()
    v, binding = fitted["v_max"], fitted["binding"]
    assert _binding_error(client, {"arm": name, "vmax": v, "dt": 1e-4}) is None
    error = _binding_error(client, {"arm": name, "vmax": 1.001 * v, "dt": 1e-4})
    assert error is not None and error["kind"] == "JointLimitExceeded"
    assert (error["joint"], error["quantity"]) == (binding["joint"], binding["quantity"])


def test_a_velocity_limit_in_the_body_scales_the_speed(
    client: TestClient, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Joint velocity is v × (a function of the path alone), so halving the binding joint's velocity limit halves
    the fastest speed where velocity binds (to the fit's refinement accuracy, stated in the response: 1e-6
    relative allowed). The body limits give the CLI's ``--limits FILE`` answer."""
    plain = client.post("/fit", json={"arm": "anthropomorphic"}).json()
    joint, quantity = plain["binding"]["joint"], plain["binding"]["quantity"]
    assert quantity == "velocity"
    limit = client.get("/arms/anthropomorphic/limits").json()
    (row,) = [j for j in limit["joints"] if j["joint"] == joint]
    half = row["velocity"] / 2
    body = {"arm": "anthropomorphic", "limits": {"joints": [{"joint": joint, "velocity": half}]}}
    r = client.post("/fit", json=body)
    assert r.status_code == 200, r.text
    tight = r.json()
    assert (tight["binding"]["joint"], tight["binding"]["quantity"]) == (joint, "velocity")
    assert tight["v_max"] == pytest.approx(plain["v_max"] / 2, rel=1e-6)
    path = tmp_path / "half.toml"
    path.write_text(f"[joints.{joint}]\nvelocity = {half!r}\n")
    from_file = run_json(capsys, "fit", "--json", "--arm", "anthropomorphic", "--limits", str(path))
    # Where the velocity limits come from differs, as it should: the file's path, the request's limits.
    assert from_file["limits_sources"].pop("velocity") == str(path)
    assert tight["limits_sources"].pop("velocity") == "the request's limits"
    assert from_file == tight


def test_a_path_no_speed_makes_feasible_is_200_with_the_reason(
    client: TestClient, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """An effort limit below what gravity alone needs (the anthropomorphic shoulder holds its links up): no speed
    is feasible. 200 with ``feasible: false``, ``v_max`` 0 and the reason, as ``loopkin fit`` (which exits 1)."""
    body = {"arm": "anthropomorphic", "limits": {"joints": [{"joint": "theta2", "effort": 1e-3}]}}
    r = client.post("/fit", json=body)
    assert r.status_code == 200, r.text
    doc = models.FitResponse.model_validate(r.json())
    assert not doc.feasible and doc.v_max == 0 and doc.cycle_time is None
    assert doc.binding.joint == "theta2" and doc.binding.quantity == "effort" and doc.binding.reason
    path = tmp_path / "weak.toml"
    path.write_text("[joints.theta2]\neffort = 1e-3\n")
    code, out, _ = cli(capsys, "fit", "--json", "--arm", "anthropomorphic", "--limits", str(path))
    from_file, doc_json = json.loads(out), r.json()
    assert from_file["limits_sources"].pop("effort") == str(path)
    assert doc_json["limits_sources"].pop("effort") == "the request's limits"
    assert code == 1 and from_file == doc_json


@pytest.mark.parametrize(
    ("body", "status", "parameter", "fragment"),
    [
        ({"arm": "scara", "fit_samples": 5}, 422, "fit_samples", "at least 10"),
        ({"arm": "scara", "fit_samples": "many"}, 422, "fit_samples", "a whole number"),
        ({"arm": "scara", "fit_samples": 1.5}, 422, "fit_samples", "a whole number"),
        ({"arm": "scara", "fit_samples": True}, 422, "fit_samples", "a whole number"),
        ({"arm": "scara", "fit_samples": 10**6}, 413, "fit_samples", "at most 100000"),
        ({"arm": "scara", "jerk_impulses": "maybe"}, 422, "jerk_impulses", "'infeasible' or 'ignore'"),
        ({"arm": "scara", "jerk_impulses": 1}, 422, "jerk_impulses", "infeasible or ignore"),
        ({"arm": "all"}, 422, "arm", "anthropomorphic"),
        ({"arm": "puma"}, 422, "arm", "anthropomorphic"),
        ({}, 422, "arm", "an arm name"),
        ({"arm": "scara", "samples": True}, 422, "samples", "only the fields"),
        ({"arm": "scara", "base": [0, 0]}, 422, "base", "x,y,z"),
        ({"arm": "scara", "ik": "magic"}, 422, "ik", "analytic"),
        ({"arm": "scara", "radius": -1}, 422, "radius", "> 0"),
    ],
)
def test_bad_fit_input_is_one_line_naming_the_field(
    client: TestClient, body: Any, status: int, parameter: str, fragment: str
) -> None:
    r = client.post("/fit", json=body)
    assert r.status_code == status, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and fragment in f"{e.problem}; {e.expected}", e
    assert "\n" not in e.message and e.message.startswith(f"{parameter}: ")


def test_an_arm_that_cannot_follow_the_path_is_422(client: TestClient) -> None:
    r = client.post("/fit", json={"arm": "scara", "base": [0, 0, 0]})  # the path is out of the SCARA's reach
    e = r.json()["error"]
    assert r.status_code == 422 and e["kind"] == "UnreachablePoint"
    assert e["quantity"] == "distance outside the workspace" and e["value"] > 0


def test_the_route_list_of_the_404_answer_is_every_route_served() -> None:
    """A 404 or 405 names the routes (``ROUTES``): exactly those the app serves, /fit among them."""
    from fastapi.routing import APIRoute

    from loopkin.service.app import ROUTES

    app = create_app()
    served = {
        f"{method} {route.path}" for route in app.routes if isinstance(route, APIRoute) for method in route.methods
    }
    documented = {"GET /docs", "GET /redoc", "GET /docs/assets/{name}", "GET /openapi.json"}  # not APIRoutes
    assert served == set(ROUTES) - documented and {"POST /fit", "POST /compare", "POST /place"} <= served


def test_compare_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "compare", "--json")  # every strategy on the paper's three arms
    r = client.post("/compare", json={})
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)
    doc = models.CompareResponse.model_validate(r.json())
    assert {(row["arm"], row["strategy"]) for row in doc.rows} == {(a, s) for a in ARM_NAMES for s in STRATEGIES}
    assert doc.common_speed == 0.25 and doc.radius_sweep == [] and doc.missing == {}


def test_compare_with_options_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "--arm",
        "cartesian",
        "--samples",
        "200",
        "--strategies",
        "loop,stop",
        "--radii",
        "0.005,0.01",
        "--vmax",
        "0.3",
    ]
    body = {"arm": "cartesian", "fit_samples": 200, "strategies": ["loop", "stop"], "radii": [0.005, 0.01], "vmax": 0.3}
    code, out, err = cli(capsys, "compare", "--json", *argv)
    r = client.post("/compare", json=body)
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)
    assert [(row["strategy"], row["speed"]) for row in r.json()["rows"]] == [
        ("loop", "fastest"),
        ("stop", "fastest"),
        ("loop", "common"),
        ("stop", "common"),
    ]
    (sweep,) = r.json()["radius_sweep"]
    assert sweep["arm"] == "cartesian" and sweep["radius"] == [0.005, 0.01]


@pytest.mark.parametrize("name", ARM_NAMES)
def test_the_loop_of_compare_and_its_radius_sweep_agree_with_fit(client: TestClient, name: str) -> None:
    """Two other routes to the same number: /compare's loop strategy (planned as a polyline corner) and its
    radius sweep at the plan's own radius (the middle of the default 9) against /fit of the paper's loop (the
    paper's planner) at the same samples: the fastest speed agrees to 1e-9 relative (measured: equal to the last
    bits or within ~1e-15; both refine to ~1e-10)."""
    r = client.post("/compare", json={"arm": name, "strategies": ["loop"], "radius_sweep": True, "fit_samples": 600})
    assert r.status_code == 200, r.text
    doc = r.json()
    (loop_fit,) = [f for f in doc["fits"] if f["strategy"] == "loop"]
    (sweep,) = doc["radius_sweep"]
    radius = client.post("/plan", json={}).json()["geometry"]["R"]
    assert len(sweep["radius"]) == 9 and sweep["radius"][4] == pytest.approx(radius, rel=1e-15)
    assert sweep["radius"][0] == pytest.approx(radius / 4, rel=1e-15)
    assert sweep["radius"][-1] == pytest.approx(radius * 4, rel=1e-15)
    fitted = client.post("/fit", json={"arm": name, "fit_samples": 600}).json()
    assert loop_fit["v_max"] == pytest.approx(fitted["v_max"], rel=1e-9)
    assert (loop_fit["binding"]["joint"], loop_fit["binding"]["quantity"]) == (
        fitted["binding"]["joint"],
        fitted["binding"]["quantity"],
    )
    at_radius = client.post("/fit", json={"arm": name, "fit_samples": 600, "radius": sweep["radius"][4]}).json()
    assert sweep["v_max"][4] == pytest.approx(at_radius["v_max"], rel=1e-9)


@pytest.mark.parametrize(
    ("body", "parameter", "fragment"),
    [
        ({"corners": "blend"}, "corners", "strategies"),
        ({"transition": "clothoid"}, "transition", "clothoid_loop"),
        ({"strategies": []}, "strategies", "loop, clothoid_loop, blend, stop"),
        ({"strategies": ["zigzag"]}, "strategies", "unknown strategy 'zigzag'"),
        ({"strategies": "loop"}, "strategies", "a list of corner strategies"),
        ({"radii": []}, "radii", "1 to 100 radii"),
        ({"radii": [0.01, -1]}, "radii", "each a finite number > 0"),
        ({"radii": [0.01] * 101}, "radii", "1 to 100 radii"),
        ({"strategies": ["blend", "stop"], "radii": [0.01]}, "radii", "strategies with loop"),
        ({"radius_sweep": "yes"}, "radius_sweep", "true or false"),
        ({"fit_samples": 5}, "fit_samples", "at least 10"),
        ({"jerk_impulses": "maybe"}, "jerk_impulses", "'infeasible' or 'ignore'"),
        ({"base": [0, 0, 1]}, "base", "a single arm"),
        ({"arm": "puma"}, "arm", "anthropomorphic"),
    ],
)
def test_bad_compare_input_is_one_line_naming_the_field(
    client: TestClient, body: Any, parameter: str, fragment: str
) -> None:
    r = client.post("/compare", json=body)
    assert r.status_code == 422, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and fragment in f"{e.problem}; {e.expected}", e
    assert "\n" not in e.message and e.message.startswith(f"{parameter}: ")


SEARCH = {"maxiter": 4, "popsize": 3}  # a small search: ~80 fits, under a second


@pytest.mark.parametrize(
    ("name", "extra", "argv"),
    [
        ("scara", {}, []),
        (
            "cartesian",
            {"reach": 0, "objective": "manipulability", "seed": 7},
            ["--reach", "0", "--objective", "manipulability", "--seed", "7"],
        ),
    ],
)
def test_place_equals_the_cli_json(
    client: TestClient, capsys: pytest.CaptureFixture[str], name: str, extra: dict[str, Any], argv: list[str]
) -> None:
    code, out, err = cli(capsys, "place", "--json", "--arm", name, "--maxiter", "4", "--popsize", "3", *argv)
    r = client.post("/place", json={"arm": name, **SEARCH, **extra})
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)  # the same seeded search, the same numbers
    doc = models.PlaceResponse.model_validate(r.json())
    assert doc.best[0].score >= doc.default.score and doc.base == doc.best[0].option
    assert doc.objective == extra.get("objective", "vmax")


def test_the_placement_found_is_what_fit_gives_at_that_base(client: TestClient) -> None:
    """The best base /place reports, sent back to /fit as ``base`` (x, y, z, yaw): the same fastest speed as the
    placement's own fit (1e-9 relative: the same fit at the same pose), which beats the default base's; and
    /solve at the placement passes at that speed."""
    doc = client.post("/place", json={"arm": "scara", **SEARCH}).json()
    best = doc["best"][0]
    base = [*best["xyz"], best["yaw"]]
    fitted = client.post("/fit", json={"arm": "scara", "base": base}).json()
    assert fitted["v_max"] == pytest.approx(best["fit"]["v_max"], rel=1e-9) and best["score"] == best["fit"]["v_max"]
    default = client.post("/fit", json={"arm": "scara"}).json()
    assert doc["improved"] == (fitted["v_max"] > default["v_max"] * (1 + 1e-6))
    assert default["v_max"] == pytest.approx(doc["default"]["score"], rel=1e-9)
    r = client.post("/solve", json={"arm": "scara", "base": base, "vmax": fitted["v_max"], "validate": False})
    assert r.status_code == 200, r.text


@pytest.mark.parametrize(
    ("body", "parameter", "fragment"),
    [
        ({"objective": "speed"}, "objective", "vmax or manipulability"),
        ({"reach": -0.1}, "reach", ">= 0"),
        ({"yaw_range": "wide"}, "yaw_range", ">= 0 [rad]"),
        ({"seed": -1}, "seed", "from 0 to 4294967295"),
        ({"seed": 1.5}, "seed", "from 0 to 4294967295"),
        ({"maxiter": 0}, "maxiter", "from 1 to 1000"),
        ({"popsize": 1001}, "popsize", "from 1 to 1000"),
        ({"maxiter": 1000}, "maxiter", "at most 2500"),
        ({"arm": "all"}, "arm", "anthropomorphic"),
        ({"arm": "scara", "base": [0, 0]}, "base", "x,y,z"),
    ],
)
def test_bad_place_input_is_one_line_naming_the_field(
    client: TestClient, body: Any, parameter: str, fragment: str
) -> None:
    r = client.post("/place", json={"arm": "scara", **body})
    assert r.status_code == 422, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and fragment in f"{e.problem}; {e.expected}", e
    assert "\n" not in e.message and e.message.startswith(f"{parameter}: ")
