# make demo: set up .venv and run the main job headless.  make test: every test.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT ?= runs/demo-ch2

.PHONY: demo test test-all bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/proactive run scenarios/ch2.toml --out $(DEMO_OUT) --force
	@echo "demo done: summary $(DEMO_OUT)/summary.json, plots $(DEMO_OUT)/plots/"

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

bench: $(STAMP)
	$(BIN)/pip install --quiet -e '.[test,bench]'
	$(BIN)/python bench/inference.py
	$(BIN)/python bench/planner.py
	$(BIN)/python bench/loop.py

clean:
	rm -rf $(VENV) runs .pytest_cache
