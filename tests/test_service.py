"""The HTTP API's contract through FastAPI's test client: every endpoint, every error class, and the bodies of
``/plan`` and ``/solve`` equal to the CLI's JSON (and CSV, and replay page) for the same inputs."""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

import paper_corner
from cli_run import run as cli  # the in-process CLI runner beside the tests
from loopkin import __version__, api
from loopkin.robots import ARM_NAMES, arm_spec
from loopkin.service import models
from loopkin.service.app import MAX_BODY_BYTES, MAX_SAMPLES, create_app


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    # the context runs the lifespan (the arms are loaded); 127.0.0.1: a Host the app answers to (not "testserver")
    with TestClient(create_app(), base_url="http://127.0.0.1") as c:
        yield c


def over_http(cli_json: str) -> Any:
    """The CLI's JSON document of one arm as the service writes it: the same, but its URDF named by the file's name
    (the service gives no server path unless asked: GET /health?verbose)."""
    doc = json.loads(cli_json)
    assert Path(doc["urdf"]).is_absolute()  # the CLI's is a path of this machine
    return {**doc, "urdf": Path(doc["urdf"]).name}


def test_health_names_version_and_loaded_arms(client: TestClient) -> None:
    r = client.get("/health")
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    doc = models.Health.model_validate(r.json())
    assert doc.status == "ok" and doc.version == __version__ and sorted(doc.arms_loaded) == sorted(ARM_NAMES)


def test_arms_lists_the_registry(client: TestClient, arms: dict[str, Any]) -> None:
    r = client.get("/arms")
    assert r.status_code == 200
    doc = r.json()
    assert list(doc) == list(ARM_NAMES)
    for name, entry in doc.items():
        spec, arm = arm_spec(name), arms[name]
        assert [j["name"] for j in entry["joints"]] == list(spec.joint_names)
        assert entry["branches"] == list(spec.branches) and entry["default_branch"] == spec.default_branch
        assert entry["tool_frame"] == spec.tool_frame
        np.testing.assert_array_equal(entry["default_base"], spec.default_base.homogeneous)
        # Limits as the URDF gives them (Pinocchio's model), acceleration and jerk unknown (null).
        np.testing.assert_array_equal(entry["limits"]["position_lower"], arm.model.lowerPositionLimit)
        np.testing.assert_array_equal(entry["limits"]["velocity"], arm.model.velocityLimit)
        np.testing.assert_array_equal(entry["limits"]["effort"], arm.model.effortLimit)
        assert entry["limits"]["acceleration"] == [None] * arm.nq


PLAN_CASES = [
    ({}, []),
    (
        {"B": [0, 0, 0], "M": [1, 0, 0], "E": [1, 1, 0], "radius": 0.1, "vmax": 2},
        ["--B", "0,0,0", "--M", "1,0,0", "--E", "1,1,0", "--radius", "0.1", "--vmax", "2"],
    ),
    ({"delta": 0.01, "vmax": 0.1, "dt": 0.01}, ["--delta", "0.01", "--vmax", "0.1", "--dt", "0.01"]),
]


@pytest.mark.parametrize(("body", "argv"), PLAN_CASES)
def test_plan_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str], body: Any, argv: Any) -> None:
    code, out, _ = cli(capsys, "plan", "--json", *argv)
    r = client.post("/plan", json=body)
    assert code == 0 and r.status_code == 200
    assert r.json() == json.loads(out)  # exact: both write floats with their shortest round-trip repr
    models.PlanResponse.model_validate(r.json())  # and the documented schema holds (extra fields forbidden)


def test_plan_samples_are_the_planned_columns(client: TestClient) -> None:
    r = client.post("/plan", json={"samples": True, "dt": 0.002})
    doc = models.PlanResponse.model_validate(r.json())
    assert doc.samples is not None
    expected = api.plan(api.PlanRequest(dt=0.002)).samples
    s = r.json()["samples"]
    for name in ("t", "position", "velocity", "acceleration", "jerk", "distance"):
        np.testing.assert_array_equal(np.array(s[name]), getattr(expected, name), err_msg=name)  # bit for bit
    assert [s["segments"][i] for i in s["segment"]] == expected.segment_names


@pytest.mark.parametrize(("path", "argv"), [("/plan", ["plan"]), ("/solve", ["solve", "--arm", "scara"])])
def test_csv_is_the_cli_file(
    client: TestClient, capsys: pytest.CaptureFixture[str], tmp_path: Path, path: str, argv: list[str]
) -> None:
    out = tmp_path / "cli.csv"
    code, _, _ = cli(capsys, *argv, "--dt", "0.0005", "--csv", str(out))
    body = {"dt": 0.0005, **({"arm": "scara"} if path == "/solve" else {})}
    r = client.post(path, json=body, headers={"Accept": "text/csv"})
    assert code == 0 and r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    assert r.content == out.read_bytes()  # byte for byte; 1628 rows, streamed in pieces of 4096 rows or fewer


