# bionic — every target works on a fresh Debian machine (run as root or with sudo available).
SHELL := /bin/bash
VENV  ?= .venv
PY    := $(VENV)/bin/python
BIONIC := $(VENV)/bin/bionic
PYTEST_ARGS ?=
# two pytest workers (one per core); a module's tests stay on one worker so its fixtures run once
XDIST ?= -n 2 --dist loadfile
# every tier prints its slowest tests, so the next slow one is seen in CI's output
DURATIONS ?= --durations=15
APT_PACKAGES := liggghts openmpi-bin coreutils
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
# let Python and pytest cache bytecode (some machines set PYTHONDONTWRITEBYTECODE=1): the CLI tests
# start many bionic processes and both tiers collect every test module; measured on this machine,
# the unit tier took 78 s with the caches against 101-115 s without them
unexport PYTHONDONTWRITEBYTECODE

.PHONY: install system-deps lint format test test-fast test-unit test-engine test-walkthrough demo paper bench clean

# System packages (LIGGGHTS + MPI) only when missing; --no-install-recommends keeps ParaView out.
system-deps:
	@if ! command -v liggghts >/dev/null 2>&1 || ! command -v mpirun >/dev/null 2>&1; then \
	  echo "installing system packages: $(APT_PACKAGES)"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $(APT_PACKAGES); \
	fi

$(VENV)/.installed: pyproject.toml | system-deps
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,lint]'
	@touch $@

install: system-deps $(VENV)/.installed

# ruff (lint + format check) and mypy: the first gate, seconds, before any test runs
lint: install
	$(VENV)/bin/ruff check cli tests bench
	$(VENV)/bin/ruff format --check cli tests bench
	$(VENV)/bin/mypy

# rewrite the code in the house format and apply ruff's safe fixes
format: install
	$(VENV)/bin/ruff check --fix cli tests bench
	$(VENV)/bin/ruff format cli tests bench

# the full suite, fail fast: lint -> unit tests -> engine tests (the README's test command, CI's gate)
test: install
	@$(MAKE) --no-print-directory lint
	@$(MAKE) --no-print-directory test-unit
	@$(MAKE) --no-print-directory test-engine

# the developer loop: the unit tests not marked slow plus a few engine smoke runs (under 3 minutes on 2 cores)
test-fast: install
	$(PY) -m pytest -q $(XDIST) $(DURATIONS) -m "((not engine and not slow) or smoke) and not walkthrough" $(PYTEST_ARGS)

test-unit: install
	$(PY) -m pytest -q $(XDIST) $(DURATIONS) -m "not engine and not walkthrough" $(PYTEST_ARGS)

test-engine: install
	$(PY) -m pytest -q $(XDIST) $(DURATIONS) -m "engine and not walkthrough" $(PYTEST_ARGS)

# docs/first-study.md followed as written: its marked commands run in order in a fresh copy of the
# repository (a whole quick study: 42.5 min on 2 loaded cores), then every number the doc quotes is
# checked against the study folder; not part of `make test` (one process: the study uses both cores)
test-walkthrough: install
	$(PY) -m pytest -q $(DURATIONS) -m walkthrough tests/walkthrough $(PYTEST_ARGS)

demo: install
	$(BIONIC) study --profile quick

paper: install
	$(BIONIC) study --profile paper

bench: install
	$(PY) bench/run_all.py

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache
