"""rps3.sweep: the same metrics as simulate, in order, errors per row,
Ctrl-C, and a real Dask LocalCluster (issue 14, items 1, 2 and 6)."""

import _thread
import os
import signal
import threading
import time

import pytest

import rps3

CASES = [
    dict(trajectory="trajectory2", controller="ccpm"),
    dict(trajectory="trajectory4", controller="ccs", quantization=1e-6, delay=1),
    dict(trajectory="trajectory2", controller="fc_ccpm", dt=0.005, drive="motor"),
    dict(trajectory="trajectory2", controller="hybrid"),
    dict(trajectory="trajectory2", controller="ccpm", noise_std=0.02, seed=1),  # faults at cycle 1
    dict(trajectory="trajectory2", controller="ccpm", noise_std=0.05),  # faults at cycle 0: no metrics
]


def _simulated(kw):
    kw = dict(kw)
    return rps3.simulate(kw.pop("trajectory"), kw.pop("controller"), **kw)


def test_rows_equal_simulate_exactly_and_keep_the_input_order():
    rows = rps3.sweep(CASES, workers=2)
    assert len(rows) == len(CASES)
    for kw, row in zip(CASES, rows):
        run = _simulated(kw)
        assert row.error is None
        assert row.fault == run.fault
        assert row.cycles == run.metric_cycles
        if run.metric_cycles:
            assert row.iae == run.iae()  # bit for bit: same scenario, same accumulator
        else:
            assert row.iae is None


def test_scenario_objects_and_dicts_give_the_same_rows():
    s = rps3.Scenario("trajectory2", "ccpm", quantization=1e-6)
    a, b = rps3.sweep([s, dict(trajectory="trajectory2", controller="ccpm", quantization=1e-6)], workers=1)
    assert a == b


def test_a_failing_scenario_reports_its_error_and_the_rest_finish():
    items = [CASES[0], dict(trajectory="trajectory2", controller="nope"), dict(trajectory="trajectory3", controller="ccpm"),
             dict(trajectory="trajectory2", controller="ccpm", max_step=1e-3), dict(controller="ccpm"), 42,
             dict(trajectory="trajectory2", controller="ccpm", mcap="x.mcap"), CASES[1]]
    rows = rps3.sweep(items)
    assert rows[0].error is None and rows[-1].error is None and rows[-1].iae is not None
    assert "unknown controller" in rows[1].error
    assert "stroke" in rows[2].error  # trajectory 3 starts outside the stroke
    assert "max_step" in rows[3].error
    assert "trajectory" in rows[4].error
    assert "dict" in rows[5].error
    assert "metrics only" in rows[6].error
    assert not os.path.exists("x.mcap")


def test_ctrl_c_stops_a_sweep():
    slow = [dict(trajectory="trajectory2", controller="fc", max_step=1e-6)] * 4  # ~20 s each
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            rps3.sweep(slow, workers=2)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 10


def test_bad_workers_is_an_argument_error():
    with pytest.raises(rps3.ArgumentError, match="workers"):
        rps3.sweep(CASES[:1], workers=0)


# -- Dask ---------------------------------------------------------------------------------------------

def test_dask_rows_equal_local_rows(cluster):
    items = CASES * 3
    seen = []
    rows = rps3.sweep(items, client=cluster, batch_size=4, progress=lambda d, n: seen.append((d, n)))
    assert rows == rps3.sweep(items, workers=2)
    assert seen[-1] == (len(items), len(items))


def test_dask_by_address_and_an_unreachable_scheduler(cluster):
    rows = rps3.sweep(CASES[:2], client=cluster.scheduler.address)
    assert [r.error for r in rows] == [None, None]
    t0 = time.monotonic()
    with pytest.raises(ConnectionError, match="tcp://127.0.0.1:9"):
        rps3.sweep(CASES[:1], client="tcp://127.0.0.1:9")
    assert time.monotonic() - t0 < 30


def test_a_worker_dying_mid_sweep_loses_no_finished_results(cluster):
    items = [dict(trajectory="trajectory2", controller="ccpm", quantization=q * 1e-7) for q in range(60)]
    expected = rps3.sweep(items, workers=2)
    assert all(r.error is None for r in expected)  # quantization 0 is the ideal sensor
    pids = cluster.run(os.getpid)  # worker address -> process id
    killed = []

    def kill_one(done, total):
        if not killed and done >= 10:
            pid = pids[sorted(pids)[0]]
            killed.append(pid)
            os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; Dask reruns its tasks

    rows = rps3.sweep(items, client=cluster, batch_size=5, progress=kill_one)
    assert killed
    assert rows == expected  # the dead worker's batches were rerun; the finished ones kept