@pytest.mark.parametrize("name", ARM_NAMES)
def test_solve_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str], name: str) -> None:
    code, out, _ = cli(capsys, "solve", "--json", "--arm", name)
    r = client.post("/solve", json={"arm": name})
    assert code == 0 and r.status_code == 200
    assert r.json() == over_http(out)  # the service's single-threaded RNEA gives the same numbers, bit for bit
    doc = models.SolveResponse.model_validate(r.json())
    assert doc.passed and len(doc.checks) == 10 and doc.samples is None


def test_solve_with_options_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["--arm", "anthropomorphic", "--branch", "front_elbow_up", "--base", "0.1,0.12,0.67,0.7", "--vmax", "0.2"]
    code, out, err = cli(capsys, "solve", "--json", *argv)
    body = {"arm": "anthropomorphic", "branch": "front_elbow_up", "base": [0.1, 0.12, 0.67, 0.7], "vmax": 0.2}
    r = client.post("/solve", json=body)
    assert code == 0, err
    assert r.status_code == 200 and r.json() == over_http(out)


def test_solve_samples_are_the_joint_motion(client: TestClient, arms: dict[str, Any]) -> None:
    r = client.post("/solve", json={"arm": "cartesian", "validate": False, "samples": True})
    assert r.status_code == 200
    doc = models.SolveResponse.model_validate(r.json())
    assert doc.checks == {} and doc.samples is not None
    s = r.json()["samples"]
    result = api.solve(api.SolveRequest(arm="cartesian", validate=False))
    (solution,) = result.solutions
    for name, expected in api.SolveResult.columns(solution).items():
        np.testing.assert_array_equal(np.array(s[name]), expected, err_msg=name)  # bit for bit
    # Independent of the solver: the FK tool position is the planned path (1e-12 m: the IK's round-off).
    np.testing.assert_allclose(np.array(s["tool"]), result.samples.position, atol=1e-12)


def _without_uuids(page: str) -> list[bytes]:
    """The page's meshcat commands (base64 msgpack, one per line), raw, with every UUID blanked."""
    import base64
    import re

    encoded = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', page, flags=re.MULTILINE)
    uuid = re.compile(rb"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")
    return [uuid.sub(b"-" * 36, base64.b64decode(item)) for item in encoded]


