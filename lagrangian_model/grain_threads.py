"""Grains run in parallel on Python threads, each over a contiguous block of grains.

The compiled per-grain loops are compiled with ``nogil=True``, so threads that call them run
at the same time. This replaces a ``parallel=True`` (``numba.prange``) loop, which cost every
scene's program several seconds more to compile (numba's parfor lowering) for no gain: each
grain is independent, has its own random stream and writes only its own rows, so the results
are the same bits whatever the number of threads.
"""
from __future__ import annotations

import concurrent.futures


def blocks(n: int, threads: int) -> list[tuple[int, int]]:
    """``n`` items split into at most ``threads`` contiguous (start, stop) blocks of near-equal size."""
    threads = max(1, min(int(threads), n))
    edges = [n * k // threads for k in range(threads + 1)]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_blocks(call, n: int, threads: int) -> None:
    """``call(start, stop)`` for each block of :func:`blocks`: on this thread when there is one
    block, else one thread per block; the first exception raised is raised here."""
    parts = blocks(n, threads)
    if len(parts) <= 1:
        for start, stop in parts:
            call(start, stop)
        return
    with concurrent.futures.ThreadPoolExecutor(max_workers=len(parts)) as pool:
        for future in [pool.submit(call, start, stop) for start, stop in parts]:
            future.result()
