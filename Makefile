# Two entry points on a fresh machine with Python 3.11 and gcc:
#   make verify   the full verification with its report (the main job)
#   make test     the whole test suite
PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: verify test lint clean

$(VENV)/bin/python:
	$(shell command -v $(PYTHON) || command -v python3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q -e '.[test,notebooks]'
	touch $(STAMP)

verify: $(STAMP)
	$(PY) -m proofs --json report.json --report REPORT.md

test: $(STAMP)
	$(PY) -m pytest -q --doctest-modules proofs tests

lint: $(STAMP)
	$(PY) -m ruff check proofs codegen tests bench

clean:
	rm -rf $(VENV) build *.egg-info
