# The two commands of the README: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint install bench screenshots clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/cablelink serve

test: $(STAMP)
	$(BIN)/ruff check solver server tests benchmarks
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check solver server tests benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_frequencies.py
	$(BIN)/python benchmarks/bench_simulation.py
	$(BIN)/python benchmarks/bench_identification.py
	$(BIN)/python benchmarks/bench_calibration.py
	$(BIN)/python benchmarks/bench_shaping.py
	$(BIN)/python benchmarks/bench_cli_start.py

# The README's screenshots (docs/screenshots/), taken by the browser tests in Debian's Chromium.
# Only this target writes them: a test run never rewrites tracked files.
screenshots: $(STAMP)
	CABLELINK_SCREENSHOTS=1 $(BIN)/python -m pytest -q -m browser tests/server/test_browser.py

clean:
	rm -rf $(VENV) build *.egg-info
