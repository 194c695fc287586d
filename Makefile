# Two commands a newcomer needs: `make reproduce` and `make test`. Each builds .venv from
# environment.txt when it is missing or older than environment.txt / pyproject.toml.
PYTHON ?= python3
# OpenBLAS worker threads only slow down the solvers' small array operations (benchmarks/RESULTS.md:
# a typical solve 0.14 s with one thread, 0.19 s with two).
# MPLBACKEND is deliberately left alone: notebooks must run with the inline backend they were saved with.
export OPENBLAS_NUM_THREADS ?= 1
unexport MPLBACKEND
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.mtlib-installed
DOCS_STAMP := $(VENV)/.mtlib-docs-installed

.PHONY: reproduce test test-fast test-portable fuzz test-ui docs docs-deps lab bench clean venv notebooks golden

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet pip==26.3
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	@touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/mtlib reproduce

# re-execute every notebook and store its outputs (after a change that moves a printed number)
notebooks: $(STAMP)
	$(BIN)/mtlib reproduce --save

# the suite on TEST_WORKERS processes (pytest-xdist; --dist loadfile keeps each file, and so each notebook's cells, in
# one worker)
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/ruff check mtlib tests benchmarks
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

# the quick check while editing (under a minute): ruff, the tests not marked slow and the doctests, no notebooks
test-fast: $(STAMP)
	$(BIN)/ruff check mtlib tests benchmarks
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile -m "not slow" tests mtlib

# the whole suite again with another OpenBLAS kernel (a CI step of its own, about 8 minutes with the pass below): a
# result that round-off decides fails here. Sandybridge (AVX, no FMA) runs on every x86-64 machine of this kind and differs from the kernel OpenBLAS
# picks for it (Haswell or Zen; SkylakeX where AVX-512 is present); PORTABLE_CORETYPE picks another. pytest's header
# line "OpenBLAS kernels" shows the kernels in use.
PORTABLE_CORETYPE ?= Sandybridge
# Then the notebooks once more with every parameter moved by ~1e-14 (MTLIB_PERTURB_INPUTS, mtlib/model/params.py): a
# printed number or an assert that changes under it depends on round-off.
test-portable: $(STAMP)
	OPENBLAS_CORETYPE=$(PORTABLE_CORETYPE) $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile
	MTLIB_PERTURB_INPUTS=1 $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile notebooks

# the property-based tests on new random inputs (tests/conftest.py's "explore" profile; `make test` draws the same
# inputs every run)
fuzz: $(STAMP)
	HYPOTHESIS_PROFILE=explore $(BIN)/python -m pytest tests/test_input_safety.py tests/model/test_expression_safety.py \
		tests/test_cache_safety.py tests/test_hostile_properties.py

# the documentation site in build/docs (open build/docs/index.html): Sphinx + myst-nb, the notebooks with their
# stored outputs (none is executed), the API from the docstrings. Its tools are pinned in docs/requirements.txt
# and installed into .venv; -E rebuilds every page so that -W sees every warning, and any warning fails it.
docs-deps: $(DOCS_STAMP)

$(DOCS_STAMP): docs/requirements.txt $(STAMP)
	$(BIN)/python -m pip install --quiet -r docs/requirements.txt
	@touch $@

docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -b html -E -W --keep-going -q docs build/docs
	@echo "docs: build/docs/index.html"

# the real-browser tests (tests/ui, not part of `make test`): JupyterLab in headless Chromium. Installs Debian's
# chromium (as root) and environment-ui.txt when missing; prints "SKIPPED: reason" when it cannot.
test-ui: $(STAMP)
	@bash tests/ui/run.sh $(BIN)/python

lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/

# every benchmark, each (re)writing its own section of benchmarks/RESULTS.md (~15 min)
bench: $(STAMP)
	$(BIN)/python benchmarks/derivation_timing.py
	$(BIN)/python benchmarks/solver_benchmark.py
	$(BIN)/python benchmarks/envelope_benchmark.py --write
	$(BIN)/python benchmarks/speed_vs_error.py --study --write
	$(BIN)/python benchmarks/estimate_bounds.py --write
	$(BIN)/python benchmarks/sweep_throughput.py --write
	$(BIN)/python benchmarks/state_space.py --write
	$(BIN)/python benchmarks/scenes.py --write
	$(BIN)/python benchmarks/long_rods.py --write
	$(BIN)/python benchmarks/domain_estimate.py --write
	$(BIN)/python benchmarks/solve_stages.py --write
	$(BIN)/python benchmarks/media_bounds.py --write

clean:
	rm -rf figures results .mtlib-cache build *.egg-info
	find . -name __pycache__ -prune -exec rm -rf {} +

# the golden calls (issue 29): ~35 calls recomputed against tests/golden/calls.json, within their error estimates (~1 min)
golden: $(STAMP)
	$(BIN)/python benchmarks/golden_calls.py --check
