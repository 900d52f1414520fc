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

.PHONY: demo test build rust-test nostd lint rustdoc wheel-check package-check pytest docs docs-check bench fuzz fuzz-libfuzzer clean

# `make` builds the extension and runs the Rust tests in one profile (release without cross-crate
# LTO), so the dependencies are compiled once, not once per profile: this halves `make test`'s
# build time. Wheels built by `pip install .` keep the release profile's thin LTO.
export CARGO_PROFILE_RELEASE_LTO := false

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "maturin>=1.5,<2" "numpy>=1.24" "matplotlib>=3.7" "tqdm>=4.60" \
		"pytest>=7" "sympy>=1.12" "hypothesis>=6.80" "scipy>=1.10" "dask[distributed]>=2024.1" "mujoco>=3.1" \
		"mkdocs>=1.5" "mkdocs-material>=9" "mkdocstrings[python]>=0.24"
	touch $(STAMP)

$(BUILD_STAMP): $(STAMP) $(RUST_SOURCES) $(PY_SOURCES)
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin develop --release --quiet
	touch $(BUILD_STAMP)

build: $(BUILD_STAMP)

demo: build
	$(VENV)/bin/tubdrum demo

# The default members (core + host), in the profile the extension was built in; the binding crate
# is exercised through pytest.
rust-test:
	cargo test --release --quiet

nostd:
	cargo build -p tubdrum-core --no-default-features --quiet
	env -u CARGO_PROFILE_RELEASE_LTO cargo build --manifest-path rust/firmware-example/Cargo.toml --release --quiet
	@for t in $$(rustup target list --installed 2>/dev/null); do \
	  case $$t in thumb*|riscv32*) echo "building firmware example for $$t"; \
	    env -u CARGO_PROFILE_RELEASE_LTO cargo build --manifest-path rust/firmware-example/Cargo.toml --release --target $$t --quiet || exit 1;; esac; \
	done

# The tests, then the `>>>` examples in the package's docstrings (run, and compared with their shown output).
# The crates' API documentation (rustdoc) with every warning an error: a broken intra-doc link or an
# undocumented public item fails. The doc examples themselves run in `cargo test` (rust-test).
# Open target/doc/tubdrum_core/index.html and target/doc/tubdrum/index.html.
rustdoc:
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -p tubdrum-core -p tubdrum --quiet

# The wheel a user would install: `maturin build --release` (the exported profile reuses the
# extension's build), a clean venv, `pip install` of the wheel with cargo and rustc off the PATH (so
# nothing can be compiled from source), then `tubdrum demo` and an import check run from outside the
# repository against the installed package.
WHEEL_DIR := target/wheels
WHEEL_VENV := $(abspath $(VENV))/wheel-check
wheel-check: $(STAMP)
	rm -rf $(WHEEL_DIR)/tubdrum-*.whl $(WHEEL_VENV) $(WHEEL_VENV)-run
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin build --release --quiet --out $(WHEEL_DIR)
	$(PYTHON) -m venv $(WHEEL_VENV)
	set -e; NOCARGO=$$(echo "$$PATH" | tr ':' '\n' | grep -v -E '\.cargo|rustup' | paste -sd: -); \
	  if env PATH="$$NOCARGO" sh -c 'command -v cargo || command -v rustc'; then echo "cargo/rustc still on PATH"; exit 1; fi; \
	  env PATH="$$NOCARGO" $(WHEEL_VENV)/bin/python -m pip install --quiet --upgrade pip; \
	  env PATH="$$NOCARGO" $(WHEEL_VENV)/bin/python -m pip install --quiet --only-binary :all: $(WHEEL_DIR)/tubdrum-*.whl; \
	  mkdir -p $(WHEEL_VENV)-run; cd $(WHEEL_VENV)-run; \
	  env PATH="$$NOCARGO" $(WHEEL_VENV)/bin/tubdrum demo > demo.log; tail -n 2 demo.log; \
	  env PATH="$$NOCARGO" $(WHEEL_VENV)/bin/python -c "import tubdrum, tubdrum.firmware as fw; \
	    assert 'site-packages' in tubdrum.__file__, tubdrum.__file__; \
	    m = tubdrum.shipped_machine('hanging'); e = fw.Estimator(m, dtype='f32'); \
	    print('wheel OK:', tubdrum.__version__, tubdrum.__file__, round(float(m.undamped_modes().frequencies_hz[0]), 3), 'Hz,', e.dtype)"

