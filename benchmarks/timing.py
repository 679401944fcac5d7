"""Timing helpers shared by the benchmark scripts (run as `python benchmarks/<script>.py`, so this imports as `timing`)."""

import time


def best_of(fn, repeat: int):
    """The fastest of `repeat` calls of fn, in seconds, and fn's last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def rate(fn, seconds: float = 0.5) -> float:
    """Calls of fn per second, over about `seconds`."""
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - t0)
