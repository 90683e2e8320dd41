# make demo: set up .venv and run the main job headless.  make test: every test.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
DEMO_OUT ?= runs/demo

.PHONY: demo test test-all bench clean

# the demo needs only the package; the tests add their extra (pytest, hypothesis, ray, ...)
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -e .
	touch $(STAMP)

$(TEST_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(TEST_STAMP)

# the main job: ch4-multi (Algorithm 4) with both robots as MuJoCo bodies
demo: $(STAMP)
	$(BIN)/proactive run scenarios/ch4-multi.toml --out $(DEMO_OUT) --force \
	  --set 'loop.backend="physics"'
	@$(BIN)/proactive video $(DEMO_OUT) --batches 30 --stride 5 --camera oblique \
	  --width 480 --height 368 --quiet \
	  || echo "no video.mp4: offscreen rendering (MUJOCO_GL=egl) is not available here"
	@echo "demo done: summary $(DEMO_OUT)/summary.json, plots $(DEMO_OUT)/plots/,"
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

clean:
	rm -rf $(VENV) runs .pytest_cache
