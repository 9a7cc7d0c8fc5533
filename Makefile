# The README's two quick-start commands (study, test) and the checks CI runs.
.PHONY: study test install test-rust test-python lint baremetal bench bench-report

PYTHON ?= python3
OUT ?= out

# A Debian-style Python refuses system-wide pip installs (PEP 668,
# EXTERNALLY-MANAGED): there everything goes into a virtual environment,
# .venv, made on first use. Elsewhere (pyenv, conda, a venv already active)
# the given interpreter is used as it is.
MANAGED ?= $(shell $(PYTHON) -c "import os, sys, sysconfig; print(int(sys.prefix == sys.base_prefix and os.path.exists(os.path.join(sysconfig.get_path('stdlib'), 'EXTERNALLY-MANAGED'))))" 2>/dev/null)
ifeq ($(MANAGED),1)
PY := .venv/bin/python
else
PY := $(PYTHON)
endif

# Install the Python package (Rust core built by maturin) and run the study.
study: install
	$(PY) -m rps3 report --out $(OUT)

install:
ifeq ($(MANAGED),1)
	@test -x $(PY) || $(PYTHON) -m venv .venv || { echo "make: could not create .venv; on Debian: apt-get install python3-venv" >&2; exit 1; }
endif
	$(PY) -m pip install --quiet ".[test,scale]"

# The whole test suite: Rust (unit, integration, doc) and Python.
test: install test-rust test-python

test-rust:
	cargo test --release --workspace --exclude rps3-py

test-python:
	$(PY) -m pytest python/tests -q

lint:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings

# Proves rps3-core is no_std: a dependency that pulls in std fails here.
baremetal:
	cargo build -p rps3-core --no-default-features --target thumbv7em-none-eabihf

bench: install
	cargo bench -p rps3-benches
	-benches/instructions.sh > target/instructions.md
	$(PY) benches/sweep.py > target/sweep.md
	$(PY) benches/report.py

bench-report:
	$(PY) benches/report.py
