"""A minimal progress bar on stderr, shown only on a terminal."""
from __future__ import annotations

import sys
import time


class Progress:
    """Call ``update(i)`` after item i of ``total``; draws only if stderr is a TTY and enabled."""

    def __init__(self, total: int, label: str, enabled: bool = True):
        self.total, self.label = total, label
        self.enabled = enabled and sys.stderr.isatty()
        self.t0 = time.monotonic()
        self._last = 0.0

    def update(self, i: int) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < 0.1 and i + 1 < self.total:
            return
        self._last = now
        frac = (i + 1) / self.total
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {i + 1}/{self.total} {now - self.t0:.1f}s")
        if i + 1 >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()
