# Two entry points for a fresh machine: `make demo` and `make test`.
VENV ?= .venv
PY := $(VENV)/bin/python
DEMO_DIR ?= demo_output

.PHONY: venv demo test lint bench clean

venv:
	@bash scripts/setup_env.sh $(VENV)

demo: venv
	@$(PY) -m room_segmentation.demo --output $(DEMO_DIR)

test: venv
	@$(PY) -m ruff check .
	@$(PY) -m pytest

lint: venv
	@$(PY) -m ruff check .

clean:
	rm -rf $(DEMO_DIR) build install log .pytest_cache
