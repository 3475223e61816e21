"""Load and soak of the HTTP API: the real ``loopkin serve`` on a loopback port, driven by Debian's ``wrk``.

    python benchmarks/bench_service.py [--quick] [--soak SECONDS] [--workers N] [--out PATH]

For each endpoint: requests/s, p50/p95/p99 latency, errors (socket errors, non-2xx, 5xx), the server's resident
memory (supervisor + workers) before and after; and, in the same run, the same handler's work called in process
(one process, and one process per worker side by side on the same cores). Every run is bounded in time (wrk
``-d``) and talks to 127.0.0.1 only. The targets are issue 10's:

- ``/plan`` (paper example, summary only), 2 workers: ≥ 1500 req/s at 32 connections; p99 ≤ 10 ms at 4.
- ``/solve`` (paper example, anthropomorphic, dt = 1 ms, ``validate: false``, ``samples: true``): throughput at 16
  connections ≥ 60 % of the in-process throughput of the same work on the same cores (one process per worker);
  p99 at 2 connections ≤ 2 × the in-process time of one request + 5 ms.
- Soak: 16 connections of mixed valid and invalid requests: 0 5xx, 0 socket errors, RSS growth ≤ 10 % after a
  warm-up run of the same mix.

It also times the JSON of /solve's columns written by orjson from the arrays against ``json.dumps`` of
``tolist()`` (what a plain FastAPI response would do), and records the machine's load average, since the machine
may be shared.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import machine
from loopkin import api

PAPER = {"B": [0.5, 0.5, 1.0], "M": [0.54, 0.53, 1.0], "E": [0.54, 0.5, 1.0], "delta": 0.02, "vmax": 0.25, "dt": 0.001}
SOLVE = {**PAPER, "arm": "anthropomorphic", "validate": False, "samples": True}
#: The soak's mix: (method, path, body, expected status). Invalid requests are a third of the mix.
MIX: list[tuple[str, str, Any, int]] = [
    ("POST", "/plan", PAPER, 200),
    ("POST", "/plan", {**PAPER, "samples": True, "dt": 0.01}, 200),
    ("POST", "/solve", SOLVE, 200),
    ("POST", "/solve", {**PAPER, "arm": "scara", "validate": True}, 200),
    ("GET", "/health", None, 200),
    ("GET", "/arms", None, 200),
    ("POST", "/plan", {**PAPER, "E": [0.58, 0.56, 1.0]}, 422),  # collinear
    ("POST", "/solve", {**PAPER, "arm": "scara", "vmax": 5, "dt": 0.0005}, 422),  # over a joint limit
    ("POST", "/plan", "{not json", 400),
    ("POST", "/plan", {**PAPER, "dt": 1e-8}, 413),
    ("GET", "/nope", None, 404),
    ("POST", "/solve", {"arm": 7}, 422),
]

_LUA = """
local threads = {}

function setup(thread)
  table.insert(threads, thread)
end

function init(args)
  -- built here, after wrk.init has set the Host header that wrk.format copies
  requests = {}
%(requests)s
  i = 0
  statuses = {}
end