def test_replay_is_the_cli_page(client: TestClient, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "replay.html"
    code, _, _ = cli(capsys, "replay", "--arm", "scara", "--html", str(out), "--dt", "0.005", "--slowdown", "2")
    r = client.post("/replay", json={"arm": "scara", "dt": 0.005, "speed": 2})
    assert code == 0 and r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    page, expected = r.text, out.read_text(encoding="utf-8")
    # The same page but for the random UUIDs meshcat gives each object: compare the decoded scene commands.
    assert page.split("[", 1)[0] == expected.split("[", 1)[0]  # head and inlined viewer
    assert _without_uuids(page) == _without_uuids(expected) and len(_without_uuids(page)) > 10


# The CLI's bad inputs as JSON: the HTTP error carries the same one-line message as the CLI's stderr.
SAME_WORDS = [
    ("plan", {"E": [0.58, 0.56, 1]}, ["--E", "0.58,0.56,1"]),
    ("plan", {"E": [0.54, 0.53, 1]}, ["--E", "0.54,0.53,1"]),
    ("plan", {"delta": -1}, ["--delta", "-1"]),
    ("plan", {"radius": 0}, ["--radius", "0"]),
    ("plan", {"vmax": 1e-300}, ["--vmax", "1e-300"]),
    ("plan", {"vmax": 1e300}, ["--vmax", "1e300"]),
    ("plan", {"dt": 0}, ["--dt", "0"]),
    ("plan", {"dt": -0.001}, ["--dt=-0.001"]),
    ("solve", {"arm": "scara", "branch": "sideways"}, ["--arm", "scara", "--branch", "sideways"]),
    ("solve", {"arm": "anthropomorphic", "B": [2, 2, 1]}, ["--arm", "anthropomorphic", "--B", "2,2,1"]),
    ("solve", {"arm": "cartesian", "E": [0.54, 0.53, 1]}, ["--arm", "cartesian", "--E", "0.54,0.53,1"]),
    ("solve", {"arm": "scara", "base": [0, 0, 0]}, ["--arm", "scara", "--base", "0,0,0"]),
    ("solve", {"arm": "anthropomorphic", "radius": 1e-9}, ["--arm", "anthropomorphic", "--radius", "1e-9"]),
    ("solve", {"arm": "scara", "dt": 0.1}, ["--arm", "scara", "--dt", "0.1"]),
    ("solve", {"arm": "scara", "vmax": 5, "dt": 0.0005}, ["--arm", "scara", "--vmax", "5", "--dt", "0.0005"]),
    ("solve", {"arm": "xarm7", "hold": {"joint9": 0.1}}, ["--arm", "xarm7", "--hold", "joint9=0.1"]),
    ("solve", {"arm": "xarm7", "home": {"joint2": 9}}, ["--arm", "xarm7", "--home", "joint2=9"]),
    (
        "solve",
        {"arm": "xarm7", "home": {"joint2": 0.1}, "hold": {"joint2": 0.2}},
        ["--arm", "xarm7", "--home", "joint2=0.1", "--hold", "joint2=0.2"],
    ),
    ("solve", {"arm": "scara", "home": {"theta1": 0}}, ["--arm", "scara", "--home", "theta1=0"]),
]


@pytest.mark.parametrize(("command", "body", "argv"), SAME_WORDS)
def test_errors_have_the_cli_words(
    client: TestClient, capsys: pytest.CaptureFixture[str], command: str, body: Any, argv: list[str]
) -> None:
    from loopkin.cli.common import FLAGS, one_line

    code, out, err = cli(capsys, command, *argv)
    r = client.post(f"/{command}", json=body)
    assert r.status_code == 422, r.text
    e = r.json()["error"]
    # Exit 1 for an infeasible motion, 2 for bad input (issue 8's rule); both front ends carry the library's words,
    # the CLI with its option as the subject and the options of the hint appended.
    infeasible = {"UnreachablePoint", "JointLimitExceeded", "SingularConfiguration", "BranchLost", "JerkImpulse"}
    assert code == (1 if e["kind"] in infeasible else 2) and out == ""
    http, parameter = e["message"], e["parameter"]
    if parameter in FLAGS and parameter != "path" and http.startswith(f"{parameter}:"):
        http = FLAGS[parameter] + http[len(parameter) :]
        if parameter.islower():  # the CLI's rule: `expected dt <= …` → `expected --dt <= …`; E stays the point
            http = http.replace(f"; expected {parameter} ", f"; expected {FLAGS[parameter]} ")
    for name in (name for name in FLAGS if "_" in name):  # and a Python name is its option anywhere in the line
        http = re.sub(rf"(?<![\w-]){name}\b", FLAGS[name], http)
    assert err.split(" (options: ")[0].rstrip("\n") == one_line(f"loopkin {command}: error: {http}")
    assert e["parameter"] and e["problem"] and e["parameter"] in e["message"] and "--" not in e["message"]


def test_infeasible_motion_names_quantity_joint_time_value_limit(client: TestClient) -> None:
    r = client.post("/solve", json={"arm": "scara", "vmax": 5, "dt": 0.0005})
    e = r.json()["error"]
    assert r.status_code == 422 and e["kind"] == "JointLimitExceeded"
    assert e["quantity"] == "velocity" and e["joint"] in arm_spec("scara").joint_names
    assert abs(e["value"]) > abs(e["limit"]) > 0 and 0 <= e["t"] <= 10 and e["sample"] == round(e["t"] / 0.0005)
    r = client.post("/solve", json={"arm": "scara", "base": [0, 0, 0]})
    e = r.json()["error"]
    assert r.status_code == 422 and e["kind"] == "UnreachablePoint" and e["sample"] == 0 and e["t"] == 0.0
    assert e["quantity"] == "distance outside the workspace" and e["value"] == pytest.approx(0.635, abs=5e-4)


@pytest.mark.parametrize(
    ("path", "body", "parameter"),
    [
        ("/plan", {"B": [1, 2]}, "B"),
        ("/plan", {"B": "0.5,0.5,1"}, "B"),
        ("/plan", {"vmax": "1"}, "vmax"),
        ("/plan", {"samples": 1}, "samples"),
        ("/plan", {"v_max": 1}, "v_max"),
        ("/plan", {"delta": 0.02, "radius": 0.01}, "delta"),
        ("/plan", [1, 2, 3], "body"),
        ("/solve", {}, "arm"),
        ("/solve", {"arm": "puma"}, "arm"),
        ("/solve", {"arm": "all"}, "arm"),
        ("/solve", {"arm": "scara", "base": [0, 0]}, "base"),
        ("/solve", {"arm": "scara", "validate": "yes"}, "validate"),
        ("/replay", {"branch": "elbow_left"}, "branch"),
        ("/replay", {"base": [0, 0, 1]}, "base"),
        ("/replay", {"arm": "scara", "speed": 0}, "speed"),
    ],
)
def test_bad_input_is_422_naming_the_field(client: TestClient, path: str, body: Any, parameter: str) -> None:
    r = client.post(path, json=body)
    assert r.status_code == 422, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and e.problem and e.expected, e


def test_too_many_samples_and_too_large_bodies_are_413(client: TestClient) -> None:
    r = client.post("/plan", json={"dt": 0.813681 / MAX_SAMPLES})  # t_e / dt + 1 > MAX_SAMPLES
    e = r.json()["error"]
    assert r.status_code == 413 and e["parameter"] == "dt" and str(MAX_SAMPLES) in e["expected"]
    r = client.post("/solve", json={"arm": "scara", "dt": 1e-6})
    assert r.status_code == 413 and r.json()["error"]["parameter"] == "dt"
    big = b'{"B": [0.5, 0.5, 1.0]' + b" " * MAX_BODY_BYTES + b"}"
    r = client.post("/plan", content=big, headers={"Content-Type": "application/json"})
    assert r.status_code == 413 and r.json()["error"]["parameter"] == "body"


@pytest.mark.parametrize(
    ("content", "status"),
    [
        (b"{", 400),
        (b'{"vmax": 0.25,}', 400),
        (b"[" * 100_000 + b"]" * 100_000, 413),  # over the body cap before it is parsed
        (b"[" * 30_000 + b"]" * 30_000, 400),  # too deep for the parser
        (b'{"vmax": ' + b"9" * 5000 + b"}", 400),  # an integer literal too long to convert
        (b'{"vmax": NaN}', 422),
        (b'{"vmax": Infinity}', 422),
        (b'{"vmax": 1e999}', 422),
        (b'{"B": [0.5, 0.5, -Infinity]}', 422),
        (b'{"vmax": 1' + b"0" * 400 + b"}", 422),  # a huge but convertible integer: out of range
        (b"\xff\xfe", 400),
    ],
)
def test_malformed_bodies_are_4xx(client: TestClient, content: bytes, status: int) -> None:
    r = client.post("/plan", content=content, headers={"Content-Type": "application/json"})
    assert r.status_code == status, r.text
    assert r.json()["error"]["problem"]


@pytest.mark.parametrize(
    ("path", "content", "parameter"),
    [
        ("/plan", b'{"vmax": 0.25, "vmax": 0.3}', "vmax"),
        ("/solve", b'{"arm": "xarm7", "hold": {"joint2": 0.1, "joint2": 0.2}}', "hold.joint2"),
        ("/solve", b'{"arm": "xarm7", "home": {"joint3": 0.3}, "hold": {"joint3": 0.3, "joint3": 0.3}}', "hold.joint3"),
        ("/plan", b'{"B": [0.5, 0.5, 1], "corner": {"x": 1, "x": 1}}', "corner.x"),
        (
            "/solve",
            b'{"arm": "scara", "limits": {"joints": [{"joint": "theta1", "effort": 1, "effort": 2}]}}',
            "limits.joints.0.effort",
        ),
    ],
)
def test_a_key_given_twice_is_422_naming_it(client: TestClient, path: str, content: bytes, parameter: str) -> None:
    """JSON parsers keep the last of two equal keys; the service refuses them (the CLI refuses --hold j=1 --hold
    j=2), naming the key's path, even when both values are equal and whatever else the body holds."""
    r = client.post(path, content=content, headers={"Content-Type": "application/json"})
    assert r.status_code == 422, r.text
    error = r.json()["error"]
    assert error["parameter"] == parameter and "twice" in error["message"], error
    once = content.replace(b', "joint2": 0.2', b"").replace(b', "vmax": 0.3', b"")
    if once != content:  # the same body with the key once is not refused for it
        assert "twice" not in client.post(path, content=once, headers={"Content-Type": "application/json"}).text


def test_unknown_routes_and_methods(client: TestClient) -> None:
    r = client.get("/nope")
    assert r.status_code == 404 and "POST /plan" in r.json()["error"]["expected"]
    assert client.get("/plan").status_code == 405
    assert client.post("/health").status_code == 405


def _refs(prop: dict[str, Any]) -> list[str]:
    """The schemas a property refers to: directly, through anyOf (nullable), or as a map's values."""
    candidates = [prop, *prop.get("anyOf", []), prop.get("additionalProperties") or {}]
    return [c["$ref"] for c in candidates if isinstance(c, dict) and "$ref" in c]


def _leaves(schema: dict[str, Any], defs: dict[str, Any], seen: set[str]) -> Iterator[tuple[str, dict[str, Any]]]:
    for name, prop in schema.get("properties", {}).items():
        yield name, prop
        for ref in _refs(prop):
            if ref not in seen:
                seen.add(ref)
                yield from _leaves(defs[ref.split("/")[-1]], defs, seen)


def test_openapi_documents_units_and_the_paper_example(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    defs = spec["components"]["schemas"]
    bodies = ("PlanBody", "SolveBody", "ReplayBody", "FitBody", "CompareBody", "PlaceBody")
    answers = (
        "PlanResponse",
        "PolylinePlanResponse",
        "SolveResponse",
        "FitResponse",
        "CompareResponse",
        "PlaceResponse",
    )
    for model in bodies + answers:
        for name, prop in _leaves(defs[model], defs, set()):
            if _refs(prop):
                continue  # a nested object: its own fields are checked
            text = prop.get("description", "")
            assert "[" in text or "no unit" in text, f"{model}.{name} has no unit: {text!r}"
    for path, model in (
        ("/plan", models.PlanBody),
        ("/solve", models.SolveBody),
        ("/replay", models.ReplayBody),
        ("/fit", models.FitBody),
        ("/compare", models.CompareBody),
        ("/place", models.PlaceBody),
    ):
        (example,) = defs[model.__name__]["examples"]
        assert {k: example[k] for k in ("B", "M", "E", "delta", "vmax", "dt")} == {
            "B": list(paper_corner.B),
            "M": list(paper_corner.M),
            "E": list(paper_corner.E),
            "delta": paper_corner.DELTA,
            "vmax": paper_corner.VMAX,
            "dt": 0.001,
        }
        assert client.post(path, json=example).status_code == 200  # the example runs as written
    assert client.get("/docs").status_code == 200


def test_health_answers_while_a_solve_runs() -> None:
    """The CPU work runs in worker threads: /health is answered while a long solve is under way."""
    import threading
    import time

    with TestClient(create_app(), base_url="http://127.0.0.1") as c:
        done = threading.Event()

        def slow() -> None:
            c.post("/solve", json={"arm": "anthropomorphic", "dt": 0.00005})  # 16 274 samples, validated
            done.set()

        worker = threading.Thread(target=slow)
        worker.start()
        time.sleep(0.2)
        answered_while_busy = 0
        while not done.is_set():
            start = time.perf_counter()
            assert c.get("/health").status_code == 200
            answered_while_busy += (time.perf_counter() - start < 0.5) and not done.is_set()
            time.sleep(0.05)
        worker.join()
        assert answered_while_busy >= 3  # the solve takes about a second; /health answered during it


POLYLINE = [
    (
        {"waypoints": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0]], "corners": "blend", "tolerance": 0.05},
        ["--waypoints", "0,0,0;1,0,0;1,1,0;2,1,0", "--corner", "blend", "--tolerance", "0.05"],
    ),
    (
        {
            "waypoints": [[0, 0, 0], [1, 0, 0], [1, 1, 0]],
            "corners": ["loop"],
            "delta": 0.1,
            "transition": "clothoid",
            "clothoid_length": 0.02,
        },
        [
            "--waypoints",
            "0,0,0;1,0,0;1,1,0",
            "--corners",
            "loop",
            "--delta",
            "0.1",
            "--transition",
            "clothoid",
            "--clothoid-length",
            "0.02",
        ],
    ),
]


