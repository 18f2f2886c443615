# `make run` and `make test` do all the set-up on a fresh machine (see README.md).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PIP_VERSION := 26.3

.PHONY: install browser run test test-fast migrate load-data lint-imports bench clean

# The tiers (tests/README.md). make test runs every one, on as many workers as the machine
# has cores, and prints the 25 slowest tests; make test-fast is the inner loop: SQLite,
# in-process, no simulator scenes, no subprocesses, no browser, no fuzzing.
TEST_WORKERS ?= auto
FAST_TIER    := not (postgres or sim or process or browser or fuzz or slow)

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check "pip==$(PIP_VERSION)"
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

# The dashboard's browser tests drive Debian's chromium (Playwright's own browser download
# does not work here); without root or apt-get they are skipped and say why.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing Debian's chromium for the browser tests" >&2; \
	    apt-get install -y -q chromium >/dev/null 2>&1 || \
	      { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }; \
	  else echo "chromium is missing and cannot be installed here (needs root and apt-get)" >&2; fi; }

run: install
	$(BIN)/akg migrate
	$(BIN)/akg load-data
	$(BIN)/akg keys local
	@echo "serving http://$${AKG_HOST:-127.0.0.1}:$${AKG_PORT:-8000}/ (the dashboard; API docs at /docs). The whole story, in a second terminal: .venv/bin/akg demo"
	$(BIN)/akg serve

test: install browser
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadgroup --durations=25 $(PYTEST_ARGS)

test-fast: install
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadgroup -m "$(FAST_TIER)" $(PYTEST_ARGS)

migrate: install
	$(BIN)/akg migrate

load-data: install
	$(BIN)/akg load-data

lint-imports: install
	$(BIN)/lint-imports

clean:
	rm -rf $(VENV) var .pytest_cache .hypothesis
