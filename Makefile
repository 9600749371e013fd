# The two commands of the README: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck install bench screenshots clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/cablelink serve

test: lint
	$(BIN)/python -m pytest -q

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
	CABLELINK_SCREENSHOTS=1 $(BIN)/python -m pytest -q -m browser tests/server/test_browser.py

clean:
	rm -rf $(VENV) build *.egg-info