@pytest.mark.parametrize(("body", "argv"), POLYLINE)
def test_polyline_plan_equals_the_cli_json(
    client: TestClient, capsys: pytest.CaptureFixture[str], body: Any, argv: list[str]
) -> None:
    code, out, err = cli(capsys, "plan", "--json", *argv)
    r = client.post("/plan", json=body)
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)
    models.PolylinePlanResponse.model_validate(r.json())
    r = client.post("/plan", json={**body, "samples": True, "dt": 0.01})
    s = r.json()["samples"]
    assert r.status_code == 200 and s["t"][-1] == pytest.approx(r.json()["totals"]["duration"], abs=1e-12)


def test_any_registry_arm_by_name(client: TestClient) -> None:
    r = client.get("/arms/ur5")
    assert r.status_code == 200
    doc = r.json()
    assert doc["name"] == "ur5" and len(doc["joints"]) == 6 and all(j["unit"] == "rad" for j in doc["joints"])
    assert client.get("/arms/puma").status_code == 422  # the registry's names are listed in the error
    assert "ur5" in client.get("/arms/puma").json()["error"]["expected"]


def test_solve_any_arm_equals_the_cli_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "solve", "--json", "--arm", "ur5", "--dt", "0.004")
    r = client.post("/solve", json={"arm": "ur5", "dt": 0.004})
    assert code in (0, 1), err
    assert r.status_code == 200 and r.json() == over_http(out)
    models.SolveResponse.model_validate(r.json())