function request()
  i = i + 1
  return requests[(i - 1) %% #requests + 1]
end

function response(status, headers, body)
  local key = tostring(status)
  statuses[key] = (statuses[key] or 0) + 1
end

function done(summary, latency, requests_)
  local merged = {}
  for _, t in ipairs(threads) do
    for k, v in pairs(t:get("statuses") or {}) do merged[k] = (merged[k] or 0) + v end
  end
  local parts = {}
  for k, v in pairs(merged) do table.insert(parts, string.format('"%%s": %%d', k, v)) end
  io.write(string.format(
    'WRKJSON {"requests": %%d, "duration_us": %%d, "connect": %%d, "read": %%d, "write": %%d, "status": %%d, '
    .. '"timeout": %%d, "p50_us": %%d, "p95_us": %%d, "p99_us": %%d, "max_us": %%d, "mean_us": %%f, '
    .. '"statuses": {%%s}}\\n',
    summary.requests, summary.duration, summary.errors.connect, summary.errors.read, summary.errors.write,
    summary.errors.status, summary.errors.timeout, latency:percentile(50), latency:percentile(95),
    latency:percentile(99), latency.max, latency.mean, table.concat(parts, ", ")))
end
"""


def _lua_string(text: str) -> str:
    return "[==[" + text + "]==]"


def lua_script(mix: list[tuple[str, str, Any, int]]) -> str:
    """A wrk script cycling through ``mix``; ``done`` prints one JSON line of counts and latency percentiles."""
    lines = []
    for method, path, body, _ in mix:
        payload = body if isinstance(body, str) else json.dumps(body) if body is not None else ""
        headers = '{["Content-Type"] = "application/json"}' if body is not None else "{}"
        lines.append(
            f"  table.insert(requests, wrk.format({_lua_string(method)}, {_lua_string(path)}, {headers}, "
            f"{_lua_string(payload)}))"
        )
    return _LUA % {"requests": "\n".join(lines)}


def run_wrk(
    port: int, mix: list[tuple[str, str, Any, int]], connections: int, seconds: float, *, threads: int = 2
) -> dict[str, Any]:
    """One bounded wrk run against 127.0.0.1:``port``; the numbers its script printed."""
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as handle:
        handle.write(lua_script(mix))
        script = handle.name
    try:
        cmd = [
            "wrk",
            f"-t{min(threads, connections)}",
            f"-c{connections}",
            f"-d{max(1, round(seconds))}s",
            "--timeout",
            "5s",
            "-s",
            script,
            f"http://127.0.0.1:{port}/",
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 60)
    finally:
        os.unlink(script)
    match = re.search(r"^WRKJSON (.*)$", proc.stdout, flags=re.MULTILINE)
    if not match:
        raise RuntimeError(f"wrk printed no result: {proc.stdout}\n{proc.stderr}")
    out: dict[str, Any] = json.loads(match[1])
    out["rps"] = out["requests"] / (out["duration_us"] / 1e6)
    out["socket_errors"] = out["connect"] + out["read"] + out["write"] + out["timeout"]
    out["connections"] = connections
    out["fivexx"] = sum(n for code, n in out["statuses"].items() if code.startswith("5"))
    return out


# --------------------------------------------------------------------------------------------------------------
# The server


def _tree(pid: int) -> list[int]:
    kids = Path(f"/proc/{pid}/task/{pid}/children")
    found = [pid]
    if kids.exists():
        for child in kids.read_text().split():
            found += _tree(int(child))
    return found


def rss_mb(pid: int) -> float:
    """Resident memory of ``pid`` and its descendants [MB] (VmRSS)."""
    total = 0
    for p in _tree(pid):
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except FileNotFoundError:
            pass
    return total / 1024


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of ``pid`` and its descendants [s] (/proc/<pid>/stat)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for p in _tree(pid):
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
        except FileNotFoundError:
            continue
        total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
    return total


def children_cpu_seconds() -> float:
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class Server:
    """``loopkin serve --port 0`` with its output in a temporary file (a pipe nobody reads would fill up with
    uvicorn's warnings about invalid requests and stall the server)."""

    def __init__(self, workers: int) -> None:
        loopkin_bin = str(Path(sys.executable).with_name("loopkin"))
        self.log = tempfile.NamedTemporaryFile("w+", suffix=".log")  # noqa: SIM115 -- open while the server runs
        self.proc = subprocess.Popen(
            [loopkin_bin, "serve", "--port", "0", "--workers", str(workers)],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            text=True,
        )
        import urllib.request

        deadline = time.monotonic() + 120
        found = None
        while found is None:
            found = re.search(r"http://127\.0\.0\.1:(\d+)", Path(self.log.name).read_text())
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"loopkin serve did not start: {Path(self.log.name).read_text()}")
            time.sleep(0.1)
        self.port = int(found[1])
        # Every worker must answer before a run: connections handed to a worker still starting wait until it runs.
        # The supervisor hands each new connection to the worker with the fewest open ones.
        seen: set[int] = set()
        while len(seen) < workers:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/health?verbose", timeout=2) as r:
                    seen.add(json.loads(r.read())["pid"])
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
            if time.monotonic() > deadline:
                raise RuntimeError(f"only workers {seen} answered")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


# --------------------------------------------------------------------------------------------------------------
# The same work in process


def plan_work() -> bytes:
    """What POST /plan does for the paper example: parse the body, plan, write the JSON."""
    from loopkin.service.app import dumps
    from loopkin.service.models import PlanBody

    body = PlanBody.model_validate_json(json.dumps(PAPER))
    return dumps(api.plan(body.path_request(), max_samples=100_000).record())


def solve_work() -> bytes:
    """What POST /solve does for the solve benchmark's body (columns included)."""
    from loopkin.service.app import dumps
    from loopkin.service.engine import contiguous
    from loopkin.service.models import SolveBody

    body = SolveBody.model_validate_json(json.dumps(SOLVE))
    result = api.solve(body.solve_request(), max_samples=100_000, num_threads=1)
    doc = result.records()[0]
    doc["samples"] = contiguous(api.SolveResult.columns(result.solutions[0]))
    return dumps(doc)


_APP: dict[str, Any] = {}


def _app_call(path: str, body: bytes) -> int:
    """One request through the whole app in this process (FastAPI, our handler, worker-thread hop), no network."""
    import asyncio

    if not _APP:
        from loopkin.service.app import create_app

        app = create_app()
        app.state.engine.preload()
        _APP.update(app=app, loop=asyncio.new_event_loop())
    app, loop = _APP["app"], _APP["loop"]
    length = str(len(body)).encode()
    headers = [(b"host", b"127.0.0.1"), (b"content-type", b"application/json"), (b"content-length", length)]
    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": "POST",
        "scheme": "http",
        "path": path,
        "raw_path": path.encode(),
        "query_string": b"",
        "root_path": "",
        "headers": headers,
        "client": ("127.0.0.1", 1),
        "server": ("127.0.0.1", 80),
    }
    sent: list[dict[str, Any]] = []

    async def receive() -> dict[str, Any]:
        return {"type": "http.request", "body": body, "more_body": False}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    loop.run_until_complete(app(scope, receive, send))
    status = int(sent[0]["status"])
    assert status == 200, sent
    return status


