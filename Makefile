# Set-up and everyday commands. `make test` and `make demo` work on a fresh machine with Python 3.11.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: test demo lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check scara tpp optimization tests examples
	$(BIN)/ruff format --check scara tpp optimization tests examples
	$(BIN)/mypy

test: lint
	$(BIN)/python -m pytest

demo: $(STAMP)
	mkdir -p out
	$(BIN)/scara-tpp plan examples/scenarios/default.json --method tpp \
		--out out/demo_result.json --html out/demo_report.html
	@echo "open $(CURDIR)/out/demo_report.html in a browser"

bench: $(STAMP)
	$(BIN)/scara-tpp bench plan --count 100 --seed 2023
	$(BIN)/scara-tpp bench optimize --count 100 --seed 2023

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
