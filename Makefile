# The README's two quick-start commands (study, test) and the checks CI runs.
.PHONY: study test install test-rust test-python lint baremetal firmware bench bench-report linuxcnc \
	wheel wheel-aarch64 wheel-env sdist-check pydoc c-host publish-check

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

install: venv
	$(PY) -m pip install --quiet ".[test,scale]"

venv:
ifeq ($(MANAGED),1)
	@test -x $(PY) || $(PYTHON) -m venv .venv || { echo "make: could not create .venv; on Debian: apt-get install python3-venv" >&2; exit 1; }
endif

# The wheel users install: abi3 (CPython ≥ 3.11), manylinux2014 through zig's
# linker (maturin --zig: glibc 2.17 symbols, no docker image needed), built
# with the wheel profile (LTO, stripped).
WHEELS := target/wheels
WHEEL_VENV := target/wheel-venv
wheel: venv
	$(PY) -m pip install --quiet "maturin>=1.7,<2" "ziglang>=0.13"
	rm -rf $(WHEELS)
	$(PY) -m maturin build --quiet --profile wheel --zig --compatibility manylinux2014 --out $(WHEELS)
	@ls -l $(WHEELS)

# The same wheel for 64-bit Arm Linux, cross-compiled by zig, then checked
# for its architecture and glibc symbols (test_release.py; no Arm machine runs
# it here). Not part of make test or CI, whose time it would add to.
WHEELS_AARCH64 := target/wheels-aarch64
wheel-aarch64: wheel-env
	$(PY) -m pip install --quiet "maturin>=1.7,<2" "ziglang>=0.13"
	rustup target list --installed | grep -q aarch64-unknown-linux-gnu || rustup target add aarch64-unknown-linux-gnu
	rm -rf $(WHEELS_AARCH64)
	$(PY) -m maturin build --quiet --profile wheel --zig --compatibility manylinux2014 \
		--target aarch64-unknown-linux-gnu --out $(WHEELS_AARCH64)
	@ls -l $(WHEELS_AARCH64)
	$(WHEEL_VENV)/bin/python -m pytest -q python/tests/test_release.py -k "arm_wheel or elf_reader"

# A fresh virtual environment with the wheel installed (what a user gets from pip).
wheel-env: wheel
	rm -rf $(WHEEL_VENV)
	$(PYTHON) -m venv $(WHEEL_VENV)
	$(WHEEL_VENV)/bin/python -m pip install --quiet "$$(ls $(WHEELS)/rps3-*.whl)[test,scale]"

# The source distribution builds and installs in a fresh environment too
# (with Rust: it compiles the core), and runs.
SDIST_VENV := target/sdist-venv
sdist-check: venv
	$(PY) -m pip install --quiet "maturin>=1.7,<2"
	rm -rf target/sdist $(SDIST_VENV)
	$(PY) -m maturin sdist --out target/sdist
	$(PYTHON) -m venv $(SDIST_VENV)
	$(SDIST_VENV)/bin/python -m pip install --quiet "$$(ls target/sdist/rps3-*.tar.gz)"
	cd target && $(abspath $(SDIST_VENV))/bin/python -c "import rps3; r = rps3.simulate('trajectory2', 'ccpm'); assert r.iae()['path_distance_ab'] > 0; print('sdist', rps3.__version__, 'ok')"

# The Python API reference from the docstrings and stubs (pdoc), any warning an
# error; in the wheel's venv (make test's, or a new one).
pydoc:
	@test -x $(WHEEL_VENV)/bin/python || $(MAKE) wheel-env
	$(WHEEL_VENV)/bin/python -m pip install --quiet "pdoc>=14"
	rm -rf target/pydoc
	cd target && $(abspath $(WHEEL_VENV))/bin/python -W error -m pdoc rps3 -o pydoc
	@echo "API reference: target/pydoc/rps3.html"

# The C ABI's static library (the C host test and the LinuxCNC modules link it).
c-host:
	cargo build -p rps3-ffi --release --features c-host --config 'profile.release.panic="abort"' --target-dir target/c-host

# The whole test suite: Rust (unit, integration, doc) and Python — the
# Python suite against the installed wheel, with no Rust toolchain on PATH.
test: wheel-env c-host test-rust test-python

test-rust:
	cargo test --release --workspace --exclude rps3-py

# -rs: every skipped test says why (the LinuxCNC tests skip, loudly, without LinuxCNC).
# The Arm wheel's check runs in make wheel-aarch64, which builds that wheel.
test-python:
	env PATH="$(abspath $(WHEEL_VENV))/bin:/usr/local/bin:/usr/bin:/bin" $(WHEEL_VENV)/bin/python -m pytest python/tests -q -rs \
		--deselect python/tests/test_release.py::test_the_arm_wheel_is_aarch64_code_needing_at_most_glibc_2_17

# Every crate meant for crates.io packages and builds from its package alone.
publish-check:
	cargo publish --workspace --dry-run --allow-dirty --quiet

lint:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -q -p rps3-core -p rps3-sim -p rps3-ffi
	cargo fmt --manifest-path firmware/Cargo.toml --check
	cargo clippy --manifest-path firmware/Cargo.toml --target-dir target/firmware-host -- -D warnings
	if rustup target list --installed 2>/dev/null | grep -q thumbv7em-none-eabihf; then \
	  cargo clippy --manifest-path firmware/Cargo.toml --target-dir target/firmware-cortex-m4f --target thumbv7em-none-eabihf -- -D warnings; fi

# Proves rps3-core (the firmware path) and rps3-sim's plants and simulator
# are no_std: a dependency that pulls in std fails here.
baremetal:
	cargo build -p rps3-core -p rps3-sim --no-default-features --target thumbv7em-none-eabihf

# rps3-core on QEMU's Cortex-M4F (mps2-an386) and Cortex-M7 (mps2-an500):
# results checked bit for bit against the host, instructions per call,
# stack and .text written to target/firmware/budgets.md (needs:
# apt-get install qemu-system-arm; rustup target add thumbv7em-none-eabihf).
firmware:
	$(PYTHON) firmware/run.py

# The Python-side timings (benches/sweep.py) run on the wheel users install
# (the wheel profile), in its venv.
bench: install wheel-env
	-$(PYTHON) firmware/run.py
	cargo bench -p rps3-benches
	-benches/instructions.sh > target/instructions.md
	-benches/profile.sh > target/profile.md
	-benches/metric_profile.sh > target/metric_profile.md
	$(WHEEL_VENV)/bin/python benches/sweep.py > target/sweep.md
	-$(PY) benches/linuxcnc.py > target/linuxcnc.md
	$(PY) benches/report.py

bench-report:
	$(PY) benches/report.py

# LinuxCNC modules (rps3kins, rps3ccpm, rps3leg): the no_std static library
# for a C host, then LinuxCNC's Makefile.modinc builds and installs them (root;
# needs: apt-get install --no-install-recommends linuxcnc-uspace-dev).
linuxcnc: c-host
	$(MAKE) -C crates/rps3-ffi/linuxcnc install
