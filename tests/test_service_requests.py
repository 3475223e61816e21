"""The request side of the HTTP API: one set of request models made from the parameter table, validation the same
on every endpoint (a malformed point is a 422 on /compare as on /plan), the schema telling the truth about what
the server refuses, old field names kept as aliases, and POST /export byte for byte what ``loopkin export``
writes."""

from __future__ import annotations

import io
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from cli_run import run as cli
from loopkin.feasibility import STRATEGIES as COMPARE_STRATEGIES
from loopkin.params import ARM_ALIASES, MIN_CLOTHOID_LENGTH, ONE_ARM, PARAMS
from loopkin.paths.strategies import strategy_names
from loopkin.robots import ALL_ARM_NAMES
from loopkin.service import models
from loopkin.service.app import create_app


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    with TestClient(create_app(), base_url="http://127.0.0.1") as c:  # a Host the app answers to
        yield c


@pytest.fixture(scope="module")
def schemas(client: TestClient) -> dict[str, Any]:
    spec: dict[str, Any] = client.get("/openapi.json").json()
    return dict(spec["components"]["schemas"])


def _error(r: Any) -> models.ErrorFields:
    return models.ErrorResponse.model_validate(r.json()).error


#: Malformed points, each refused as on /plan (POST /compare answered 500 text/plain for them: a ragged array in
#: feasibility.corner_polyline, since replaced by Plan members).
MALFORMED = [
    ({"E": []}, "E"),
    ({"B": [0, 0, 0, 0]}, "B"),
    ({"M": [0.5, 0.5]}, "M"),
    ({"waypoints": [[0, 0, 0], [1, 0], [1, 1, 0]]}, "waypoints"),
    ({"waypoints": []}, "waypoints"),
    ({"waypoints": [[0, 0, 0], [1, 0, 0]]}, "waypoints"),
    ({"B": [1e300, 0, 0]}, "B"),
]


@pytest.mark.parametrize(("body", "parameter"), MALFORMED)
@pytest.mark.parametrize("path", ["/plan", "/compare", "/fit", "/solve"])
def test_a_malformed_point_is_422_on_every_endpoint(
    client: TestClient, path: str, body: dict[str, Any], parameter: str
) -> None:
    extra = {"arm": "scara", "fit_samples": 100} if path in ("/compare", "/fit") else {"arm": "scara"}
    r = client.post(path, json={**extra, **body} if path != "/plan" else body)
    assert r.status_code == 422 and r.headers["content-type"] == "application/json", r.text
    e = _error(r)
    assert e.kind == "InvalidInput" and e.parameter == parameter and e.expected, e


@pytest.mark.parametrize("path", ["/plan", "/solve", "/fit", "/place", "/replay", "/compare"])
@pytest.mark.parametrize(
    ("field", "value"),
    [("clothoid_length", 1e-300), ("jerk_max", 1e-200), ("clothoid_length", MIN_CLOTHOID_LENGTH * 0.99)],
)
def test_tiny_clothoid_numbers_are_422_naming_the_field(
    client: TestClient, path: str, field: str, value: float
) -> None:
    """These were 500s (an OverflowError in the clothoid's series); the bound is the table's."""
    body: dict[str, Any] = {field: value}
    if path != "/compare":
        body["transition"] = "clothoid"
    if path != "/plan":
        body["arm"] = "scara"
    r = client.post(path, json=body)
    assert r.status_code == 422, r.text
    e = _error(r)
    assert e.parameter == field and e.expected == PARAMS[field].expected and "out of range" in e.problem, e


def test_the_schema_names_every_arm_and_strategy(schemas: dict[str, Any]) -> None:
    """``arm`` was a free string; now an enum of the registry's names and their aliases (and ``all`` where it is
    served: /compare and /replay); the strategies are the planners' (``clothoid_loop`` only where compare has it)."""
    one = [*ALL_ARM_NAMES, *ARM_ALIASES]
    for body in ("SolveBody", "FitBody", "PlaceBody", "ExportBody"):
        assert schemas[body]["properties"]["arm"]["enum"] == one and "arm" in schemas[body]["required"]
    for body in ("CompareBody", "ReplayBody"):
        assert schemas[body]["properties"]["arm"]["enum"] == [*one, "all"]
    strategies = schemas["CompareBody"]["properties"]["strategies"]  # items and minItems apply to the list form
    assert strategies["items"]["enum"] == list(COMPARE_STRATEGIES) and strategies["minItems"] == 1
    corners = schemas["PlanBody"]["properties"]["corners"]["anyOf"]
    names = list(strategy_names())
    assert corners[0]["enum"] == names == ["loop", "blend", "stop"] and corners[1]["items"]["enum"] == names
    assert schemas["CompareBody"]["properties"]["corners"]["anyOf"] == [{"type": "null"}]
    assert schemas["CompareBody"]["properties"]["transition"]["enum"] == ["none"]


