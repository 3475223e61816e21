"""The HTTP service from Python: start ``loopkin serve`` on a free loopback port, ask it for the paper's plan and
for the SCARA's fastest feasible speed, and stop it.

Run from the top of a checkout: ``python examples/service_client.py``. Uses the standard library only (any HTTP
client will do). The answers are exactly ``loopkin plan --json`` and ``loopkin fit --json --arm scara``.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
import urllib.request
from typing import Any


def post(url: str, body: dict[str, Any]) -> Any:
    request = urllib.request.Request(url, json.dumps(body).encode(), {"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=120) as answer:
        return json.load(answer)


def wait_for(url: str, seconds: float = 60.0) -> Any:
    """GET ``url`` until it answers (the port is open before the workers have loaded the arms)."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as answer:
                return json.load(answer)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def main() -> None:
    loopkin = shutil.which("loopkin") or sys.exit("the loopkin command is not on PATH (activate the venv)")
    # --port 0: the system picks a free port; the server prints it on its first line (on stderr).
    server = subprocess.Popen([loopkin, "serve", "--port", "0", "--workers", "1"], stderr=subprocess.PIPE, text=True)
    try:
        assert server.stderr is not None
        line = server.stderr.readline()
        found = re.search(r"http://127\.0\.0\.1:(\d+)", line)
        if found is None:
            sys.exit(f"loopkin serve did not start: {line.strip()}")
        url = f"http://127.0.0.1:{found[1]}"
        print("health:", wait_for(f"{url}/health")["status"])
        plan = post(f"{url}/plan", {})  # the paper's example
        print(f"plan: t_e = {plan['timing']['t_e']:.6f} s, R = {plan['geometry']['R']:.6f} m")
        fit = post(f"{url}/fit", {"arm": "scara"})
        binding = fit["binding"]
        print(f"fit: scara v_max = {fit['v_max']:.7f} m/s, bound by {binding['joint']} {binding['quantity']}")
    finally:
        server.terminate()
        server.wait(timeout=30)


if __name__ == "__main__":
    main()
