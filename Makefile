# `make test` and `make demo` work from a fresh clone: they create .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: test demo bench lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test,plot]'
	touch $@

$(VENV)/.installed-plot: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[plot]'
	touch $@

$(VENV)/.installed-bench: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[bench,usd]'
	touch $@

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest

demo: $(VENV)/.installed-plot
	$(BIN)/eulerfilter demo

bench: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/bench_unroll.py
	$(BIN)/python benchmarks/bench_bvh.py
	$(BIN)/python benchmarks/bench_usd.py
	@if [ -f benchmarks/bench_single.py ]; then $(BIN)/python benchmarks/bench_single.py; fi

lint: $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet 'ruff>=0.5'
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) build dist .pytest_cache .hypothesis
