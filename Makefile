# Two entry points on a fresh machine with Python 3.11 and gcc:
#   make verify   the full verification with its report (the main job)
#   make test     the whole test suite
PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: verify test lint notebooks codegen bench clean

$(VENV)/bin/python:
	$(shell command -v $(PYTHON) || command -v python3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q -e '.[verify,test,notebooks]'
	touch $(STAMP)

# Runs every claim and every catalog entry, prints the table with timings, rewrites report.json and REPORT.md.
verify: $(STAMP)
	$(PY) -m proofs --json report.json --report REPORT.md

# The whole suite: doctests, claims and certificates, catalog and mutation test, report drift, generated code
# (drift, compile with -Werror, ULP accuracy), calibration, optics, notebooks.
test: $(STAMP)
	$(PY) -m pytest -q --doctest-modules proofs tests

lint: $(STAMP)
	$(PY) -m ruff check proofs codegen tests bench notebooks tools

notebooks: $(STAMP)
	$(PY) notebooks/build.py --html

# Regenerate codegen/gen/ from the certified expressions (the drift test fails until this is run).
codegen: $(STAMP)
	$(PY) -m codegen --update

bench: $(STAMP)
	$(PY) bench/bench_projection.py

clean:
	rm -rf $(VENV) build *.egg-info notebooks/_build