WORK = {
    "plan": plan_work,
    "solve": solve_work,
    "plan_app": lambda: _app_call("/plan", json.dumps(PAPER).encode()),
    "solve_app": lambda: _app_call("/solve", json.dumps(SOLVE).encode()),
}


def calls_per_second(name: str, seconds: float) -> dict[str, float]:
    """``WORK[name]`` called in this process for ``seconds`` after warm-up: calls/s (wall), median and p99 of one
    call [ms], and the CPU time of one call [ms] (process time: the load of other processes does not count)."""
    fn = WORK[name]
    for _ in range(3):
        fn()
    times = []
    cpu = time.process_time()
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    cpu = time.process_time() - cpu
    times.sort()
    p99 = times[min(len(times) - 1, int(0.99 * len(times)))]
    return {
        "calls_per_s": len(times) / sum(times),
        "median_ms": statistics.median(times) * 1e3,
        "p99_ms": p99 * 1e3,
        "cpu_ms": cpu / len(times) * 1e3,
    }


def _count_calls(name: str, seconds: float, queue: Any) -> None:
    fn = WORK[name]
    for _ in range(3):
        fn()
    n, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        fn()
        n += 1
    queue.put(n)


def parallel_calls_per_second(name: str, processes: int, seconds: float) -> float:
    """Calls/s of ``WORK[name]`` in ``processes`` processes side by side (the cores the workers share)."""
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_count_calls, args=(name, seconds, queue)) for _ in range(processes)]
    for p in procs:
        p.start()
    total = sum(queue.get(timeout=seconds + 120) for _ in procs)
    for p in procs:
        p.join()
    return total / seconds


def serialisation() -> dict[str, float]:
    """/solve's document with columns: orjson from the arrays against json.dumps of tolist() [ms, MB]."""
    from loopkin.service.app import dumps
    from loopkin.service.engine import contiguous

    result = api.solve(api.SolveRequest(arm="anthropomorphic", validate=False), num_threads=1)
    columns = contiguous(api.SolveResult.columns(result.solutions[0]))
    doc = {**result.records()[0], "samples": columns}

    def plain() -> bytes:
        listed = {**doc, "samples": {k: v.tolist() for k, v in columns.items()}}
        return json.dumps(listed).encode()

    timings = {}
    for label, fn in (("orjson_numpy", lambda: dumps(doc)), ("json_tolist", plain)):
        fn()
        runs = []
        for _ in range(20):
            start = time.perf_counter()
            out = fn()
            runs.append(time.perf_counter() - start)
        timings[f"{label}_ms"] = min(runs) * 1e3
        timings[f"{label}_mb"] = len(out) / 1e6
    assert json.loads(dumps(doc)) == json.loads(plain())  # the same document
    timings["speedup"] = timings["json_tolist_ms"] / timings["orjson_numpy_ms"]
    return timings


