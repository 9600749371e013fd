# The two commands of the README: `make run` and `make test`; `make check` is the quick lane run before each
# commit (lint and every test not marked slow or browser: README, "Tests").
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The exact versions that pass, with their hashes (CPython 3.11, Linux x86-64): the tests' (the package, its test
# tools, setuptools to build it) and the image's (the package and setuptools). `make lock` writes both.
TEST_LOCK := requirements-test.lock
LOCK := requirements.lock

.PHONY: run test lint typecheck install bench screenshots clean lock

# The venv from the lock (every package pinned and hash-checked, nothing resolved), then the project itself,
# editable, with no dependency of its own and built by the locked setuptools.
$(STAMP): pyproject.toml $(TEST_LOCK)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q --require-hashes -r $(TEST_LOCK)
	$(BIN)/pip install -q --no-deps --no-build-isolation -e .
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/cablelink serve

test: lint
	$(BIN)/python -m pytest -q

# The quick lane: lint, then the tests not marked slow (each > 5 s) or browser, in two pytest processes, one a
# core (tests/solver but the verdict's file, with CHECK_MOVED; the rest, every test that opens a port in
# the second), their outputs one after the other; its time, whole, at the end.
.PHONY: check
# server tests that open no port, run with the solver's half when that evens the two halves out: after the merges of
# 2026-12-24 19:30 UTC the solver's half took 75 s, the rest 85 s; test_records_cli.py (5.4 s, no port) evens them
CHECK_MOVED := tests/server/test_records_cli.py
check: $(STAMP)
	@start=$$(date +%s); $(MAKE) --no-print-directory lint || exit 1; \
	  out=$$(mktemp -d) && trap 'rm -rf "$$out"' EXIT; \
	  $(BIN)/python -m pytest -q -p no:cacheprovider -m "not slow and not browser" tests/solver \
	    --ignore=tests/solver/test_calibration_verdict.py $(CHECK_MOVED) >"$$out/solver" 2>&1 & \
	  solver=$$!; \
	  $(BIN)/python -m pytest -q -p no:cacheprovider -m "not slow and not browser" tests/server tests/package \
	    $(CHECK_MOVED:%=--ignore=%) tests/solver/test_calibration_verdict.py >"$$out/rest" 2>&1; rest=$$?; wait $$solver; solver=$$?; cat "$$out/solver" "$$out/rest"; \
	  echo "make check: $$(( $$(date +%s) - start )) s (lint and the tests not marked slow or browser)"; \
	  test $$solver -eq 0 && test $$rest -eq 0

lint: $(STAMP)
	$(BIN)/ruff check solver server tests benchmarks
	$(MAKE) --no-print-directory typecheck

# mypy on the public API ([tool.mypy] in pyproject.toml lists it) under its import name: the repository's root
# is the package's directory, so mypy is run in a temporary folder holding a link `cablelink` to it. The cache
# stays in the venv: a run after the first takes well under a second.
typecheck: $(STAMP)
	@tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && ln -s "$(CURDIR)" "$$tmp/cablelink" && cd "$$tmp" && \
	  "$(CURDIR)/$(BIN)/mypy" --config-file "$(CURDIR)/pyproject.toml" --cache-dir "$(CURDIR)/$(VENV)/mypy_cache"

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_frequencies.py
	$(BIN)/python benchmarks/bench_simulation.py
	$(BIN)/python benchmarks/bench_identification.py
	$(BIN)/python benchmarks/bench_calibration.py
	$(BIN)/python benchmarks/bench_pretension.py
	$(BIN)/python benchmarks/bench_shaping.py
	$(BIN)/python benchmarks/bench_cli_start.py

# The README's screenshots (docs/screenshots/), taken by the browser tests in Debian's Chromium.
# Only this target writes them: a test run never rewrites tracked files.
screenshots: $(STAMP)
	CABLELINK_SCREENSHOTS=1 $(BIN)/python -m pytest -q -m browser tests/server/test_browser.py tests/server/test_browser_tap.py

# Both locks from pyproject.toml by uv (a pinned release, installed beside the venv), for CPython 3.11 on Linux
# x86-64, with every file's hash. The pins already in the locks are kept; a dependency added to pyproject.toml
# gets its newest release. `make lock UPGRADE=1` moves every pin to the newest release pyproject.toml allows.
UV_VERSION := 0.13.15
UV := $(VENV)/uv/bin/uv
UV_COMPILE := $(UV) pip compile -q --generate-hashes --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
	--custom-compile-command "make lock" $(if $(UPGRADE),--upgrade)
lock:
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	test -x $(UV) || $(BIN)/pip install -q --target $(VENV)/uv 'uv==$(UV_VERSION)'
	$(BIN)/python -c "import tomllib; print(*tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires'], sep='\n')" | \
	  $(UV_COMPILE) pyproject.toml - --extra test -o $(TEST_LOCK)
	$(BIN)/python -c "import tomllib; print(*tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires'], sep='\n')" | \
	  $(UV_COMPILE) pyproject.toml - -c $(TEST_LOCK) -o $(LOCK)

clean:
	rm -rf $(VENV) build *.egg-info
