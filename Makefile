# Fresh machine to running demo or full test suite in one command each:
#   make demo   - virtual environment, dependencies, release build of the extension, `stereors demo`
#   make test   - the same set-up, then `make lint`, `cargo test` and `pytest` (which also builds the
#                 release wheel, installs it in a fresh venv outside the repo and runs it: tests/test_wheel.py)
#   make browser - Debian's chromium and chromium-driver for the browser test, when absent (apt-get)
#   make lint   - the gates: ruff (lint + format check), mypy, stubtest of _core.pyi; rustfmt, clippy -D warnings
#   make docs   - the API reference from the numpydoc docstrings into docs/api/ (not committed)
# Each step is a file target, so a second run only redoes what changed.

PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
DEPS    := $(VENV)/.deps-installed
EXT     := $(VENV)/.extension-built
RUST_SRC := $(shell find rust -name '*.rs') Cargo.toml Cargo.lock pyproject.toml
PY_SRC  := $(shell find python -name '*.py' -o -name '*.pyi')
DEMO_OUT ?= stereors-demo

.PHONY: demo test cargo-test pytest bench setup clean lint lint-python stubtest docs sdist wheel-test gallery lint-rust browser

demo: $(EXT)
	$(BIN)/stereors demo -o $(DEMO_OUT)

test: browser lint cargo-test pytest

setup: $(EXT)

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(DEPS): requirements-dev.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements-dev.txt
	touch $@

# maturin builds the release extension into python/stereors/ and installs the package
# editable, so Python changes need no rebuild.
$(EXT): $(DEPS) $(RUST_SRC)
	VIRTUAL_ENV=$(abspath $(VENV)) $(BIN)/maturin develop --release --quiet
	touch $@

cargo-test:
	cargo test --quiet

# The control station's browser test (tests/test_station_browser.py) drives Debian's chromium
# headless through chromium-driver: installed with apt-get (as root, or through sudo) when absent.
browser:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then :; else \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium chromium-driver; \
	fi

pytest: $(EXT)
	$(BIN)/python -m pytest -q

wheel-test: $(EXT)
	$(BIN)/python -m pytest -q tests/test_wheel.py

# The gates: Python (ruff, mypy, stubtest) and Rust (rustfmt, clippy -D warnings).
lint: lint-python lint-rust

PY_LINT_PATHS := python tests bench examples docs

# mypy reads python/stereors with the shipped _core.pyi; stubtest checks that stub against the
# built extension (so lint-python needs the build).
lint-python: $(EXT)
	$(BIN)/ruff check $(PY_LINT_PATHS)
	$(BIN)/ruff format --check $(PY_LINT_PATHS)
	$(BIN)/mypy
	$(BIN)/python -m mypy.stubtest stereors._core

stubtest: $(EXT)
	$(BIN)/python -m mypy.stubtest stereors._core

# pdoc -d numpy -o docs/api stereors, failing (after listing them all) on any pdoc warning:
# an annotation it cannot resolve, a docstring it cannot parse.
docs: $(EXT)
	$(BIN)/python docs/make_api.py docs/api

sdist: $(DEPS)
	$(BIN)/maturin sdist --out dist

# The README's gallery: every kind of picture, from the synthetic scenes and the real data.
gallery: $(EXT)
	MPLBACKEND=Agg $(BIN)/python docs/gallery/make_gallery.py

# rustfmt, then clippy with warnings as errors on the pure kernels and on the bindings.
lint-rust: $(DEPS)
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	PYO3_PYTHON=$(abspath $(BIN)/python) cargo clippy --all-targets --features python -- -D warnings

bench: $(EXT)
	$(BIN)/python bench/bench_kernels.py

clean:
	rm -rf $(VENV) target python/stereors/_core*.so $(DEMO_OUT) docs/api dist
