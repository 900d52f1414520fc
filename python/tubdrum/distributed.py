"""Sweeps and Monte Carlo on a ``dask.distributed`` cluster (``client=`` of :func:`tubdrum.sweep.sweep`
and :func:`tubdrum.sweep.monte_carlo`).

The variants are cut into blocks of consecutive indices; each block is one Dask task that calls the
same Rust kernel as the embedded engine (:func:`tubdrum.sweep._evaluate`) on the worker. Every
variant's result depends only on the variant, so gathering the blocks in index order gives, bit
for bit, the embedded result whatever the number of workers, the block size, the chunk size or the
thread count.

- Tasks are pure: a sweep task carries its block's variant rows; a Monte Carlo task carries the
  seed's entropy and its sample range and redraws its samples from the same per-block streams
  (``SeedSequence(seed).spawn(n_blocks)[b]`` is ``SeedSequence(entropy, spawn_key=(b,))``), so a
  task is a few kB whatever the number of samples, and running it twice gives the same numbers.
- A worker that dies mid-task loses nothing: the scheduler runs its tasks again on another worker
  (up to ``distributed.scheduler.allowed-failures`` deaths per task, then ``KilledWorker``). Unexpected
  exceptions are retried (``retries``); a real error of the input (bad path, a sample that makes an
  invalid machine, a singular system) is not retried: the task returns it, the other tasks are
  cancelled, and the call raises the same :class:`tubdrum.TubdrumError` the embedded engine raises,
  naming the global variant or sample index.

Nothing here is imported unless a client is given: ``import tubdrum`` never imports dask.
"""

from __future__ import annotations

import math
import re

import numpy as np

from . import errors
from .progress import bar as progress_bar

#: retries for unexpected task exceptions (a dead worker is handled by the scheduler, not by this)
RETRIES = 2

_VARIANT = re.compile(r"\bvariant (\d+)")


class _Failure:
    """A tubdrum error raised inside a task, returned (not raised) so that it is not retried."""

    def __init__(self, exc: BaseException):
        self.kind = type(exc).__name__
        self.message = str(exc)

    def exception(self, offset: int, noun: str) -> errors.TubdrumError:
        cls = getattr(errors, self.kind, None)
        if not (isinstance(cls, type) and issubclass(cls, errors.TubdrumError)):
            cls = errors.TubdrumError
        return cls(renumber(self.message, offset, noun))


def renumber(message: str, offset: int, noun: str = "variant") -> str:
    """``variant i`` (index within a block) -> ``{noun} offset+i`` (index within the whole call)."""
    return _VARIANT.sub(lambda m: f"{noun} {int(m.group(1)) + offset}", message, count=1)


def check_client(client):
    """Raises NotImplementedError unless ``client`` is a ``dask.distributed.Client``."""
    try:
        from distributed import Client
    except ImportError:
        raise NotImplementedError(
            "client: running on a cluster needs dask.distributed (pip install 'tubdrum[dask]'), "
            "see docs/distributed.md; use client=None to run in-process") from None
    if not isinstance(client, Client):
        raise NotImplementedError(
            f"client: expected a dask.distributed.Client or None (in-process), "
            f"got {type(client).__name__}")


def default_block(client, n: int, cap: int) -> int:
    """Variants per task: at least four tasks per worker thread (load balance, and little to redo
    when a worker dies), at most ``cap`` variants each, and a number of tasks that is a multiple of
    the worker threads (no last wave with idle workers)."""
    try:
        slots = max(1, sum(client.nthreads().values()))
    except Exception:  # noqa: BLE001 - a scheduler that cannot say: one slot
        slots = 1
    tasks = max(4 * slots, math.ceil(n / cap))
    tasks = slots * math.ceil(tasks / slots)
    return max(1, math.ceil(n / tasks))


def check_block(block):
    if block is not None and (isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1):
        raise errors.ArgumentError(f"block: expected an integer >= 1 (variants per Dask task) or None, got {block!r}")


