# loopkin: `make demo` runs the main job, `make test` the whole test suite. Both create .venv and install the
# pinned dependencies when they are missing. Needs only Python >= 3.11 with pip (and, for the browser test, Debian's
# chromium, which `make test` installs with apt-get when it can).

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.loopkin-installed
EXTRA  ?= test

.PHONY: demo test lint bench browser clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[$(EXTRA)]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/loopkin demo --out loopkin-demo

test: $(STAMP) browser
	$(BIN)/python -m pytest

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

# Benchmarks (benchmarks/run.py): the chain against the Pinocchio floor, numerical IK against Robotics Toolbox and
# IKPy (the bench extra, installed here), RNEA, scaling. QUICK=1: reduced repeats, under a minute. Prints a table and
# writes BENCH_OUT (JSON).
BENCH_OUT ?= bench-results.json
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[bench]'
	$(BIN)/python benchmarks/run.py $(if $(QUICK),--quick) --out $(BENCH_OUT)

clean:
	rm -rf $(VENV) loopkin-demo .pytest_cache .hypothesis .mypy_cache .ruff_cache
