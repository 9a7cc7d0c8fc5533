# The README's two quick-start commands (study, test) and the checks CI runs.
.PHONY: study test install test-rust test-python lint baremetal bench bench-report

PYTHON ?= python3
OUT ?= out

# Install the Python package (Rust core built by maturin) and run the study.
study: install
	rps3 report --out $(OUT)

install:
	$(PYTHON) -m pip install --quiet ".[test]"

# The whole test suite: Rust (unit, integration, doc) and Python.
test: install test-rust test-python

test-rust:
	cargo test --release --workspace --exclude rps3-py

test-python:
	$(PYTHON) -m pytest python/tests -q

lint:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings

# Proves rps3-core is no_std: a dependency that pulls in std fails here.
baremetal:
	cargo build -p rps3-core --no-default-features --target thumbv7em-none-eabihf

bench: install
	cargo bench -p rps3-benches
	-benches/instructions.sh > target/instructions.md
	$(PYTHON) benches/report.py

bench-report:
	$(PYTHON) benches/report.py
