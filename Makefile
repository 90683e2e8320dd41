# make demo: set up .venv and run the main job headless.  make test: every test.
# make docs: the documentation site, opened from disk at docs/_build/html/index.html.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
DOCS_STAMP := $(VENV)/.installed-docs
DEMO_OUT ?= runs/demo

.PHONY: demo test test-all bench docs clean

# the demo needs only the package; the tests add their extra (pytest, hypothesis, ray, ...)
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -e .
	touch $(STAMP)

$(TEST_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(TEST_STAMP)

$(DOCS_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

# the main job: corridor-bay, where passive observation is trapped: robot1's default design
# (value of information) against the passive arm on the same seeds (discrete, 4 trials),
# then the default design with both robots as MuJoCo bodies, its replay and a video
demo: $(STAMP)
	$(BIN)/proactive sweep corridor-bay --trials 4 --arms passive,voi --workers 2 \
	  --out $(DEMO_OUT)-sweep --force
	$(BIN)/proactive run corridor-bay --out $(DEMO_OUT) --force --set 'loop.backend="physics"'
	@$(BIN)/proactive video $(DEMO_OUT) --camera oblique --width 480 --height 368 --quiet \
	  || echo "no video.mp4: offscreen rendering (MUJOCO_GL=egl) is not available here"
	@echo "demo done: voi vs passive $(DEMO_OUT)-sweep/sweep.json (plots $(DEMO_OUT)-sweep/plots/),"
	@echo "           physics run: summary $(DEMO_OUT)/summary.json, plots $(DEMO_OUT)/plots/,"
	@echo "           replay $(DEMO_OUT)/replay.html, video (last batch) $(DEMO_OUT)/video.mp4"

test: $(TEST_STAMP)
	$(BIN)/python -m pytest -q

test-all: $(TEST_STAMP)
	$(BIN)/python -m pytest -q -m ''

# every script in bench/, each printing ratios against a baseline run in the same process
bench: $(TEST_STAMP)
	$(BIN)/pip install --quiet -e '.[test,bench]'
	@{ echo "# Benchmarks ($$(date -u +%F), $$(nproc) CPUs; written by make bench)"; \
	  for s in bench/*.py; do echo; echo "## $$s"; echo; $(BIN)/python $$s || exit 1; done; \
	} > bench/results.md
	@echo "bench results: bench/results.md"

# the site from scratch: the reference pages are generated from the code (docstrings, the
# CLI's parser, the scenario sections), the tutorials run and the gallery shows their output;
# any warning -- a broken link or reference, a failing tutorial -- fails the build
docs: $(DOCS_STAMP)
	rm -rf docs/_build docs/_generated docs/tutorials docs/sg_execution_times.rst
	MUJOCO_GL=egl $(BIN)/python -m sphinx -W --keep-going -n -q -b html docs docs/_build/html
	@echo "docs: open docs/_build/html/index.html"

clean:
	rm -rf $(VENV) runs .pytest_cache docs/_build docs/_generated docs/tutorials \
	  docs/sg_execution_times.rst
