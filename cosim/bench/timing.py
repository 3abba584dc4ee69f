"""Timing helpers of ``cosim bench``: per-call times, medians over passes."""

from __future__ import annotations

import time

import numpy as np

__all__ = ["stats", "time_calls"]


def stats(samples_s: np.ndarray) -> dict:
    """``{"p50_us", "p99_us", "max_us", "n"}`` of per-step times given in seconds."""
    a = np.asarray(samples_s, dtype=float) * 1e6
    return {
        "p50_us": float(np.median(a)),
        "p99_us": float(np.percentile(a, 99)),
        "max_us": float(a.max()),
        "n": int(a.size),
    }


def time_calls(fn, calls, repeat: int, per_call: list | None = None) -> tuple[dict, list]:
    """Per-call times; the figures are the medians over ``repeat`` passes of p50, p99 and max.

    ``per_call``: if given, receives each call's median time over the passes (for the tail breakdown).
    """
    import gc

    passes, results, all_times = [], [], []
    gc.collect()
    gc.disable()  # as in the closed loop (cosim.master): no collection lands in a timed call
    try:
        return _passes(fn, calls, repeat, per_call, passes, results, all_times)
    finally:
        gc.enable()


def _passes(fn, calls, repeat, per_call, passes, results, all_times):
    for r in range(repeat):
        times = np.empty(len(calls))
        out = []
        for i, args in enumerate(calls):
            t0 = time.perf_counter()
            res = fn(*args)
            times[i] = time.perf_counter() - t0
            if r == 0:
                out.append(res)
        passes.append(stats(times))
        all_times.append(times)
        if r == 0:
            results = out
    merged = {k: float(np.median([p[k] for p in passes])) for k in ("p50_us", "p99_us", "max_us")}
    merged["n"] = len(calls)
    if per_call is not None:
        per_call.extend(np.median(np.array(all_times), axis=0))
    return merged, results
