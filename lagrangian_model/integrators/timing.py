"""Compiled loop that evaluates a right-hand side many times, to measure its cost."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(error_model="numpy")
def evaluate_split_many(split, p, states, repeats):
    """Evaluate ``split`` on every row of ``states`` ``repeats`` times; returns a checksum.

    Each repeat shifts the streamwise velocity by a tiny amount, so the compiler cannot
    hoist the evaluations out of the repeat loop.
    """
    acc = 0.0
    s = np.empty(states.shape[1])
    for r in range(repeats):
        for i in range(states.shape[0]):
            s[:] = states[i]
            s[2] += 1e-9 * r
            ax, ay, beta, uf = split(0.0, s, p)
            acc += ax + ay + beta + uf
    return acc
