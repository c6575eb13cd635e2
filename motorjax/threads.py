"""Independent parts of one job side by side in threads, one per core.

XLA runs a compiled computation, and compiles one, without holding Python's global
lock, so two fits that share nothing but their inputs keep two cores busy in one
process: the diagnosis' refits from their two starts, its profiles. Threads share one
process's XLA thread pools, where two processes sized to every core each contend
(:mod:`motorjax.scale_out`). A job pinned to one core (``taskset -c 0``) runs its parts
one after another, as a benchmark's shard does.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor


THREADS_ENV = "MOTORJAX_THREADS"
"""Threads at most, where a pool of processes already gives each process a core (the
test suite's pytest-xdist workers, Dask's workers): more would oversubscribe the cores."""


def cores() -> int:
    """The threads a job's parts may use: ``$MOTORJAX_THREADS`` where it is set, else
    the CPU cores this process may run on (its affinity mask)."""
    limit = os.environ.get(THREADS_ENV)
    if limit is not None:
        if not limit.isdigit() or int(limit) < 1:
            raise ValueError(f"${THREADS_ENV}={limit!r}: expected a whole number ≥ 1")
        return int(limit)
    return len(os.sched_getaffinity(0))


def side_by_side(fn, items, workers: int | None = None) -> list:
    """``[fn(x) for x in items]``, up to ``workers`` (default :func:`cores`) at a time
    in threads; the first exception raised is raised here."""
    items = list(items)
    n = min(len(items), workers or cores())
    if n <= 1:
        return [fn(x) for x in items]
    with ThreadPoolExecutor(n) as pool:
        return list(pool.map(fn, items))


def together(*parts) -> list:
    """``[part() for part in parts]`` of argument-free callables, side by side."""
    return side_by_side(lambda part: part(), parts)
