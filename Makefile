# The two quick-start commands of the README, plus the checks CI runs.
.PHONY: study test lint baremetal

# Reproduce what exists of the thesis study (grows with the Python package).
study:
	cargo run --release -p rps3-core --example study

# Whole test suite.
test:
	cargo test --workspace

lint:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings

# Proves rps3-core is no_std: a dependency that pulls in std fails here.
baremetal:
	cargo build -p rps3-core --no-default-features --target thumbv7em-none-eabihf
