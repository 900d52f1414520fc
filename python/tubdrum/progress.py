"""Progress bars (tqdm) for long calls: in-process sweeps, Monte Carlo runs and Campbell diagrams
report their finished variants or speeds from Rust while they run; cluster runs report their tasks.

``progress=None`` everywhere means: a bar only when stderr is a terminal (so scripts, notebooks'
captured output and CI logs stay clean); ``True`` / ``False`` force it on or off.
"""

from __future__ import annotations

import sys


def bar(progress, total: int, label: str, unit: str):
    """A tqdm bar, or None (not asked for, stderr not a terminal, or tqdm missing)."""
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=f"tubdrum {label}", unit=unit, leave=False)


class Reporter:
    """``with Reporter(progress, total, label, unit) as cb:`` gives the callback the Rust call invokes
    with its count of finished units (about every 20 ms, with the GIL held), or None for no bar."""

    def __init__(self, progress, total: int, label: str, unit: str):
        self._bar = bar(progress, total, label, unit)

    def _update(self, done: int) -> None:
        self._bar.update(min(done, self._bar.total) - self._bar.n)

    def __enter__(self):
        return None if self._bar is None else self._update

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.close()
        return False