@pytest.mark.parametrize("name", ["panda", "scara"])
def test_limits_table_equals_the_cli_and_the_sources(
    client: TestClient, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    """GET /arms/NAME/limits is ``loopkin arms --limits NAME --json``, and its numbers are the URDF's (Pinocchio's
    model) and the shipped limits file's (read here with tomllib), unknown ones null."""
    import math
    import tomllib
    from importlib import resources

    from loopkin.robots import load_arm

    code, out, err = cli(capsys, "arms", "--limits", name, "--json")
    r = client.get(f"/arms/{name}/limits")
    assert code == 0, err
    assert r.status_code == 200 and r.json() == json.loads(out)
    table = models.LimitsTable.model_validate(r.json()).model_dump()
    arm = load_arm(name)
    rows = table["joints"]
    assert [row["joint"] for row in rows] == list(arm.spec.joint_names)
    # Position, velocity and effort as the URDF gives them (one-DoF joints: q index = v index here).
    np.testing.assert_array_equal([row["lower"] for row in rows], arm.model.lowerPositionLimit)
    np.testing.assert_array_equal([row["upper"] for row in rows], arm.model.upperPositionLimit)
    np.testing.assert_array_equal([row["velocity"] for row in rows], arm.model.velocityLimit)
    np.testing.assert_array_equal([row["effort"] for row in rows], arm.model.effortLimit)
    shipped = tomllib.loads((resources.files("loopkin") / "limit_files" / f"{name}.toml").read_text("utf-8"))
    for row in rows:
        for quantity in ("acceleration", "jerk"):
            value = shipped["joints"][row["joint"]][quantity]
            assert row[quantity] == (None if math.isinf(value) else value), (row["joint"], quantity)
        kind = row["kind"]
        assert row["units"]["position"] == ("rad" if kind == "revolute" else "m")
        assert row["units"]["effort"] == ("N·m" if kind == "revolute" else "N")
    assert table["sources"]["velocity"] == "URDF"
    assert table["sources"]["acceleration"] == shipped["sources"]["acceleration"]
    assert client.get("/arms/puma/limits").status_code == 422


def test_arm_record_equals_the_cli(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "arms", "--json")
    assert code == 0, err
    records = {record["name"]: record for record in json.loads(out)}
    for name in ("scara", "panda"):
        assert client.get(f"/arms/{name}").json() == {**records[name], "urdf": Path(records[name]["urdf"]).name}


# Peaks of the paper's example on the anthropomorphic arm (read from its own solve) and the limit that each case sets
# just under one of them (5 % of the peak): the one quantity tightened fails on that joint, the others keep theirs.
LIMIT_CASES = [  # (joint, file key, quantity, peak field in the JSON)
    ("theta1", "velocity", "velocity", "qd"),
    ("theta2", "acceleration", "acceleration", "qdd"),
    ("theta3", "effort", "effort", "tau"),
    ("theta2", "upper", "position", "q_max"),
]


def _peak(doc: dict[str, Any], field: str, joint: str) -> float:
    value = doc["peaks"][field][joint]
    return float(value if field.startswith("q_") else value["abs_max"])


@pytest.mark.parametrize(("joint", "key", "quantity", "peak"), LIMIT_CASES)
def test_body_limits_fail_a_passing_solve_as_the_cli_limits_file_does(
    client: TestClient,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    joint: str,
    key: str,
    quantity: str,
    peak: str,
) -> None:
    """A limit 5 % under the motion's peak, in the body and in a TOML file given to ``loopkin solve --limits``: the
    same 422 (JointLimitExceeded on that joint and quantity, the CLI's words); 5 % over it: both pass with the same
    JSON, whose limits show the new value."""
    from loopkin.cli.common import one_line

    passing = client.post("/solve", json={"arm": "anthropomorphic"}).json()
    assert passing["passed"]
    top = _peak(passing, peak, joint)
    assert top != 0
    for margin, fails in ((-0.05, True), (0.05, False)):
        value = top + margin * abs(top)  # q_max may be negative: below it is top - 5 % of |top|
        path = tmp_path / f"{margin}.toml"
        path.write_text(f"[joints.{joint}]\n{key} = {value!r}\n")  # repr: the same float in TOML and JSON
        code, out, err = cli(capsys, "solve", "--json", "--arm", "anthropomorphic", "--limits", str(path))
        body = {"arm": "anthropomorphic", "limits": {"joints": [{"joint": joint, key: value}]}}
        r = client.post("/solve", json=body)
        if fails:
            e = r.json()["error"]
            assert r.status_code == 422 and code == 1
            assert (e["kind"], e["joint"], e["quantity"]) == ("JointLimitExceeded", joint, quantity)
            if key == "upper":
                assert e["limit"] == value and e["value"] > value
            else:  # a symmetric bound, crossed on either side
                assert abs(e["limit"]) == value and abs(e["value"]) > value
            assert json.loads(out)["error"] == e  # --json: the same error document, field for field
            assert err.split(" (options: ")[0].rstrip("\n") == one_line(f"loopkin solve: error: {e['message']}")
        else:
            assert r.status_code == 200 and code == 0, (r.text, err)
            assert r.json() == over_http(out) and r.json()["passed"]
            if key in ("velocity", "effort", "upper"):  # the quantities the solve JSON lists
                listed = "position_upper" if key == "upper" else key
                assert r.json()["limits"][listed][joint] == value


def test_the_limits_table_sent_back_changes_nothing(client: TestClient) -> None:
    """GET /arms/NAME/limits sent back whole (null: not limited, as the table means it) gives the same solve."""
    for name, extra in (("scara", {}), ("ur5", {"dt": 0.004})):
        table = client.get(f"/arms/{name}/limits").json()
        plain = client.post("/solve", json={"arm": name, **extra})
        again = client.post("/solve", json={"arm": name, "limits": table, **extra})
        assert plain.status_code == again.status_code == 200 and again.json() == plain.json()


@pytest.mark.parametrize(
    ("limits", "parameter", "fragment"),
    [
        ({"joints": [{"joint": "theta9", "velocity": 1}]}, "limits.joints.0.joint", "theta1, theta2, theta3"),
        ({"joints": [{"joint": "theta1", "velocity": -1}]}, "limits.joints.0.velocity", "> 0 [rad/s]"),
        ({"joints": [{"joint": "theta1", "jerk": 0}]}, "limits.joints.0.jerk", "> 0 [rad/s³]"),
        ({"joints": [{"joint": "theta1", "speed": 1}]}, "limits.joints.0.speed", "velocity, acceleration, jerk"),
        ({"joints": [{"joint": "theta1", "effort": "1"}]}, "limits.joints.0.effort", "a finite number > 0"),
        ({"joints": [{"velocity": 1}]}, "limits.joints.0.joint", "a joint name"),
        ({"joints": [{"joint": "theta1"}, {"joint": "theta1"}]}, "limits.joints.1.joint", "one row per joint"),
        ({"joints": [{"joint": "theta1", "kind": "prismatic"}]}, "limits.joints.0.kind", "'revolute'"),
        ({"joints": [{"joint": "theta1", "units": {"position": "m"}}]}, "limits.joints.0.units", "rad/s"),
        ({"joints": [{"joint": "theta1", "lower": 1, "upper": 0}]}, "limits", "lower < upper"),
        ({"arm": "scara"}, "limits.arm", "'anthropomorphic'"),
        ({"sources": {"speed": "mine"}}, "limits.sources.speed", "velocity, acceleration"),
        ({"colour": 1}, "limits.colour", "GET /arms/{name}/limits"),
        ([1], "limits", "GET /arms/{name}/limits"),
    ],
)
def test_bad_body_limits_are_one_line_naming_the_field(
    client: TestClient, limits: Any, parameter: str, fragment: str
) -> None:
    r = client.post("/solve", json={"arm": "anthropomorphic", "limits": limits})
    assert r.status_code == 422, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and fragment in (e.expected or "") + e.problem, e
    assert "\n" not in e.message and e.message.startswith(f"{parameter}: ")


@pytest.mark.parametrize("literal", [b"Infinity", b"-Infinity", b"NaN", b"1e999"])
def test_non_finite_body_limits_are_refused(client: TestClient, literal: bytes) -> None:
    content = b'{"arm": "anthropomorphic", "limits": {"joints": [{"joint": "theta1", "velocity": ' + literal + b"}]}}"
    r = client.post("/solve", content=content, headers={"Content-Type": "application/json"})
    e = r.json()["error"]
    assert r.status_code == 422 and e["parameter"] == "limits.joints.0.velocity" and "null" in e["expected"], e


def test_body_limits_belong_to_one_arm_on_replay(client: TestClient) -> None:
    r = client.post("/replay", json={"limits": {"joints": []}})  # arm "all"
    assert r.status_code == 422 and r.json()["error"]["parameter"] == "limits"
    tight = {"joints": [{"joint": "theta1", "velocity": 0.001}]}
    r = client.post("/replay", json={"arm": "scara", "limits": tight, "dt": 0.005})
    e = r.json()["error"]
    assert r.status_code == 422 and (e["joint"], e["quantity"]) == ("theta1", "velocity")


def test_openapi_documents_body_limits_hold_and_home(client: TestClient) -> None:
    """The request's limits rows have the fields of GET /arms/{name}/limits's rows (so a table can be sent back),
    each with its unit; hold and home are documented on /solve and /replay."""
    spec = client.get("/openapi.json").json()
    defs = spec["components"]["schemas"]
    for body in ("SolveBody", "ReplayBody"):
        props = defs[body]["properties"]
        assert _refs(props["limits"]) == ["#/components/schemas/LimitsBody"]
        assert {"hold", "home"} <= set(props) and "[rad or m]" in props["hold"]["description"]
    assert set(defs["LimitsBody"]["properties"]) == set(defs["LimitsTable"]["properties"])
    assert set(defs["LimitsRow"]["properties"]) == set(defs["JointLimitsRow"]["properties"])
    for name, prop in defs["LimitsRow"]["properties"].items():
        assert "[" in prop["description"] or "no unit" in prop["description"], name


@pytest.mark.parametrize(
    ("body", "argv"),
    [
        ({"hold": {"joint3": 0.1}}, ["--hold", "joint3=0.1"]),
        ({"home": {"joint3": 0.3}, "hold": {"joint3": 0.3}}, ["--home", "joint3=0.3", "--hold", "joint3=0.3"]),
        ({"home": {"joint2": 0.2}, "orientation": "axis"}, ["--home", "joint2=0.2", "--orientation", "axis"]),
    ],
)
def test_hold_and_home_equal_the_cli_json(
    client: TestClient, capsys: pytest.CaptureFixture[str], body: Any, argv: list[str]
) -> None:
    code, out, err = cli(capsys, "solve", "--json", "--arm", "xarm7", "--dt", "0.004", *argv)
    r = client.post("/solve", json={"arm": "xarm7", "dt": 0.004, **body})
    assert code in (0, 1), err
    assert r.status_code == 200 and r.json() == over_http(out)
    plain = client.post("/solve", json={"arm": "xarm7", "dt": 0.004}).json()
    assert r.json()["peaks"] != plain["peaks"]  # the options changed the motion
    if "hold" in body:
        assert r.json()["orientation"]["held"] == body["hold"]


def test_hold_and_home_reach_the_rules_on_replay(
    client: TestClient, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """/replay takes hold and home as /solve does: refused on a paper arm in the CLI's words."""
    page = tmp_path / "replay.html"
    code, _, err = cli(capsys, "replay", "--arm", "scara", "--hold", "theta1=0", "--html", str(page))
    assert not page.exists()
    r = client.post("/replay", json={"arm": "scara", "hold": {"theta1": 0}})
    e = r.json()["error"]
    assert r.status_code == 422 and code == 2 and e["parameter"] == "hold"
    assert f"--hold: {e['problem']}" in err


def test_openapi_documents_every_error_status_as_json(client: TestClient) -> None:
    """Every operation documents the errors the server can give it (400 malformed or foreign Host, 401 token, 408
    request timeout, 413 too large; 422 where it takes input), each as a JSON ErrorResponse, /replay included (its
    errors were documented as text/html); 200 is JSON, also CSV for /plan and /solve, and only HTML for /replay."""
    spec = client.get("/openapi.json").json()
    error = {"$ref": "#/components/schemas/ErrorResponse"}
    assert len(spec["paths"]) == 11
    for path, item in spec["paths"].items():
        for method, operation in item.items():
            answers = operation["responses"]
            takes_input = method == "post" or "{name}" in path
            assert set(answers) == {"200", "400", "401", "408", "413", *(["422"] if takes_input else [])}, path
            for status, answer in answers.items():
                if status != "200":
                    assert answer["content"] == {"application/json": {"schema": error}}, (path, status, answer)
                    assert answer["description"] and answer["description"] != "Validation Error", (path, status)
            kinds = set(answers["200"]["content"])
            expected = {
                "/replay": {"text/html"},
                "/plan": {"application/json", "text/csv"},
                "/solve": {"application/json", "text/csv"},
                "/export": set(api.export_media_types().values()),
            }.get(path, {"application/json"})
            assert kinds == expected, (path, kinds)
    assert "HTTPValidationError" not in spec["components"]["schemas"]  # FastAPI's own 422 body is never sent
    # the answers say so too: a /replay error is JSON
    r = client.post("/replay", json={"speed": -1})
    assert r.status_code == 422 and r.headers["content-type"] == "application/json" and r.json()["error"]


def test_the_route_table_is_read_from_the_app() -> None:
    """The routes a 404 lists are the app's own, however they were added (nothing typed by hand to forget)."""
    from fastapi.responses import PlainTextResponse

    from loopkin.service.app import ROUTES
    from loopkin.service.security import local_settings

    app = create_app(settings=local_settings())
    app.add_api_route("/extra", lambda: PlainTextResponse("x"), methods=["PUT"])
    with TestClient(app, base_url="http://127.0.0.1") as c:
        listed = c.get("/nope").json()["error"]["expected"].removeprefix("one of: ").split(", ")
    assert listed == [*ROUTES, "PUT /extra"] and "POST /plan" in ROUTES and "GET /redoc" in ROUTES


def test_arm_documents_match_their_models(client: TestClient) -> None:
    """GET /arms and GET /arms/{name} answer what their response models say (every field, nothing else)."""
    for name, doc in client.get("/arms").json().items():
        assert models.ArmRecord.model_validate(doc).name == name
    assert models.ArmRecord.model_validate(client.get("/arms/panda").json()).urdf == "panda.urdf"
