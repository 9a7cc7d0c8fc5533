"""Many runs, metrics only: :func:`sweep` on all local cores (Rust threads,
GIL released) or on a Dask cluster (batches of runs per task).

A scenario is a dict of :func:`rps3.simulate` keyword arguments or an
:class:`rps3.Scenario`; each row's ``iae`` equals ``simulate(**kw).iae()``
exactly (the same scenario, the same accumulator), without the per-cycle
arrays.

>>> rows = sweep([dict(trajectory="trajectory2", controller="ccpm", quantization=q) for q in (0, 1e-6)])
>>> [r.error for r in rows]
[None, None]
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, Iterator, List, Optional, Sequence, Union

from . import _rps3
from ._limits import limits
from ._rps3 import ArgumentError, Rps3Error
from .simulation import Scenario

__all__ = ["sweep", "SweepResult", "connect", "cluster"]

#: Seconds to wait for a Dask scheduler given by address.
CONNECT_TIMEOUT = 5.0


@dataclass(frozen=True)
class SweepResult:
    """One row of a sweep.

    ``iae``: the dict :meth:`rps3.Run.iae` returns (SI), or None when the
    scenario was refused or no cycle ran before a fault; ``fault``: None or
    the dict :attr:`rps3.Run.fault` holds; ``error``: None or the message of
    the error the scenario raised (as ``str(exception)``); ``cycles``: the
    cycles the metrics cover.
    """

    iae: Optional[Dict[str, float]]
    fault: Optional[Dict[str, Any]]
    error: Optional[str]
    cycles: int = 0


def _scenario(item: Union[Scenario, Dict[str, Any]]) -> Scenario:
    if isinstance(item, Scenario):
        s = item
    elif isinstance(item, dict):
        kw = dict(item)
        try:
            trajectory, controller = kw.pop("trajectory"), kw.pop("controller")
        except KeyError as exc:
            raise ArgumentError(f"a sweep scenario needs {exc.args[0]!r}") from None
        s = Scenario(trajectory, controller, **kw)
    else:
        raise TypeError(f"a sweep scenario is a dict of simulate() arguments or an rps3.Scenario, "
                        f"got {type(item).__name__}")
    if "mcap" in s.options or "metadata" in s.options:
        raise ArgumentError("a sweep records metrics only: mcap/metadata do not apply (use simulate)")
    return s


def _native(s: Scenario) -> tuple:
    return (s.machine, s.trajectory._native, s._settings, s.true_machine)


def _rows(raw: Sequence[Dict[str, Any]]) -> List[SweepResult]:
    out = []
    for r in raw:
        metrics = r["metrics"]
        cycles = int(r["metric_cycles"])
        out.append(SweepResult(dict(metrics) if metrics is not None and cycles > 0 else None,
                               r["fault"], r["error"], cycles))
    return out


def _run_local(prepared: Sequence[Union[Scenario, str]], workers: int) -> List[SweepResult]:
    """Rows for ``prepared`` (a Scenario, or the error message that refused it)."""
    runnable = [s for s in prepared if isinstance(s, Scenario)]
    ran = iter(_rows(_rps3._sweep([_native(s) for s in runnable], workers, limits.max_cycles)) if runnable else [])
    return [next(ran) if isinstance(s, Scenario) else SweepResult(None, None, s, 0) for s in prepared]


def _run_batch(batch: Sequence[Union[Scenario, str]]) -> List[SweepResult]:
    # On a Dask worker: one thread per task (the worker's threads parallelize).
    return _run_local(batch, 1)


@contextlib.contextmanager
def cluster(client: Any) -> Iterator[Any]:
    """The Dask client for ``client`` (None, a Client, or an address) for the
    length of a block; one made here from an address is closed after it.
    Raises ImportError without Dask (``pip install rps3[scale]``), TypeError for a ``client`` that is
    none of these, ConnectionError when no scheduler answers at the address.
    """
    if client is None:
        yield None
        return
    c = connect(client)
    try:
        yield c
    finally:
        if c is not client:
            c.close()


def connect(scheduler: Any, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A ``dask.distributed.Client`` for ``scheduler`` (a Client, or an address
    such as ``"tcp://host:8786"``). An unreachable address raises
    ConnectionError within ``timeout`` s; ImportError without Dask
    (``pip install rps3[scale]``), TypeError for a ``scheduler`` that is
    neither."""
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - the optional extra
        raise ImportError("Dask is an optional dependency: pip install 'rps3[scale]'") from None
    if isinstance(scheduler, Client):
        return scheduler
    if not isinstance(scheduler, str):
        raise TypeError(f"client must be a dask.distributed.Client or a scheduler address, got {type(scheduler).__name__}")
    _probe(scheduler, timeout)
    try:
        return Client(scheduler, timeout=f"{timeout}s")
    except (OSError, TimeoutError) as exc:
        raise ConnectionError(f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s: {exc}") from None


def _probe(address: str, timeout: float) -> None:
    """ConnectionError unless a TCP connection to ``tcp://host:port`` opens
    within ``timeout`` s — before a Client starts retrying in the background."""
    import socket
    from urllib.parse import urlsplit

    u = urlsplit(address if "://" in address else f"tcp://{address}")
    if u.scheme not in ("tcp", "tls") or not u.hostname or u.port is None:
        return  # another transport (inproc, ucx): left to Dask
    try:
        socket.create_connection((u.hostname, u.port), timeout=timeout).close()
    except OSError as exc:
        raise ConnectionError(f"cannot reach the Dask scheduler at {address} within {timeout:g} s: {exc}") from None


def sweep(
    scenarios: Iterable[Union[Scenario, Dict[str, Any]]],
    workers: Optional[int] = None,
    client: Any = None,
    batch_size: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
) -> List[SweepResult]:
    """Run every scenario, return one :class:`SweepResult` per scenario in
    input order.

    Locally (``client=None``) the runs go to ``workers`` Rust threads
    (default: every core) with the GIL released; Ctrl-C stops them and
    raises KeyboardInterrupt. With ``client`` (a ``dask.distributed.Client``
    or a scheduler address) the scenarios go to the cluster in batches of
    ``batch_size`` runs per task (default: about four tasks per worker
    thread, at most 200 runs each); a batch whose worker dies is rerun by
    Dask, finished batches are kept, and a batch that still fails marks its
    rows with the error. A scenario that is refused (bad arguments, a start
    outside the limits, too many cycles) has its message in ``error`` and
    does not stop the others. ``progress(done, total)`` is called as rows
    finish (per batch).

    Raises :class:`rps3.ArgumentError` for ``workers`` or ``batch_size``
    other than a positive int, KeyboardInterrupt on Ctrl-C, and for a
    ``client`` what :func:`connect` raises.
    """
    items = list(scenarios)
    prepared: List[Union[Scenario, str]] = []
    for item in items:
        try:
            prepared.append(_scenario(item))
        except (Rps3Error, TypeError) as exc:
            prepared.append(str(exc))
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ArgumentError(f"workers must be a positive int, got {workers!r}")
    if client is None:
        n = workers or os.cpu_count() or 1
        if progress is None:
            return _run_local(prepared, n)
        rows: List[SweepResult] = []
        step = max(1, min(256, math.ceil(len(prepared) / 20)))
        for k in range(0, len(prepared), step):
            rows.extend(_run_local(prepared[k:k + step], n))
            progress(len(rows), len(prepared))
        return rows
    with cluster(client) as c:
        return _run_dask(prepared, c, batch_size, progress)


def _run_dask(prepared: List[Union[Scenario, str]], client: Any, batch_size: Optional[int],
              progress: Optional[Callable[[int, int], None]]) -> List[SweepResult]:
    from dask.distributed import as_completed

    if not prepared:
        return []
    threads = max(1, sum(client.nthreads().values()))
    size = batch_size or max(1, min(200, math.ceil(len(prepared) / (4 * threads))))
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ArgumentError(f"batch_size must be a positive int, got {batch_size!r}")
    starts = list(range(0, len(prepared), size))
    futures = client.map(_run_batch, [prepared[k:k + size] for k in starts], pure=False)
    where = {f.key: k for f, k in zip(futures, starts)}
    rows: List[Optional[SweepResult]] = [None] * len(prepared)
    done = 0
    try:
        # Results are fetched by as_completed itself, in the client's loop.
        for future, result in as_completed(futures, with_results=True, raise_errors=False):
            k = where[future.key]
            n = min(size, len(prepared) - k)
            if isinstance(result, BaseException):  # the batch failed for good (e.g. killed worker, retries spent)
                batch = [SweepResult(None, None, f"batch failed on the cluster: {type(result).__name__}: {result}", 0)] * n
            else:
                batch = result
            rows[k:k + n] = batch
            done += n
            if progress is not None:
                progress(done, len(prepared))
    except BaseException:
        client.cancel(futures)
        raise
    return [r if r is not None else SweepResult(None, None, "not run", 0) for r in rows]
