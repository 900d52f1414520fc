# Two commands set everything up on a fresh machine (Python 3 + a Rust toolchain + registries):
#   make demo   - venv, dependencies, release build of the extension, `tubdrum demo`
#   make test   - the same set-up, then cargo tests, the no_std checks, and pytest
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.deps-stamp
BUILD_STAMP := $(VENV)/.build-stamp
RUST_SOURCES := $(shell find rust -name '*.rs' -o -name Cargo.toml | grep -v /target/) Cargo.toml pyproject.toml
PY_SOURCES := $(shell find python -name '*.py' -o -name '*.toml' -o -name '*.pyi')

.PHONY: demo test build rust-test nostd pytest bench fuzz clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "maturin>=1.5,<2" "numpy>=1.24" "matplotlib>=3.7" "tqdm>=4.60" \
		"pytest>=7" "sympy>=1.12" "hypothesis>=6.80" "scipy>=1.10"
	touch $(STAMP)

$(BUILD_STAMP): $(STAMP) $(RUST_SOURCES) $(PY_SOURCES)
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin develop --release --quiet
	touch $(BUILD_STAMP)

build: $(BUILD_STAMP)

demo: build
	$(VENV)/bin/tubdrum demo

# The default members (core + host); the binding crate is exercised through pytest.
rust-test:
	cargo test --quiet

nostd:
	cargo build -p tubdrum-core --no-default-features --quiet
	cargo build --manifest-path rust/firmware-example/Cargo.toml --release --quiet
	@for t in $$(rustup target list --installed 2>/dev/null); do \
	  case $$t in thumb*|riscv32*) echo "building firmware example for $$t"; \
	    cargo build --manifest-path rust/firmware-example/Cargo.toml --release --target $$t --quiet || exit 1;; esac; \
	done

pytest: build
	$(PY) -m pytest -q tests

test: build rust-test nostd pytest

clean:
	rm -rf $(VENV) target rust/firmware-example/target tubdrum-demo
