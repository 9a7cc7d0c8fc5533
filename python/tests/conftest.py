import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rps3

ROOT = Path(__file__).resolve().parents[2]
FFI = ROOT / "crates" / "rps3-ffi"
LIB = ROOT / "target" / "c-host" / "release" / "librps3_ffi.a"


@pytest.fixture(scope="session")
def c_host(tmp_path_factory):
    """A C host program of the ABI (crates/rps3-ffi/tests/abi_check.c), built
    against the header and the c-host static library: a function of the
    lines it is fed to its answer rows (after its ABI check)."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found: the C ABI test needs it")
    if shutil.which("cargo") is not None:
        # The same build `make c-host` runs (cargo is incremental: quick when built).
        subprocess.run(["cargo", "build", "-p", "rps3-ffi", "--release", "--features", "c-host",
                        "--config", 'profile.release.panic="abort"', "--target-dir", str(ROOT / "target" / "c-host")],
                       cwd=ROOT, check=True, capture_output=True)
    elif not LIB.exists():
        pytest.skip(f"{LIB} not built and no cargo to build it: run make c-host")
    exe = tmp_path_factory.mktemp("abi") / "abi_check"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Werror", f"-I{FFI / 'include'}",
                    str(FFI / "tests" / "abi_check.c"), str(LIB), "-lm", "-o", str(exe)], check=True)

    def ask(lines):
        out = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True,
                             check=True)
        rows = out.stdout.splitlines()
        assert rows[0] == "abi-ok"
        return rows[1:]

    return ask


@pytest.fixture(autouse=True)
def interruptible():
    """Ctrl-C raises KeyboardInterrupt in every test, as in an interactive
    session, even when the suite was started with SIGINT ignored (a
    background job, nohup), where Python would otherwise never raise it."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session")
def machine() -> rps3.Machine:
    return rps3.Machine.thesis()


@pytest.fixture(scope="session")
def feasible_poses(machine):
    """Random poses that pass the checked inverse kinematics."""
    rng = np.random.default_rng(0)
    q = np.column_stack([
        rng.uniform(0.246, 0.310, 4000),
        rng.uniform(-0.38, 0.38, 4000),
        rng.uniform(-0.38, 0.38, 4000),
    ])
    ok = []
    for row in q:
        try:
            machine.inverse_kinematics(row)
            ok.append(row)
        except rps3.LimitError:
            pass
    return np.array(ok[:500])


@pytest.fixture(scope="session")
def cluster():
    """A real Dask LocalCluster (two single-threaded worker processes) and its client."""
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()