def test_the_schema_states_lengths_and_bounds(schemas: dict[str, Any]) -> None:
    plan = schemas["PlanBody"]["properties"]
    for point in ("B", "M", "E"):
        assert (plan[point]["minItems"], plan[point]["maxItems"]) == (3, 3)
        assert plan[point]["items"] == {"type": "number", "minimum": -1e6, "maximum": 1e6}
    waypoints = plan["waypoints"]
    assert waypoints["minItems"] == 3 and waypoints["items"]["minItems"] == waypoints["items"]["maxItems"] == 3
    assert (plan["vmax"]["minimum"], plan["vmax"]["maximum"]) == (1e-6, 1e6)
    assert plan["clothoid_length"]["minimum"] == MIN_CLOTHOID_LENGTH
    solve = schemas["SolveBody"]["properties"]
    assert (solve["base"]["minItems"], solve["base"]["maxItems"]) == (3, 6)
    assert (schemas["ReplayBody"]["properties"]["base"]["maxItems"]) == 4
    from loopkin.service.app import MAX_SAMPLES

    for body in ("FitBody", "CompareBody"):
        fit = schemas[body]["properties"]["fit_samples"]
        assert (
            (fit["minimum"], fit["maximum"], fit["default"])
            == (10, MAX_SAMPLES, 1500)
            == (10, models.MAX_SAMPLES, 1500)
        )
    place = schemas["PlaceBody"]["properties"]
    assert (place["maxiter"]["minimum"], place["maxiter"]["maximum"]) == (1, 1000)
    assert (place["seed"]["minimum"], place["seed"]["maximum"]) == (0, 2**32 - 1)
    radii = schemas["CompareBody"]["properties"]["radii"]
    assert (radii["minItems"], radii["maxItems"]) == (1, 100) and radii["items"]["exclusiveMinimum"] == 0.0


def test_arm_all_forbids_the_one_arm_fields_in_the_schema(schemas: dict[str, Any]) -> None:
    for body in ("CompareBody", "ReplayBody"):
        rule = schemas[body]
        assert rule["if"] == {"properties": {"arm": {"const": "all"}}}
        then = rule["then"]["properties"]
        assert set(then) == set(ONE_ARM) and all(v == {"type": "null"} for v in then.values())


#: What the schema forbids (an enum, a length, a bound, a rule), each refused by the server with 422 naming it.
FORBIDDEN = [
    ("/solve", {"arm": "puma"}, "arm"),
    ("/fit", {"arm": "all"}, "arm"),
    ("/plan", {"waypoints": []}, "waypoints"),
    ("/plan", {"corners": "zigzag"}, "corners"),
    ("/plan", {"transition": "spline"}, "transition"),
    ("/plan", {"vmax": 2e6}, "vmax"),
    ("/plan", {"vmax": 1e-300}, "vmax"),
    ("/compare", {"vmax": 1e-300}, "vmax"),
    ("/plan", {"dt": 0}, "dt"),
    ("/compare", {"corners": "loop"}, "corners"),
    ("/compare", {"transition": "clothoid"}, "transition"),
    ("/compare", {"strategies": ["zigzag"]}, "strategies"),
    ("/compare", {"strategies": []}, "strategies"),
    ("/compare", {"radii": []}, "radii"),
    ("/compare", {"radii": [-0.01]}, "radii"),
    ("/compare", {"base": [0, 0, 1]}, "base"),
    ("/compare", {"branch": "elbow_left"}, "branch"),
    ("/replay", {"base": [0, 0, 1]}, "base"),
    ("/fit", {"arm": "scara", "fit_samples": 5}, "fit_samples"),
    ("/fit", {"arm": "scara", "jerk_impulses": "maybe"}, "jerk_impulses"),
    ("/solve", {"arm": "scara", "ik": "magic"}, "ik"),
    ("/solve", {"arm": "scara", "orientation": "sideways"}, "orientation"),
    ("/solve", {"arm": "scara", "base": [0, 0, 0, 0, 0, 0, 0]}, "base"),
    ("/place", {"arm": "scara", "objective": "speed"}, "objective"),
    ("/replay", {"arm": "scara", "slowdown": 0}, "slowdown"),
]


@pytest.mark.parametrize(("path", "body", "parameter"), FORBIDDEN)
def test_what_the_schema_forbids_the_server_refuses(
    client: TestClient, path: str, body: dict[str, Any], parameter: str
) -> None:
    r = client.post(path, json={"fit_samples": 100, **body} if path == "/compare" else body)
    assert r.status_code == 422, r.text
    assert _error(r).parameter == parameter


def test_an_arm_alias_is_served(client: TestClient) -> None:
    """``jaco2`` (the README's name) is the registry's ``kinova`` on every endpoint."""
    body = {"arm": "jaco2", "fit_samples": 200}
    alias, name = client.post("/fit", json=body), client.post("/fit", json={**body, "arm": "kinova"})
    assert alias.status_code == 200 and alias.content == name.content


