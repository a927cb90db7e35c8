"""Timing helper shared by the benchmark scripts (best of several runs, one process)."""
import math
import time


def best_of(fn, repeat=3, budget=1.0, max_repeat=10):
    """(best wall time in s, last result) of at least ``repeat`` calls of ``fn()``.

    Cheap calls are repeated up to ``max_repeat`` times while the total stays
    below ``budget`` seconds: the machine's cores are shared, and the best of
    more samples is less noisy.
    """
    best, out, spent, n = math.inf, None, 0.0, 0
    while n < repeat or (spent < budget and n < max_repeat):
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best, spent, n = min(best, dt), spent + dt, n + 1
    return best, out