# --------------------------------------------------------------------------------------------------------------


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 s runs and a 20 s soak (a smoke test)")
    parser.add_argument("--soak", type=float, default=300.0, help="soak duration [s] (default 300)")
    parser.add_argument("--seconds", type=float, default=10.0, help="duration of each load run [s] (default 10)")
    parser.add_argument("--workers", type=int, default=2, help="server worker processes (default 2)")
    parser.add_argument("--out", type=Path, default=Path("bench-service.json"), help="JSON results")
    args = parser.parse_args()
    run_s = 3.0 if args.quick else args.seconds
    soak_s = min(args.soak, 20.0) if args.quick else args.soak
    load_before = os.getloadavg()
    results: dict[str, Any] = {
        "machine": machine(),
        "loadavg_before": load_before,
        "workers": args.workers,
        "run_seconds": run_s,
        "soak_seconds": soak_s,
    }
    results["machine"]["versions"].update({k: _version(k) for k in ("fastapi", "pydantic", "uvicorn", "orjson")})
    results["machine"]["wrk"] = subprocess.run(["wrk", "--version"], capture_output=True, text=True).stdout.split("\n")[
        0
    ]

    results["serialisation"] = serialisation()
    baseline_s = min(3.0, run_s)

    print("starting loopkin serve …", file=sys.stderr)
    server = Server(args.workers)
    runs: dict[str, Any] = {}
    try:
        plan_mix = [("POST", "/plan", PAPER, 200)]
        solve_mix = [("POST", "/solve", SOLVE, 200)]
        health_mix: list[tuple[str, str, Any, int]] = [("GET", "/health", None, 200)]
        loads = [
            ("plan_32", plan_mix, 32, "plan"),
            ("plan_4", plan_mix, 4, "plan"),
            ("solve_16", solve_mix, 16, "solve"),
            ("solve_2", solve_mix, 2, "solve"),
            ("health_32", health_mix, 32, None),
        ]
        for label, mix, conns, work in loads:
            baseline: dict[str, Any] = {}
            if work is not None:  # the same work in process, just before the run (the same minute's load)
                print(f"in process: {work} (load average {os.getloadavg()[0]:.1f}) …", file=sys.stderr)
                parallel = parallel_calls_per_second(work, args.workers, baseline_s)
                app = calls_per_second(f"{work}_app", baseline_s)
                baseline = {"work": calls_per_second(work, baseline_s), "app": app, "parallel_calls_per_s": parallel}
            before, cpu0, wrk0 = rss_mb(server.proc.pid), cpu_seconds(server.proc.pid), children_cpu_seconds()
            print(f"wrk {label} ({run_s:g} s) …", file=sys.stderr)
            run = run_wrk(server.port, mix, conns, run_s)
            n = max(1, run["requests"])
            run.update(
                rss_before_mb=before,
                rss_after_mb=rss_mb(server.proc.pid),
                loadavg=os.getloadavg()[0],
                server_cpu_ms=(cpu_seconds(server.proc.pid) - cpu0) / n * 1e3,
                wrk_cpu_ms=(children_cpu_seconds() - wrk0) / n * 1e3,
                in_process=baseline,
            )
            runs[label] = run
        results["mix_statuses"] = check_mix(server.port)
        warm_s = min(30.0, soak_s / 5)
        print(f"soak warm-up ({warm_s:g} s) and soak ({soak_s:g} s) …", file=sys.stderr)
        run_wrk(server.port, MIX, 16, warm_s)
        before = rss_mb(server.proc.pid)
        cpu0 = cpu_seconds(server.proc.pid)
        soak = run_wrk(server.port, MIX, 16, soak_s)
        soak.update(
            rss_before_mb=before,
            rss_after_mb=rss_mb(server.proc.pid),
            loadavg=os.getloadavg()[0],
            server_cpu_ms=(cpu_seconds(server.proc.pid) - cpu0) / max(1, soak["requests"]) * 1e3,
            in_process={},
        )
        runs["soak_16"] = soak
        health_after = run_wrk(server.port, [("GET", "/health", None, 200)], 1, 1)
        results["alive_after_soak"] = server.proc.poll() is None and health_after["requests"] > 0
    finally:
        server.stop()
    results["runs"] = runs
    results["loadavg_after"] = os.getloadavg()
    results["targets"] = targets(results)
    args.out.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    print(table(results))
    print(f"\nwrote {args.out}")
    return 0


def check_mix(port: int) -> list[dict[str, Any]]:
    """Send each request of the soak's mix once and record its status against the one expected."""
    import urllib.error
    import urllib.request

    out = []
    for method, path, body, expected in MIX:
        data = None if body is None else (body if isinstance(body, str) else json.dumps(body)).encode()
        request = urllib.request.Request(
            f"http://127.0.0.1:{port}{path}", data=data, method=method, headers={"Content-Type": "application/json"}
        )
        try:
            with urllib.request.urlopen(request, timeout=30) as response:
                status = response.status
        except urllib.error.HTTPError as error:
            status = error.code
        out.append({"method": method, "path": path, "expected": expected, "status": status})
    return out


