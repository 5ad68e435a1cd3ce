# Set-up and everyday commands. `make test` and `make demo` work on a fresh machine with Python 3.11.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
# The report tests drive Debian's headless Chromium (no browser download); override to use another.
SCARA_TPP_CHROMIUM ?= /usr/bin/chromium
export SCARA_TPP_CHROMIUM
SOURCES := scara tpp optimization urdf tests examples

.PHONY: test test-fast lint browser urdfdom demo demo3d democycle bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check --no-cache $(SOURCES)
	$(BIN)/ruff format --check --no-cache $(SOURCES)
	$(BIN)/mypy

# Installs Debian's chromium when it is missing and this user may (root, or sudo without a
# password); otherwise stops with the one command to run. The browser tests never skip.
browser:
	@if command -v "$(SCARA_TPP_CHROMIUM)" >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian's chromium for the report tests (apt-get install chromium)"; \
		DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	elif command -v apt-get >/dev/null 2>&1 && command -v sudo >/dev/null 2>&1 \
		&& sudo -n true 2>/dev/null; then \
		echo "installing Debian's chromium for the report tests (sudo apt-get install chromium)"; \
		sudo DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
		sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	fi
	@command -v "$(SCARA_TPP_CHROMIUM)" >/dev/null 2>&1 || { echo "error: the report tests need a headless Chromium at \
	$(SCARA_TPP_CHROMIUM): run 'sudo apt-get install chromium' (Debian/Ubuntu) or set \
	SCARA_TPP_CHROMIUM=/path/to/chromium, then make test again" >&2; exit 2; }

# urdfdom's check_urdf (Debian's liburdfdom-tools) checks the URDFs in the tests; installed like
# Chromium when missing, else one line saying what to run.
urdfdom:
	@if command -v check_urdf >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian's liburdfdom-tools for the URDF tests (apt-get install liburdfdom-tools)"; \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liburdfdom-tools >/dev/null || \
		{ DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
		  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liburdfdom-tools >/dev/null; }; \
	elif command -v apt-get >/dev/null 2>&1 && command -v sudo >/dev/null 2>&1 \
		&& sudo -n true 2>/dev/null; then \
		echo "installing Debian's liburdfdom-tools for the URDF tests (sudo apt-get install liburdfdom-tools)"; \
		sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liburdfdom-tools >/dev/null; \
	fi
	@command -v check_urdf >/dev/null 2>&1 || { echo "error: the URDF tests need urdfdom's check_urdf: \
	run 'sudo apt-get install liburdfdom-tools' (Debian/Ubuntu), then make test again" >&2; exit 2; }

test: lint browser urdfdom
	$(BIN)/python -m pytest

# Everyday loop: no browser, no many-scenario sweeps, stop at the first failure.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -x -m "not browser and not slow"

demo: $(STAMP)
	mkdir -p out
	$(BIN)/scara-tpp plan examples/scenarios/default.json --method tpp \
		--out out/demo_result.json --html out/demo_report.html
	@echo "open $(CURDIR)/out/demo_report.html in a browser"

# Version 2, the whole arm: a low block the quill lifts over (link and quill clearances printed).
demo3d: $(STAMP)
	mkdir -p out
	$(BIN)/scara-tpp plan examples/scenarios/arm_low_block.json --method tpp \
		--out out/demo3d_result.json --html out/demo3d_report.html
	@echo "open $(CURDIR)/out/demo3d_report.html in a browser"

# A pick-and-place cycle over a low block: cycle time, legs, thermal check.
democycle: $(STAMP)
	mkdir -p out
	$(BIN)/scara-tpp plan examples/scenarios/cycle_low_block.json \
		--out out/democycle_result.json --html out/democycle_report.html
	@echo "open $(CURDIR)/out/democycle_report.html in a browser"

# The full benchmark (docs/benchmarks.md): about 7 minutes on 2 cores; --resume continues it.
bench: $(STAMP)
	$(BIN)/scara-tpp bench --count 100 --seed 2023 --out out/bench --workers 2
	@echo "open $(CURDIR)/out/bench/index.html in a browser"

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