def test_replay_takes_slowdown_and_its_old_name_speed(client: TestClient) -> None:
    """One spelling (``slowdown``, as the CLI's ``--slowdown`` and the library); ``speed`` still accepted, and an
    error names the field the client sent, with no renaming of the library's errors."""
    assert models.ReplayBody.model_validate({"speed": 2}).slowdown == 2.0
    assert models.ReplayBody.model_validate({"slowdown": 2}).slowdown == 2.0
    body = {"arm": "scara", "dt": 0.005}
    new, old = client.post("/replay", json={**body, "slowdown": 2}), client.post("/replay", json={**body, "speed": 2})
    # the pages hold meshcat's random object ids (two identical requests differ too): the same length, same status
    assert new.status_code == old.status_code == 200 and len(new.content) == len(old.content)
    r = client.post("/replay", json={**body, "speed": -1})
    assert r.status_code == 422 and _error(r).parameter == "speed"


@pytest.mark.parametrize(
    ("fmt", "arm", "options", "name"),
    [
        ("urscript", "ur5", [], "loopkin.script"),
        ("csv", "scara", ["--rate", "125"], "loopkin.csv"),
        ("rosbag", "scara", ["--start-time", "12.5"], "loopkin_bag"),
    ],
)
def test_post_export_is_what_loopkin_export_writes(
    client: TestClient,
    tmp_path: Path,
    fmt: str,
    arm: str,
    options: list[str],
    name: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Byte for byte: the URScript and the CSV as the file, the rosbag2 folder as a zip of its files."""
    out = tmp_path / name
    code, _, err = cli(capsys, "export", "--arm", arm, "--format", fmt, "--out", str(out), *options)
    assert code == 0, err
    body: dict[str, Any] = {"arm": arm, "format": fmt}
    if options:
        body[options[0][2:].replace("-", "_")] = float(options[1])
    r = client.post("/export", json=body)
    assert r.status_code == 200, r.text
    if fmt == "rosbag":
        assert r.headers["content-type"] == "application/zip"
        archive = zipfile.ZipFile(io.BytesIO(r.content))
        files = {p.relative_to(tmp_path).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
        assert sorted(archive.namelist()) == sorted(files) and len(files) >= 2
        for member, data in files.items():
            assert archive.read(member) == data, member
    else:
        assert r.content == out.read_bytes() and len(r.content) > 1000
        assert r.headers["content-disposition"] == f'attachment; filename="{name}"'


@pytest.mark.parametrize(
    ("body", "parameter", "words"),
    [
        ({"arm": "scara", "format": "urscript"}, "arm", "UR arms only"),
        ({"arm": "scara", "format": "csv"}, "rate", "rate HZ with format csv"),
        ({"arm": "scara", "format": "rosbag", "rate": 100}, "rate", "does not apply"),
        ({"arm": "scara", "format": "xml"}, "format", "rosbag, urscript or csv"),
        ({"format": "csv", "rate": 100}, "arm", "is missing"),
    ],
)
def test_post_export_refuses_by_the_cli_rules(
    client: TestClient, body: dict[str, Any], parameter: str, words: str
) -> None:
    r = client.post("/export", json=body)
    assert r.status_code == 422, r.text
    e = _error(r)
    assert e.parameter == parameter and words in e.message, e


def test_fit_samples_beyond_the_schemas_maximum_is_413_naming_it(client: TestClient) -> None:
    """The schema's ``maximum`` is the server's cap: one more is refused (413, too large) naming ``fit_samples``,
    with no renaming of the library's parameter."""
    r = client.post("/fit", json={"arm": "scara", "fit_samples": models.MAX_SAMPLES + 1})
    assert r.status_code == 413 and _error(r).parameter == "fit_samples", r.text


#: Request fields that are not made from the table: flags of one route, nested documents, and the fields whose
#: HTTP form differs from the CLI's (a joint → value object where the CLI repeats JOINT=VALUE; the limits as a
#: document where the CLI reads a file).
NOT_FROM_THE_TABLE = {"samples", "validate", "radius_sweep", "limits", "hold", "home"}


def test_every_request_field_is_made_from_the_table() -> None:
    """The HTTP request fields carry their table row's default and description (with the unit, other parameters
    named as fields); the schema's words cannot drift from the CLI's options."""
    bodies = (
        models.PlanBody,
        models.SolveBody,
        models.FitBody,
        models.CompareBody,
        models.PlaceBody,
        models.ReplayBody,
        models.ExportBody,
    )
    checked = 0
    for body in bodies:
        for name, info in body.model_fields.items():
            name = info.alias or name
            if name in NOT_FROM_THE_TABLE:
                continue
            param = PARAMS[name]  # a KeyError is a field made by hand
            overridden = (body, name) in {(models.CompareBody, "corners")} or (name == "arm" and info.is_required())
            # vmax, transition: null, the one arm's own or the table's (compare plans each strategy: "none" only)
            arms_own = param.arm_default and (body, name) != (models.CompareBody, "transition")
            table = f'"{param.default}"' if isinstance(param.default, str) else param.default
            own = f" (null, the default: the one arm's own where `loopkin arms` states one, else {table})"
            if not overridden:
                assert info.description == param.text(str, " (no unit)") + (own if arms_own else ""), (body, name)
            if not info.is_required() and name != "corners":
                default = list(param.default) if isinstance(param.default, tuple) else param.default
                assert info.default == (None if arms_own else default), (body.__name__, name)
            checked += 1
    assert checked >= 120, checked