def _version(dist: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def targets(r: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Issue 10's targets against this run; each in-process baseline was measured just before its server run."""
    runs = r["runs"]
    solve_base = runs["solve_16"]["in_process"]["parallel_calls_per_s"]
    solve_one_ms = runs["solve_2"]["in_process"]["work"]["median_ms"]
    soak = runs["soak_16"]
    growth = soak["rss_after_mb"] / soak["rss_before_mb"] - 1
    mix = r["mix_statuses"]
    return {
        "plan req/s, 32 conns": {
            "value": runs["plan_32"]["rps"],
            "target": ">= 1500 req/s",
            "met": runs["plan_32"]["rps"] >= 1500,
        },
        "plan p99, 4 conns [ms]": {
            "value": runs["plan_4"]["p99_us"] / 1e3,
            "target": "<= 10 ms",
            "met": runs["plan_4"]["p99_us"] <= 10_000,
        },
        "solve req/s, 16 conns / in process": {
            "value": runs["solve_16"]["rps"] / solve_base,
            "target": f">= 0.60 of {solve_base:.0f}/s (one process per worker)",
            "met": runs["solve_16"]["rps"] >= 0.6 * solve_base,
        },
        "solve p99, 2 conns [ms]": {
            "value": runs["solve_2"]["p99_us"] / 1e3,
            "target": f"<= 2 x {solve_one_ms:.1f} + 5 ms",
            "met": runs["solve_2"]["p99_us"] / 1e3 <= 2 * solve_one_ms + 5,
        },
        "soak 5xx": {"value": soak["fivexx"], "target": "0", "met": soak["fivexx"] == 0},
        "soak socket errors": {"value": soak["socket_errors"], "target": "0", "met": soak["socket_errors"] == 0},
        "soak RSS growth": {"value": growth, "target": "<= 10 %", "met": growth <= 0.10},
        "mix statuses as expected": {
            "value": sum(m["status"] == m["expected"] for m in mix),
            "target": f"{len(mix)} of {len(mix)}",
            "met": all(m["status"] == m["expected"] for m in mix),
        },
        "alive after soak": {"value": r["alive_after_soak"], "target": "True", "met": bool(r["alive_after_soak"])},
    }


def table(r: dict[str, Any]) -> str:
    """The results as Markdown tables."""
    m = r["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}; load average {r['loadavg_before'][0]:.1f} "
        f"before, {r['loadavg_after'][0]:.1f} after; {r['workers']} workers; {m['wrk']}",
        "",
        "| run | conns | req/s | p50 ms | p95 ms | p99 ms | socket errors | non-2xx | 5xx | server CPU ms/req "
        "| wrk CPU ms/req | RSS MB before → after | load |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for label, run in r["runs"].items():
        lines.append(
            f"| {label} | {run['connections']} | {run['rps']:.0f} | {run['p50_us'] / 1e3:.2f} | "
            f"{run['p95_us'] / 1e3:.2f} | {run['p99_us'] / 1e3:.2f} | {run['socket_errors']} | {run['status']} | "
            f"{run['fivexx']} | {run['server_cpu_ms']:.2f} | {run.get('wrk_cpu_ms', float('nan')):.2f} | "
            f"{run['rss_before_mb']:.0f} → {run['rss_after_mb']:.0f} | {run['loadavg']:.1f} |"
        )
    lines += [
        "",
        "In process, just before each run (work: parse + plan/solve + JSON; app: the whole FastAPI app called "
        "without network; parallel: the work in one process per worker side by side):",
        "",
        "| before run | work calls/s | work median ms | work p99 ms | work CPU ms | app calls/s | app CPU ms "
        "| parallel calls/s |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for label, run in r["runs"].items():
        b = run["in_process"]
        if b:
            w, a = b["work"], b["app"]
            lines.append(
                f"| {label} | {w['calls_per_s']:.0f} | {w['median_ms']:.2f} | {w['p99_ms']:.2f} | "
                f"{w['cpu_ms']:.3f} | {a['calls_per_s']:.0f} | {a['cpu_ms']:.3f} | "
                f"{b['parallel_calls_per_s']:.0f} |"
            )
    ser = r["serialisation"]
    lines += [
        "",
        f"/solve JSON with columns ({ser['orjson_numpy_mb']:.2f} MB): orjson from the arrays "
        f"{ser['orjson_numpy_ms']:.2f} ms, json.dumps of tolist() {ser['json_tolist_ms']:.2f} ms "
        f"({ser['speedup']:.0f}x)",
        "",
        "| target | measured | wanted | met |",
        "| --- | ---: | --- | --- |",
    ]
    for name, t in r["targets"].items():
        value = t["value"]
        text = f"{value:.3g}" if isinstance(value, float) else str(value)
        lines.append(f"| {name} | {text} | {t['target']} | {'yes' if t['met'] else 'NO'} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
