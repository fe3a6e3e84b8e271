"""Timing renderers side by side on a shared machine (used by the benchmarks)."""
from __future__ import annotations

import platform
import time
from typing import Callable, Sequence


def cpu_name() -> str:
    """The processor's model name, as the benchmarks' tables report their machine."""
    try:
        with open("/proc/cpuinfo") as f:
            return next((l.split(":", 1)[1].strip() for l in f if l.startswith("model name")), "?")
    except OSError:
        return platform.processor() or "?"


def fastest_alternating(fns: Sequence[Callable[[], object]], reps: int) -> tuple[list[float], list]:
    """Run each function `reps` times, taking turns so that drifts in the machine's load hit
    all of them, and keep each one's fastest time (contention only ever adds time) and its last
    result."""
    best = [float("inf")] * len(fns)
    last: list = [None] * len(fns)
    for _ in range(reps):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            last[i] = fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best, last
