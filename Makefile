# `make test` and `make demo` work from a fresh clone: they create .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: test test-all test-fast test-blender test-blender-all blender demo bench lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The test extra holds dask[distributed]: the Dask tests run, never skip, under make test.
$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test,plot]'
	touch $@

$(VENV)/.installed-plot: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[plot]'
	touch $@

$(VENV)/.installed-bench: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[bench,usd,dask,fast]'
	touch $@

# The Khronos glTF validator (npm gltf-validator, run by node) judges every glTF file the tests
# write; tests/test_gltf_validator.py installs it here too when it is missing, and is skipped
# where node is absent.
GLTF_VALIDATOR := .cache/gltf-validator
$(GLTF_VALIDATOR)/.installed:
	@if command -v npm >/dev/null 2>&1; then \
		mkdir -p $(GLTF_VALIDATOR) && \
		npm install --prefix $(GLTF_VALIDATOR) --no-audit --no-fund --silent gltf-validator && \
		touch $@; \
	else echo "npm not found: the glTF validator tests will be skipped"; fi

# make test: the core suite, then the add-on against the current Blender LTS when Python 3.11 is
# there to run bpy (else one line says the Blender tests were skipped). make test-all (CI,
# .ci/run): the core suite and every Blender series, and Python 3.11 is required.
# make test-fast: the core suite without the tests marked slow, for the inner loop.
test: $(VENV)/.installed-test $(GLTF_VALIDATOR)/.installed
	$(BIN)/python -m pytest
	@if command -v $(PYTHON_BLENDER) >/dev/null 2>&1; then \
		$(MAKE) --no-print-directory test-blender-$(BLENDER_LTS); \
	else echo "$(PYTHON_BLENDER) not found: Blender tests skipped (bpy needs Python 3.11; make test-all runs them all)"; fi

test-all: $(VENV)/.installed-test $(GLTF_VALIDATOR)/.installed
	@command -v $(PYTHON_BLENDER) >/dev/null 2>&1 || \
		{ echo "$(PYTHON_BLENDER) not found: make test-all runs the Blender tests, which need Python 3.11"; exit 1; }
	$(BIN)/python -m pytest
	$(MAKE) --no-print-directory test-blender-all

test-fast: $(VENV)/.installed-test
	$(BIN)/python -m pytest -m "not slow"

# eulerfilter.blender runs against real Blender: bpy from PyPI (Python 3.11 only, ~370 MB a wheel),
# one venv per Blender series: .venv-blender-4.2, -4.5, -5.0. NumPy as Blender 4.2 to 5.0 ship it
# (1.26; the bpy 4.2 wheel does not pin it, 4.5 and 5.0 pin <2).
# `make test-blender BLENDER_VERSIONS=4.2` runs one series; `make test-blender-all` runs all three.
PYTHON_BLENDER ?= python3.11
BLENDER_ALL := 4.2 4.5 5.0
# The current long-term-support series, the one make test runs.
BLENDER_LTS := 4.5
BLENDER_VERSIONS ?= $(BLENDER_ALL)
VENV_BLENDER := .venv-blender-

.PRECIOUS: $(VENV_BLENDER)%/.installed
$(VENV_BLENDER)%/.installed: pyproject.toml
	test -x $(VENV_BLENDER)$*/bin/python || $(PYTHON_BLENDER) -m venv $(VENV_BLENDER)$*
	$(VENV_BLENDER)$*/bin/python -m pip install --quiet --upgrade pip
	$(VENV_BLENDER)$*/bin/python -m pip install --quiet -e '.[blender]' 'bpy==$*.*' 'numpy>=1.26,<2' \
		'pytest>=7.4' 'hypothesis>=6.80' 'matplotlib>=3.6,<3.10'
	touch $@

# One run per series; each prints "bpy <version>" in its header and a line when it is done.
test-blender-%: $(VENV_BLENDER)%/.installed
	@echo "=== eulerfilter.blender against bpy $*.x ($(VENV_BLENDER)$*) ==="
	EULERFILTER_BPY_SERIES=$* $(VENV_BLENDER)$*/bin/python -m pytest \
		-c tests_blender/pytest.ini --rootdir=. tests_blender src/eulerfilter/blender

test-blender: $(addprefix test-blender-,$(BLENDER_VERSIONS))

test-blender-all: $(addprefix test-blender-,$(BLENDER_ALL))

blender:
	$(PYTHON) blender/build_extension.py --out-dir dist

demo: $(VENV)/.installed-plot
	$(BIN)/eulerfilter demo

bench: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/bench_unroll.py
	$(BIN)/python benchmarks/bench_bvh.py
	$(BIN)/python benchmarks/bench_usd.py
	$(BIN)/python benchmarks/bench_single.py
	$(BIN)/python benchmarks/bench_matrix.py
	$(BIN)/python benchmarks/bench_bounds.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/accuracy.py

lint: $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet 'ruff>=0.5'
	$(BIN)/ruff check src tests tests_blender benchmarks examples fuzz blender

clean:
	rm -rf $(VENV) .cache .venv-blender $(addprefix $(VENV_BLENDER),$(BLENDER_ALL)) build dist .pytest_cache .hypothesis
