# The README's two commands: `make demo` (the main job) and `make test` (lint + every
# test). Both run `make setup` first, which creates or reuses .venv.
VENV ?= $(CURDIR)/.venv
PY := $(VENV)/bin/python
# `make test PYTEST_ARGS="-n auto --dist loadgroup"` runs the suite on every core (README)

.PHONY: setup test lint unit demo bench lock clean

setup:
	@bash tools/setup_env.sh

lint: setup
	$(VENV)/bin/ruff check --no-cache src bench tools
	$(VENV)/bin/ruff format --no-cache --check src bench tools

test: setup lint
	$(PY) -m pytest $(PYTEST_ARGS) --durations=25

# the unit tier (no node, no process) without the slow survey simulations and fuzzing;
# the other tiers: pytest -m node, -m process, -m slow
unit: setup
	$(PY) -m pytest -m "unit and not slow" -q -p no:cacheprovider

demo: setup
	$(VENV)/bin/morvarid demo $(DEMO_ARGS)

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

lock:
	rm -rf /tmp/morvarid-lock-venv && python3.11 -m venv /tmp/morvarid-lock-venv
	/tmp/morvarid-lock-venv/bin/pip install -q -r requirements.in
	/tmp/morvarid-lock-venv/bin/pip freeze | python3 tools/lock_filter.py > requirements.lock

clean:
	rm -rf $(VENV) runs build install log
