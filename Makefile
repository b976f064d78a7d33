# Quick start: `make demo` (set up + run the demo), `make test` (set up + run the tests).
SHELL := /bin/bash
VENV := .venv/bin

.PHONY: setup demo test test-fast lint format

setup:
	bash scripts/setup.sh

demo: setup
	source scripts/env.sh && $(VENV)/cograsp demo

test: setup
	source scripts/env.sh && $(VENV)/python -m pytest -q -n auto --maxprocesses 4 --dist worksteal

test-fast: setup
	source scripts/env.sh && $(VENV)/python -m pytest -q -n auto --maxprocesses 4 --dist worksteal -m "not slow"

lint: setup
	$(VENV)/ruff format --check . && $(VENV)/ruff check .

format: setup
	$(VENV)/ruff format . && $(VENV)/ruff check --fix .