# Both crates as crates.io would get them: `cargo package` builds each from its packaged sources (the
# host crate against the packaged core). ~3 min the first time (a dev-profile build of the
# dependencies), seconds after that; not part of `make test` for that first cost.
package-check:
	cargo package -p tubdrum-core -p tubdrum --allow-dirty --quiet
	@ls -l target/package/*.crate

pytest: build
	$(PY) -m pytest -q tests
	$(PY) -m pytest -q -p no:cacheprovider --doctest-modules python/tubdrum

# The lints the crates deny (unwrap/expect/panic/indexing in the core and the bindings) hold only where
# clippy runs: here, as part of `make test`.
lint:
	cargo clippy -p tubdrum-core -p tubdrum -p tubdrum-py -p tubdrum-fuzz --lib --quiet
	cargo clippy -p tubdrum-core --lib --no-default-features --quiet

# The documentation site (mkdocs-material + mkdocstrings, config mkdocs.yml, pages in docs/) into site/:
# the scenario and CLI references are generated from the parser's key tables and the argparse
# definitions, the examples gallery is run (its figures land in docs/img/, committed), then a strict
# build (a warning is an error). Open site/index.html.
MKDOCS := NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs
DOCS_REQUIREMENTS := "mkdocs>=1.5" "mkdocs-material>=9" "mkdocstrings[python]>=0.24"
DOCS_STAMP := $(VENV)/.docs-stamp
# A venv made before the docs requirements joined $(STAMP)'s list gets them here (no rebuild of the extension).
$(DOCS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet $(DOCS_REQUIREMENTS)
	touch $(DOCS_STAMP)

docs: build $(DOCS_STAMP)
	$(PY) docs/gen_schema.py
	MPLBACKEND=Agg $(PY) docs/gen_examples.py
	$(MKDOCS) build --strict --quiet
	@echo "site/index.html"

# What `make test` checks of the docs: the generated references are rebuilt and the site builds
# strictly (into a scratch directory), without running the examples gallery.
docs-check: build $(DOCS_STAMP)
	$(PY) docs/gen_schema.py
	rm -rf $(VENV)/docs-site
	$(MKDOCS) build --strict --quiet --site-dir $(abspath $(VENV))/docs-site

test: build rust-test nostd lint rustdoc wheel-check pytest docs-check

# Benchmarks: own environment for the optional comparison tools (never needed by `make test`),
# brief criterion runs, then benches/compare.py regenerates BENCHMARKS.md. A few minutes on 2 cores.
BENCH_VENV := .venv-bench
BENCH_PY := $(BENCH_VENV)/bin/python
BENCH_STAMP := $(BENCH_VENV)/.deps-stamp
BENCH_LOG := benches/out/criterion.log
# 10 samples (criterion's minimum): the slow benches (a 1000x1000 sweep, 100 ms) then take ~1 s each
# instead of 100 samples' worth; fast ones still fill the 1 s measurement with many iterations.
CRITERION_FLAGS := --warm-up-time 0.3 --measurement-time 1 --sample-size 10 --noplot
# [profile.bench] inherits release and gets CARGO_PROFILE_RELEASE_LTO=false (same profile hash), so no
# rebuild comes from the profile; what differs is feature unification. Resolving the benches together with
# the binding crate (none of its targets is built) gives num-complex numpy's "default" feature, as in
# `make build`, so num-complex, nalgebra and their dependents are shared with the extension's build;
# criterion's own dependencies (serde derive, either, ...) still give faer, gemm, tubdrum-core and tubdrum
# a bench copy: 17 crates once (~1 min on 2 cores) instead of 50 (~3 min), cached after that.
BENCH_CARGO := cargo bench -p tubdrum-benches -p tubdrum-py --features pyo3/extension-module

$(BENCH_STAMP):
	$(PYTHON) -m venv $(BENCH_VENV)
	$(BENCH_PY) -m pip install --quiet --upgrade pip
	$(BENCH_PY) -m pip install --quiet "numpy>=1.24" "scipy>=1.10" numba mujoco "plotly<6" ross-rotordynamics "matplotlib>=3.7"
	$(BENCH_PY) -m pip install --quiet exudyn || echo "exudyn did not install: BENCHMARKS.md will say so"
	echo "$(abspath python)" > $$($(BENCH_PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/tubdrum-src.pth
	touch $(BENCH_STAMP)

bench: build $(BENCH_STAMP)
	mkdir -p benches/out
	uptime | tee $(BENCH_LOG)
	for b in core modal harmonic transient audit; do \
	  $(BENCH_CARGO) --bench $$b -- $(CRITERION_FLAGS) 2>&1 | tee -a $(BENCH_LOG) | grep -E 'time:' ; \
	done
	$(BENCH_PY) -W ignore benches/multibody/estimator_check.py --markdown benches/out/estimator_check.md | tee benches/out/estimator_check.log
	set -o pipefail; $(BENCH_PY) -W ignore benches/compare.py --markdown BENCHMARKS.md --criterion-log $(BENCH_LOG) 2>&1 \
	  | grep -v -i -E 'refprop|coolprop|librefprop|ALTERNATIVE_REFPROP|Neither found|add location|In case you|to find instructions|_warnings.warn|^$$' \
	  | tee benches/out/compare.log

# Longer fuzz campaigns (the bounded smoke runs in `make test`): the fuzz targets of rust/tubdrum-fuzz
# on seeded random bytes, proptest on scenario text and random machines, hypothesis on dicts/TOML/bytes.
# FUZZ_CASES per Rust target/property, FUZZ_SCALE × the Python counts.
FUZZ_CASES ?= 200000
FUZZ_SCALE ?= 100
fuzz: build
	TUBDRUM_FUZZ_CASES=$(FUZZ_CASES) cargo test --release --quiet -p tubdrum-fuzz --test smoke
	TUBDRUM_FUZZ_CASES=$(FUZZ_CASES) cargo test --release --quiet -p tubdrum --test fuzz_scenario
	TUBDRUM_FUZZ_CASES=$$(( $(FUZZ_CASES) / 10 )) cargo test --release --quiet -p tubdrum-core --test assembly
	TUBDRUM_FUZZ_CASES=$(FUZZ_CASES) cargo test --release --quiet -p tubdrum-core --test firmware_errors
	TUBDRUM_FUZZ_SCALE=$(FUZZ_SCALE) $(PY) -m pytest -q tests/test_fuzz_scenarios.py

# Coverage-guided campaigns with libFuzzer through cargo-fuzz (installed from crates.io into
# target/cargo-fuzz on first use). cargo-fuzz needs nightly flags; RUSTC_BOOTSTRAP=1 lets the stable
# toolchain accept them, and `-s none` builds without a sanitizer (safe Rust: the targets look for
# panics, broken promises and hangs). FUZZ_SECONDS per target; crashes land in
# rust/tubdrum-fuzz/fuzz/artifacts/<target>/ (replay: cargo run -p tubdrum-fuzz --example replay).
FUZZ_SECONDS ?= 120
FUZZ_TOOLS := $(abspath target/cargo-fuzz)
FUZZ_TARGETS := model harmonic modal stepper scenario_text scenario_splice
fuzz-libfuzzer:
	test -x $(FUZZ_TOOLS)/bin/cargo-fuzz || cargo install cargo-fuzz --locked --quiet --root $(FUZZ_TOOLS)
	cd rust/tubdrum-fuzz && for t in $(FUZZ_TARGETS); do \
	  mkdir -p fuzz/corpus/$$t; \
	  env -u CARGO_PROFILE_RELEASE_LTO RUSTC_BOOTSTRAP=1 $(FUZZ_TOOLS)/bin/cargo-fuzz run -s none -O $$t fuzz/corpus/$$t corpus/$$t \
	    -- -max_total_time=$(FUZZ_SECONDS) -max_len=2048 -print_final_stats=1 > fuzz/$$t.log 2>&1 \
	    || { tail -30 fuzz/$$t.log; echo "fuzz target $$t failed: see rust/tubdrum-fuzz/fuzz/$$t.log"; exit 1; }; \
	  echo "$$t: $$(grep -h stat::number_of_executed_units fuzz/$$t.log) (no crash)"; \
	done

clean:
	rm -rf $(VENV) target rust/firmware-example/target tubdrum-demo
