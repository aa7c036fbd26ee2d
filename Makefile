# One command to run the app, one to pass the tests; both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

POSTGRES_TEST_URL ?= postgresql+psycopg://postgres@127.0.0.1:5432/test
#: pytest-xdist workers (auto: one per core; in make test the browser tests take one).
WORKERS ?= auto
#: What test-under-load runs beside the CPU hog (e.g. UNDER_LOAD="bash .ci/run").
UNDER_LOAD ?= $(MAKE) test

.PHONY: serve test test-fast test-postgres test-under-load lint bench fuzz browser stress-ng clean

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

stress-ng:  ## Debian's stress-ng, the CPU hog of test-under-load
	@command -v stress-ng >/dev/null || (apt-get update && apt-get install -y stress-ng)

# The browser tests share one server and one browser, in one xdist worker of their own
# (tests/conftest.py groups them); the other tests spread over the remaining workers.
test: $(VENV)/.dev browser  ## set up and pass the whole test suite (docs/testing.md)
	$(BIN)/pytest -n $(WORKERS) --dist loadgroup

test-fast: $(VENV)/.dev  ## the suite without browser and slow tests
	$(BIN)/pytest -n $(WORKERS) -m "not e2e and not slow"

test-postgres: $(VENV)/.dev  ## the suite (without the browser) against PostgreSQL
	INHAND_TEST_DATABASE_URL=$(POSTGRES_TEST_URL) $(BIN)/pytest -n $(WORKERS) -m "not e2e"

# One shell for the recipe: the hog (a worker per core, ended with this recipe whatever the
# outcome, and after 3 hours at the latest) runs beside the tests, whose exit code is kept.
test-under-load: $(VENV)/.dev browser stress-ng  ## make test with a CPU hog on every core beside it
	stress-ng --cpu 0 --timeout 3h --quiet & hog=$$!; \
	trap 'kill $$hog; wait $$hog' EXIT; \
	$(UNDER_LOAD)

lint: $(VENV)/.dev
	$(BIN)/ruff check app tests bench

bench: $(VENV)/.dev  ## the benchmarks (never part of the tests)
	$(BIN)/python -m bench --quick

fuzz: $(VENV)/.dev  ## schemathesis against a real `inhand serve`, every check, >= 10,000 cases
	$(BIN)/python -m tests.contract_fuzz --max-examples 200

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .hypothesis
