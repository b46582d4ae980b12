# sgpgrid: `make install`, `make test`, `make run`, `make bench`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install test lint format run bench coverage clean

install: $(STAMP)

# The venv is rebuilt only when the project's dependencies change.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,dask]'
	touch $(STAMP)

# ruff, and the import layers (model <- workspace <- {analysis, planning} <- app; pyproject.toml)
lint: install
	$(VENV)/bin/ruff check sgpgrid tests benchmarks
	$(VENV)/bin/ruff format --check sgpgrid tests benchmarks
	$(VENV)/bin/lint-imports

format: install
	$(VENV)/bin/ruff format sgpgrid tests benchmarks
	$(VENV)/bin/ruff check --fix sgpgrid tests benchmarks

test: lint
	$(PY) -m pytest -q

# Branch coverage of sgpgrid/ with the kernels interpreted (NUMBA_DISABLE_JIT=1), so their
# lines count too; the tests marked slow (large grids, pointless without the JIT) are left out.
coverage: install
	NUMBA_DISABLE_JIT=1 $(PY) -m pytest -q -m "not slow" -p no:randomly \
		--cov=sgpgrid --cov-branch --cov-report=term --cov-report=html:htmlcov

run: install
	$(VENV)/bin/sgpgrid run configs/quick.yaml

# The benchmark baselines (dask-image; OMPL for the planner comparisons) only for `make bench`.
$(VENV)/.bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,dask,bench]'
	touch $@

bench: $(VENV)/.bench
	$(PY) -m benchmarks $(BENCH_ARGS)

clean:
	rm -rf results .pytest_cache build *.egg-info htmlcov .coverage
