# neuroevo: every target works from a fresh clone with only Python 3.11 installed.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: all install install-latest test test-slow test-latest demo bench docs clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)

# the pinned environment (constraints.txt: the versions results are reproduced with)
$(STAMP): $(PY) pyproject.toml constraints.txt
	$(PY) -m pip install --quiet -c constraints.txt pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

# the newest releases inside pyproject.toml's ranges, in their own venv (.venv-latest)
LATEST := .venv-latest
install-latest:
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade pip
	$(LATEST)/bin/python -m pip install --quiet --upgrade --upgrade-strategy eager -e '.[dev]'

test-latest: install-latest
	$(LATEST)/bin/python -m pytest -q

test: $(STAMP)
	$(PY) -m pytest -q

# the docs extra (Sphinx, pinned in constraints.txt) for the API reference
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -c constraints.txt -e '.[docs]'
	touch $(DOCS_STAMP)

# the slow tier builds the API reference too (tests/test_docs.py)
test-slow: $(STAMP) $(DOCS_STAMP)
	$(PY) -m pytest -q -m slow

# the API reference, generated from the docstrings: build/docs/html/index.html
docs: $(DOCS_STAMP)
	$(PY) -m sphinx -q -b html docs/api build/docs/html

demo: $(STAMP)
	$(VENV)/bin/neuroevo demo

# every benchmark prints figures and ends with one JSON line; run on a quiet machine
bench: $(STAMP)
	$(PY) benchmarks/plant.py
	$(PY) benchmarks/closed_loop.py
	$(PY) benchmarks/bundles.py
	$(VENV)/bin/neuroevo bench
	$(PY) benchmarks/dask_scaling.py
	$(PY) benchmarks/dask_study.py
	$(PY) benchmarks/recruitment_metrics.py

clean:
	rm -rf $(VENV) $(LATEST) runs build *.egg-info
