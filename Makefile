# Two commands a newcomer needs: `make reproduce` and `make test`. Each builds .venv from
# environment.txt when it is missing or older than environment.txt / pyproject.toml.
PYTHON ?= python3
# OpenBLAS worker threads only slow down the small array operations of the solvers (measured 2-10x).
# MPLBACKEND is deliberately left alone: notebooks must run with the inline backend they were saved with.
export OPENBLAS_NUM_THREADS ?= 1
unexport MPLBACKEND
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.mtlib-installed

.PHONY: reproduce test lab bench clean venv notebooks

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	@touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/mtlib reproduce

# re-execute every notebook and store its outputs (after a change that moves a printed number)
notebooks: $(STAMP)
	$(BIN)/mtlib reproduce --save

test: $(STAMP)
	$(BIN)/python -m pytest

lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/

bench: $(STAMP)
	for b in benchmarks/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf figures results .mtlib-cache build *.egg-info
	find . -name __pycache__ -prune -exec rm -rf {} +
