# Fresh machine to running demo or full test suite in one command each:
#   make demo   - virtual environment, dependencies, release build of the extension, `stereors demo`
#   make test   - the same set-up, then `cargo test` and `pytest`
# Each step is a file target, so a second run only redoes what changed.

PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
DEPS    := $(VENV)/.deps-installed
EXT     := $(VENV)/.extension-built
RUST_SRC := $(shell find rust -name '*.rs') Cargo.toml Cargo.lock pyproject.toml
PY_SRC  := $(shell find python -name '*.py' -o -name '*.pyi')
DEMO_OUT ?= stereors-demo

.PHONY: demo test cargo-test pytest bench setup clean lint-rust

demo: $(EXT)
	$(BIN)/stereors demo -o $(DEMO_OUT)

test: cargo-test pytest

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

pytest: $(EXT)
	$(BIN)/python -m pytest -q

# rustfmt, then clippy with warnings as errors on the pure kernels and on the bindings.
lint-rust: $(DEPS)
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	PYO3_PYTHON=$(abspath $(BIN)/python) cargo clippy --all-targets --features python -- -D warnings

bench: $(EXT)
	$(BIN)/python bench/bench_kernels.py

clean:
	rm -rf $(VENV) target python/stereors/_core*.so $(DEMO_OUT)
