"""Timing for the benchmarks: the best of repeated runs, JAX's asynchronous dispatch
waited for."""

import time

import jax
import numpy as np


def best_of(fn, repeat: int = 3):
    """(the shortest of ``repeat`` runs of ``fn()`` [s], its last result)."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t0)
    return best, out