# ----------------------------------------------------------------------------- tasks (run on workers)
def sweep_task(machine, paths, speeds, output, point, mode, at, rows, chunk, threads, max_bytes):
    """One block of explicit variant rows."""
    from .sweep import _evaluate

    try:
        return _evaluate(machine, paths, speeds, output, point, mode, at, rows=rows, chunk=chunk,
                         threads=threads, max_bytes=max_bytes)
    except errors.TubdrumError as e:
        return _Failure(e)


def monte_carlo_task(machine, cols, entropy, n, start, stop, speeds, output, point, mode, at, chunk, threads,
                     max_bytes):
    """Samples ``start:stop`` of a Monte Carlo run of ``n`` samples, redrawn from their blocks' streams."""
    from .sweep import _block_matrix, _evaluate

    try:
        kind, block = _block_matrix(cols, entropy, n, start, stop)
        paths = [q for q, _, _ in cols]
        return _evaluate(machine, paths, speeds, output, point, mode, at, chunk=chunk, threads=threads,
                         max_bytes=max_bytes, **{kind: block})
    except errors.TubdrumError as e:
        return _Failure(e)


# ----------------------------------------------------------------------------- client side
def run(client, fn, blocks, common_before, common_after, *, noun, label, progress):
    """Submits ``fn(*common_before, *block_args, *common_after)`` per block ``(offset, size, block_args)``
    and returns the results in block order; raises the lowest-index failure of a real error."""
    from dask.base import tokenize
    from distributed import as_completed

    from .machine import Machine

    plain = [a.to_toml() if isinstance(a, Machine) else a for a in common_before]
    token = tokenize(fn.__name__, plain, common_after, [b[2] for b in blocks])
    futures = []
    for i, (_, _, args) in enumerate(blocks):
        futures.append(client.submit(fn, *common_before, *args, *common_after, key=f"tubdrum-{label}-{token}-{i}",
                                     pure=True, retries=RETRIES))
    index = {f.key: i for i, f in enumerate(futures)}
    results: list = [None] * len(futures)
    failed: int | None = None
    bar = _bar(progress, len(futures), label)
    try:
        for fut in as_completed(futures):
            i = index[fut.key]
            if fut.status == "cancelled" or (failed is not None and i > failed):
                continue
            res = fut.result()
            if bar is not None:
                bar.update(1)
            results[i] = res
            if isinstance(res, _Failure) and (failed is None or i < failed):
                failed = i
                client.cancel([f for j, f in enumerate(futures) if j > failed and not f.done()])
            if failed is not None and all(r is not None for r in results[:failed]):
                break
    except BaseException:
        client.cancel([f for f in futures if not f.done()])
        raise
    finally:
        if bar is not None:
            bar.close()
    if failed is not None:
        client.cancel([f for f in futures if not f.done()])
    if failed is not None:
        raise results[failed].exception(blocks[failed][0], noun) from None
    return results


def _bar(progress, total, label):
    return progress_bar(progress, total, label, "task")


def concat(results, mode):
    """The blocks' dicts joined in order (the embedded engine's dict)."""
    if mode == "full":
        return {"full": np.concatenate([r["full"] for r in results], axis=0)}
    return {"values": np.concatenate([r["values"] for r in results], axis=0),
            "at_speed": np.concatenate([r["at_speed"] for r in results], axis=0)}


def check_full_bytes(n, k, dim, mode, max_bytes):
    """The embedded engine's up-front refusal of a too large reduce=None, for the whole call."""
    if mode != "full":
        return
    need = float(n) * k * dim * 16.0
    if need > max_bytes:
        raise errors.ResourceError(
            f"reduce=None would keep {n} variants × {k} speeds × {dim} complex amplitudes = {need / 1e9:.3f} GB, "
            f"more than the limit of {max_bytes / 1e9:.3f} GB; use reduce=\"max\" or a value at a speed, fewer "
            f"variants or speeds, or raise max_bytes")


__all__ = ["check_client", "run", "sweep_task", "monte_carlo_task", "RETRIES"]
