# loopkin: `make demo` runs the main job, `make test` the whole test suite. Both create .venv and install the
# pinned dependencies when they are missing. Needs only Python >= 3.11 with pip (and, for the browser test, Debian's
# chromium, which `make test` installs with apt-get when it can).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.loopkin-installed
EXTRA  ?= test

.PHONY: demo test docs lint bench browser clean serve bench-service wrk bench-study

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[$(EXTRA)]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/loopkin demo --out loopkin-demo

test: $(STAMP) browser docs
	$(BIN)/python -m pytest

# The documentation site (MkDocs Material, docs/ and mkdocs.yml) into site/: offline, strict (a broken link, a
# missing anchor or reference fails); the CLI and HTTP references are generated from the code as it builds.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict

# Debian's chromium for the replay test in a real browser; installed only when missing and apt-get is usable.
browser:
	@if command -v chromium >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian's chromium for the browser test"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	else echo "note: chromium is missing and cannot be installed here; the browser test will be skipped"; fi

lint: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports

# Benchmarks (benchmarks/run.py): the chain against the Pinocchio floor, numerical IK against Robotics Toolbox and
# IKPy (the bench extra, installed here), RNEA, scaling. QUICK=1: reduced repeats, under a minute. Prints a table and
# writes BENCH_OUT (JSON).
BENCH_OUT ?= bench-results.json
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[bench]'
	$(BIN)/python benchmarks/run.py $(if $(QUICK),--quick) --out $(BENCH_OUT)

# The HTTP API (loopkin serve) on loopback; HOST=0.0.0.0 serves other machines too, and then needs a token
# (LOOPKIN_TOKEN or `loopkin serve --token-file`: serve refuses to start beyond loopback without one).
HOST    ?= 127.0.0.1
PORT    ?= 8000
WORKERS ?= 2
serve: $(STAMP)
	$(BIN)/loopkin serve --host $(HOST) --port $(PORT) --workers $(WORKERS)

# Load and soak of the HTTP API (benchmarks/bench_service.py) with Debian's wrk, installed here when missing:
# per endpoint req/s, p50/p95/p99, errors, server RSS, against the same handlers in process. Loopback only, about
# 7 minutes (SOAK=300 s of it; QUICK=1: about a minute). Prints a table and writes BENCH_SERVICE_OUT (JSON).
BENCH_SERVICE_OUT ?= bench-service.json
SOAK ?= 300
bench-service: $(STAMP) wrk
	$(BIN)/python benchmarks/bench_service.py $(if $(QUICK),--quick) --soak $(SOAK) --out $(BENCH_SERVICE_OUT)

wrk:
	@if command -v wrk >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian's wrk for the service benchmark"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq wrk >/dev/null; \
	else echo "wrk is missing and cannot be installed here (apt-get as root); install it to run bench-service"; exit 1; fi

clean:
	rm -rf $(VENV) loopkin-demo site .pytest_cache .hypothesis .mypy_cache .ruff_cache

# The tracking study's benchmarks (benchmarks/bench_study.py): per-evaluation cost, LocalCluster 1 and 2 workers
# against a plain loop and two plain processes over 200 evaluations, worker memory. QUICK=1: 40 evaluations.
BENCH_STUDY_OUT ?= bench-study.json
bench-study: $(STAMP)
	$(BIN)/python benchmarks/bench_study.py $(if $(QUICK),--quick) --out $(BENCH_STUDY_OUT)
