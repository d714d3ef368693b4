# Two entry points on a fresh machine with Python 3.11 and gcc:
#   make verify   the full verification with its report (the main job)
#   make test     the whole test suite
PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# the compiled catadioptric._ext (setup.py), rebuilt in place when a source changes; catadioptric.fast never
# uses a build from other sources (it warns and takes the numpy functions), so a stale build cannot pass
EXT    := $(VENV)/.ext-built
EXT_SOURCES := setup.py codegen/gen/catadioptric.h codegen/gen/catadioptric.c codegen/gen/catadioptric_py.c
# the repository's modules byte-compiled (Python writes no .pyc where PYTHONDONTWRITEBYTECODE is set, and
# then compiles every module again in each new process: 0.15-0.2 s of a 1 s `check`). Not a cache of
# results: Python takes a .pyc only while it matches its source's size and time, else compiles the source.
PYC    := $(VENV)/.bytecode
PY_SOURCES := $(shell find proofs codegen -name '*.py' -not -path '*/__pycache__/*')

.PHONY: verify test lint notebooks lab codegen bench clean ext

$(VENV)/bin/python:
	$(shell command -v $(PYTHON) || command -v python3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q -e '.[verify,test,notebooks]'
	touch $(STAMP) $(EXT)

$(EXT): $(EXT_SOURCES) $(STAMP)
	$(PY) setup.py -q build_ext --inplace --force
	touch $(EXT)

ext: $(EXT)

$(PYC): $(PY_SOURCES) $(STAMP)
	$(PY) -m compileall -q proofs codegen
	touch $(PYC)

# Runs every claim and every catalog entry, prints the table with timings, rewrites report.json and REPORT.md.
verify: $(STAMP) $(PYC)
	$(PY) -m proofs --json report.json --report REPORT.md

# The whole suite: doctests, claims and certificates, catalog and mutation test, report drift, generated code
# (drift, compile with -Werror, ULP accuracy), calibration, optics, notebooks.
test: $(STAMP) $(EXT) $(PYC)
	$(PY) -m ruff check proofs codegen tests bench notebooks tools
	$(PY) -m pytest -q --doctest-modules proofs tests

lint: $(STAMP)
	$(PY) -m ruff check proofs codegen tests bench notebooks tools

notebooks: $(STAMP)
	$(PY) notebooks/build.py --html

# JupyterLab on the lectures: a double click opens notebooks/NN_name.py as a notebook (jupytext's viewer,
# set for this venv only), saved with its outputs to the paired, gitignored NN_name.ipynb; the kernels import
# the repository's proofs/ and codegen/.
lab: $(STAMP)
	$(VENV)/bin/jupytext-config --settings-file $(VENV)/etc/jupyter/labconfig/default_setting_overrides.json \
		set-default-viewer python
	PYTHONPATH=$(CURDIR)$${PYTHONPATH:+:$$PYTHONPATH} $(VENV)/bin/jupyter lab --notebook-dir=notebooks \
		$$([ "$$(id -u)" = 0 ] && echo --allow-root)

# Regenerate codegen/gen/ from the certified expressions (the drift test fails until this is run).
codegen: $(STAMP)
	$(PY) -m codegen --update

bench: $(STAMP) $(EXT) $(PYC)
	$(PY) bench/run.py

clean:
	rm -rf $(VENV) build *.egg-info notebooks/_build codegen/catadioptric/_ext.*.so
