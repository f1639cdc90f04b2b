# Two commands set up a fresh machine: `make serve` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
HOST   ?= 127.0.0.1
PORT   ?= 8000

.PHONY: serve test test-fast lint typecheck unit bench openapi browser clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Stamps re-run the install whenever pyproject.toml changes.
# The kernels are compiled at install (squeal warmup), not at the first start or job.
$(VENV)/.runtime: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	$(BIN)/squeal warmup
	touch $@

$(VENV)/.test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	$(BIN)/squeal warmup
	touch $@ $(VENV)/.runtime

serve: $(VENV)/.runtime
	$(BIN)/squeal serve --host $(HOST) --port $(PORT)

lint: $(VENV)/.test
	$(BIN)/ruff check domain service tests bench tools conftest.py
	$(BIN)/ruff format --check domain service tests bench tools conftest.py

typecheck: $(VENV)/.test
	$(BIN)/mypy domain service

# Every test and the domain's doctests (tests/ and domain/, see pyproject.toml).
unit: $(VENV)/.test
	$(BIN)/python -m pytest -q

test: lint typecheck unit

# What runs in seconds: everything but the compiled engine, the SciPy and long-double
# references and real servers (the tests marked slow).
test-fast: $(VENV)/.test
	$(BIN)/python -m pytest -q -m "not slow"

bench: $(VENV)/.test
	$(BIN)/python bench/domain.py
	$(BIN)/python bench/predict.py
	$(BIN)/python bench/simulate.py

openapi: $(VENV)/.runtime
	$(BIN)/python -m service.export_openapi > openapi/openapi.json

# Debian's Chromium and its driver, for tests/test_explorer_browser.py (Selenium drives them;
# Selenium Manager never downloads a browser): installed only where either is missing.
browser:
	@if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ]; then \
		apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver; \
	fi

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis

# The paper's Figs 3-10 regenerated from the domain into docs/figures (tools/paper_figures.py).
.PHONY: figures
figures: $(VENV)/.runtime
	$(BIN)/python -m tools.paper_figures --out docs/figures
