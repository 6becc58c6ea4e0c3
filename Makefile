# `make demo` sets everything up and runs the main job; `make test` runs the whole test suite.
PYTHON ?= python3
VENV ?= .venv
BIN = $(VENV)/bin

.PHONY: demo test bench clean

demo: $(VENV)/.installed
	$(BIN)/flexarm demo --out out

test: $(VENV)/.installed
	OMP_NUM_THREADS=1 $(BIN)/python -m pytest

bench: $(VENV)/.installed
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_modes.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_fe_vs_analytic.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_fmu.py
	OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_native_fmu.py

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $@

clean:
	rm -rf $(VENV) out build *.egg-info
