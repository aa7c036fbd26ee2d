# One command to run the app, one to pass the tests; both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

POSTGRES_TEST_URL ?= postgresql+psycopg://postgres@127.0.0.1:5432/test

.PHONY: serve test test-fast test-postgres lint bench fuzz browser clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip >/dev/null

$(VENV)/.runtime: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e .
	touch $@

$(VENV)/.dev: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e '.[dev]'
	touch $@ $(VENV)/.runtime

serve: $(VENV)/.runtime  ## set up and run the app on the embedded SQLite default
	$(BIN)/inhand serve

browser:  ## Debian's chromium for the browser tests (Playwright cannot download one here)
	@command -v chromium >/dev/null || (apt-get update && apt-get install -y chromium)

test: $(VENV)/.dev browser  ## set up and pass the whole test suite
	$(BIN)/pytest

test-fast: $(VENV)/.dev  ## the suite without browser and slow tests
	$(BIN)/pytest -m "not e2e and not slow"

test-postgres: $(VENV)/.dev  ## the suite (without the browser) against PostgreSQL
	INHAND_TEST_DATABASE_URL=$(POSTGRES_TEST_URL) $(BIN)/pytest -m "not e2e"

lint: $(VENV)/.dev
	$(BIN)/ruff check app tests bench

bench: $(VENV)/.dev  ## the benchmarks (never part of the tests)
	$(BIN)/python -m bench --quick

fuzz: $(VENV)/.dev  ## schemathesis against a real `inhand serve`, every check, >= 10,000 cases
	$(BIN)/python -m tests.contract_fuzz --max-examples 200

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .hypothesis
