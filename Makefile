# Two commands a newcomer needs: `make reproduce` and `make test`. Each builds .venv from
# environment.txt when it is missing or older than environment.txt / pyproject.toml.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.mtlib-installed

.PHONY: reproduce test lab bench clean venv

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	@touch $(STAMP)

reproduce: $(STAMP)
	MPLBACKEND=Agg $(BIN)/mtlib reproduce

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest

lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/

bench: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python benchmarks/run_all.py

clean:
	rm -rf figures results .mtlib-cache build *.egg-info
	find . -name __pycache__ -prune -exec rm -rf {} +
