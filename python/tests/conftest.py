import numpy as np
import pytest

import rps3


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
