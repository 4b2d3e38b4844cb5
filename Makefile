# neuroevo: every target works from a fresh clone with only Python 3.11 installed.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: all install test test-slow demo bench clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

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
	rm -rf $(VENV) runs build *.egg-info
