"""Compiled loop that evaluates a right-hand side many times, to measure its cost."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit
def evaluate_split_many(split, p, states, repeats):
    """Evaluate ``split`` on every row of ``states`` ``repeats`` times; returns a checksum."""
    acc = 0.0
    for _ in range(repeats):
        for i in range(states.shape[0]):
            ax, ay, beta, uf = split(0.0, states[i], p)
            acc += ax + ay + beta + uf
    return acc
