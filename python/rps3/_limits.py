"""Resource limits: how much one call may compute and hold, checked before
any work starts.

``rps3.limits`` is the one instance; raise a limit by assigning to it::

    >>> import rps3
    >>> rps3.limits.max_cycles
    2000000
    >>> rps3.limits.max_cycles = 5_000_000   # doctest: +SKIP

Each call also refuses work whose arrays would not fit in the memory
available right now (``MemAvailable`` on Linux), whatever the limit says.
A refused call raises :class:`rps3.ResourceLimitError` naming the limit.
"""

from __future__ import annotations

import os
import time
from typing import Optional, Tuple

from ._rps3 import ResourceLimitError

__all__ = ["Limits", "limits", "available_memory"]

#: Memory one simulated cycle takes while a run is converted to arrays (the
#: core's record plus the numpy arrays of :class:`rps3.Run`), bytes.
BYTES_PER_CYCLE = 1100
#: Memory of one trajectory sample (t, q, qd, qdd, and the planner's line), bytes.
BYTES_PER_SAMPLE = 96
#: Memory of one workspace grid point (the core's cell and two outputs), bytes.
BYTES_PER_GRID_POINT = 48


class Limits:
    """The limits (module-level defaults; assign to change them).

    ``max_cycles``
        records of one :func:`rps3.simulate` run (trajectory duration / dt,
        plus the safe stop after a fault): 2 000 000 (~2.2 GB at most).
    ``max_samples``
        samples one call produces or scans: :meth:`Trajectory.times`,
        :meth:`Trajectory.sample`, :meth:`Trajectory.check` (duration / dt),
        a G-code plan (duration / sample period), batched kinematics and
        dynamics rows: 10 000 000.
    ``max_grid_points``
        points of one :meth:`Machine.workspace` grid: 4 000 000.
    """

    __slots__ = ("max_cycles", "max_samples", "max_grid_points")

    def __init__(self) -> None:
        self.max_cycles = 2_000_000
        self.max_samples = 10_000_000
        self.max_grid_points = 4_000_000

    def __setattr__(self, name: str, value: object) -> None:
        if name not in self.__slots__:
            raise AttributeError(f"rps3.limits has no limit {name!r}; limits: {', '.join(self.__slots__)}")
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise TypeError(f"rps3.limits.{name} must be a positive int, got {value!r}")
        object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        return "Limits(" + ", ".join(f"{k}={getattr(self, k)}" for k in self.__slots__) + ")"

    def check(self, name: str, count: float, bytes_each: int, what: str) -> int:
        """``count`` as an int, or :class:`ResourceLimitError` if it exceeds
        the limit ``name`` or the memory available for ``bytes_each`` per unit."""
        limit = getattr(self, name)
        if not count <= limit:  # also catches inf and NaN
            raise ResourceLimitError(
                f"{what}: {_count(count)} exceeds rps3.limits.{name} = {limit} (raise it to allow more)")
        n = int(count)
        avail = available_memory()
        if avail is not None and n * bytes_each > avail:
            raise ResourceLimitError(
                f"{what}: {n} would need about {n * bytes_each / 2**30:.1f} GiB, more than the "
                f"{avail / 2**30:.1f} GiB of memory available")
        return n


def _count(x: float) -> str:
    return f"{x:.3g}" if x == x and abs(x) != float("inf") else str(x)


#: How long a reading of the available memory stands, s: a loop of short
#: runs reads ``/proc/meminfo`` once, not before every run.
MEMORY_READING_LIFETIME = 0.5
_reading: Tuple[float, Optional[int]] = (-float("inf"), None)


def available_memory() -> Optional[int]:
    """Bytes of memory available now (Linux ``MemAvailable``, read at most
    every :data:`MEMORY_READING_LIFETIME` s), or None if unknown."""
    global _reading
    now = time.monotonic()
    if now - _reading[0] < MEMORY_READING_LIFETIME:
        return _reading[1]
    _reading = (now, _read_available_memory())
    return _reading[1]


def _read_available_memory() -> Optional[int]:
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


#: The limits every call checks.
limits = Limits()
