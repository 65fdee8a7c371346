"""A sweep in chunks: streamed to disk and resumable, or shared out over processes.

:class:`ChunkJob` evaluates a sweep's batch chunk by chunk (``chunk_size`` rows, a
multiple of ``batch_size`` so that every element runs in the same vmap lane as in an
in-memory sweep, and so gives the same bits). Each chunk runs the sweep's two passes of
its own (:func:`~jaxentry.studies._stragglers.run_passes`). Two ways to run it:

- :meth:`ChunkJob.stream` (``sweep(..., out=dir)``): every chunk is written to
  :class:`~jaxentry.studies._store.ChunkStore` as soon as it is computed, and dropped from
  memory, so memory stays flat whatever N. A rerun with ``resume=True`` computes only the
  chunks not yet written. A chunk whose computation raises is retried once, then recorded
  as failed (a resumed run tries it again). Returns a :class:`SweepRun`.
- :meth:`ChunkJob.gather` (several processes, no ``out``): each process computes its
  chunks, then every process receives all of them.

Under ``jax.distributed`` each process takes chunks round robin
(:mod:`jaxentry.studies._processes`).
"""

from __future__ import annotations

import csv
import dataclasses
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import equinox as eqx
import jax
import jax.tree_util as jtu
import numpy as np

from ._grid import Grid
from ._processes import barrier, gather_chunks, gather_ints, my_chunks
from ._progress import Progress
from ._store import ChunkStore, fingerprint
from ._stragglers import TwoPass, run_passes
from ._sweep_result import SweepResult, _cell, leaf_names

__all__ = ["ChunkJob", "SweepRun", "check_chunk_size", "ATTEMPTS"]

#: Tries of a chunk whose computation raises before it is recorded as failed.
ATTEMPTS = 2


def check_chunk_size(chunk_size, batch_size: int, per_call: int) -> int:
    """The chunk size (default: one compiled call, ``batch_size * chunks_per_call *
    n_devices``), checked: an int >= 1 and a multiple of ``batch_size``."""
    if chunk_size is None:
        return per_call
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be an int >= 1; got {chunk_size!r}")
    if chunk_size % batch_size:
        raise ValueError(
            f"chunk_size must be a multiple of batch_size = {batch_size} (so that every "
            f"trajectory keeps its vmap lane); got {chunk_size}"
        )
    return chunk_size


def _rows(batched, lo: int, hi: int):
    def take(x):
        if isinstance(x, Grid):
            return x.rows(lo, hi)
        return x[lo:hi]

    return jtu.tree_map(take, batched)


def _merge(parts: list[TwoPass | None], n: int) -> TwoPass | None:
    parts = [p for p in parts if p is not None]
    if not parts:
        return None
    rerun = np.concatenate([p.rerun for p in parts])
    return TwoPass(parts[0].first_pass_steps, parts[0].max_steps, n, np.sort(rerun),
                   sum(p.rerun_lanes for p in parts))  # fmt: skip


class ChunkJob:
    """A sweep's batch cut into chunks (see the module docstring)."""

    def __init__(self, calls, fn, budget, batched, shared, n, chunk_size, first_pass_steps,
                 lanes, show):  # fmt: skip
        self.calls, self.fn, self.budget = calls, fn, budget
        self.batched, self.shared, self.n = batched, shared, n
        self.chunk_size, self.first_pass_steps, self.lanes = chunk_size, first_pass_steps, lanes
        self.show = show
        self.n_chunks = -(-n // chunk_size)
        first = jtu.tree_map(lambda x: np.asarray(x[:1]), batched)
        self.structure = eqx.filter_eval_shape(
            jax.vmap(lambda x: fn(*eqx.combine(x, shared))), first
        )
        leaves, self.treedef = jtu.tree_flatten(self.structure)
        self.structs = [(tuple(a.shape[1:]), np.dtype(a.dtype)) for a in leaves]
        self.names = [name or f"output{i}" for i, (name, _) in
                      enumerate(leaf_names(self.structure, ""))]  # fmt: skip

    def rows(self, k: int) -> tuple[int, int]:
        lo = k * self.chunk_size
        return lo, min(lo + self.chunk_size, self.n)

    def compute(self, k: int) -> tuple[list[np.ndarray], TwoPass | None]:
        """Chunk ``k``'s output leaves (and its two-pass count, indices in the sweep)."""
        lo, hi = self.rows(k)
        part = jtu.tree_map(np.asarray, _rows(self.batched, lo, hi))
        leaves, _, two_pass = run_passes(
            self.calls, self.fn, self.budget, part, hi - lo, self.first_pass_steps, self.lanes
        )
        if two_pass is not None:
            two_pass = dataclasses.replace(two_pass, n=self.n, rerun=two_pass.rerun + lo)
        return leaves, two_pass

    def gather(self, index: int, count: int):
        """Compute this process's chunks; return every chunk's leaves on every process."""
        mine = my_chunks(self.n_chunks, index, count)
        bar = Progress(sum(self.rows(k)[1] - self.rows(k)[0] for k in mine), self.show)
        out, parts, done = {}, [], 0
        for k in mine:
            self.calls.bar, self.calls.offset = None, 0
            out[k], tp = self.compute(k)
            parts.append(tp)
            done += self.rows(k)[1] - self.rows(k)[0]
            bar.update(done)
        leaves = gather_chunks(out, self.structs, self.n, self.chunk_size, count)
        return leaves, self.treedef, _merge(parts, self.n)

    def stream(self, out, *, resume: bool, format: str, index: int, count: int, t_start,
               grid) -> SweepRun:  # fmt: skip
        """Compute this process's chunks not yet in ``out``, writing each as it is done."""
        manifest = {
            "n": self.n,
            "chunk_size": self.chunk_size,
            "format": format,
            "fingerprint": fingerprint(self.fn, self.shared, self.batched, self.lanes),
            "names": self.names,
            "shapes": [list(s) for s, _ in self.structs],
            "dtypes": [d.str for _, d in self.structs],
        }
        store = ChunkStore(out, manifest, resume=resume, barrier=barrier, writer=index == 0)
        done = store.done()
        mine = [k for k in my_chunks(self.n_chunks, index, count)]
        todo = [k for k in mine if k not in done]
        size = {k: self.rows(k)[1] - self.rows(k)[0] for k in mine}
        resumed = sum(size[k] for k in mine if k in done)
        bar = Progress(sum(size[k] for k in todo), self.show)
        computed, failed, parts, finished, here = 0, 0, [], 0, []
        for k in todo:
            for attempt in range(1, ATTEMPTS + 1):
                try:
                    leaves, tp = self.compute(k)
                    store.write(k, leaves)
                except Exception as err:  # noqa: BLE001 - recorded, not dropped
                    if attempt == ATTEMPTS:
                        store.record_failure(k, err, attempt)
                        failed += size[k]
                        print(f"sweep: chunk {k} (rows {self.rows(k)}) failed twice: "
                              f"{type(err).__name__}: {err}", file=sys.stderr)  # fmt: skip
                    continue
                computed += size[k]
                parts.append(tp)
                here.append(k)
                break
            finished += size[k]
            bar.update(finished)
        counts = gather_ints([computed, resumed, failed]).sum(axis=0)
        barrier("jaxentry-sweep-stream")
        return SweepRun(
            store, self.treedef, self.batched, grid,
            computed=int(counts[0]), resumed=int(counts[1]), failed_rows=int(counts[2]),
            seconds=time.perf_counter() - t_start, two_pass=_merge(parts, self.n),
            computed_chunks=tuple(here),
        )  # fmt: skip


class SweepRun:
    """A streamed sweep (``sweep(..., out=dir)``): its results are on disk, chunk by chunk.

    Attributes:
        out: the output directory.
        n: trajectories of the sweep.
        computed, resumed, failed_rows: trajectories computed by this run, found already
            written (a resumed run), and in chunks that failed (over all processes).
        failed: chunk -> the error, for the chunks recorded as failed.
        seconds: wall time (compilation included).
        two_pass: the two-pass count of the chunks this process computed, or None.
        computed_chunks: the chunks this process computed (under ``jax.distributed``,
            its round-robin share of those not already written).

    :meth:`load` reads everything into a :class:`SweepResult` (memory grows with N);
    :meth:`chunks` and :meth:`to_csv` go chunk by chunk (memory flat).
    """

    def __init__(self, store: ChunkStore, treedef, batched, grid, *, computed: int,
                 resumed: int, failed_rows: int, seconds: float, two_pass,
                 computed_chunks: tuple[int, ...] = ()):  # fmt: skip
        self.store, self.treedef, self.batched, self.grid = store, treedef, batched, grid
        self.out = Path(store.root)
        self.n = store.n
        self.computed, self.resumed, self.failed_rows = computed, resumed, failed_rows
        self.seconds, self.two_pass = seconds, two_pass
        self.computed_chunks = computed_chunks

    @property
    def failed(self) -> dict[int, str]:
        return self.store.failed()

    @property
    def complete(self) -> bool:
        """Every chunk is written."""
        return len(self.store.done()) == self.store.n_chunks

    def _check(self) -> None:
        missing = sorted(set(range(self.store.n_chunks)) - self.store.done())
        if missing:
            failed = self.failed
            why = f"; failed: {failed}" if failed else ""
            raise ValueError(
                f"{len(missing)} of {self.store.n_chunks} chunks of {str(self.out)!r} are not "
                f"written (chunks {missing[:10]}{' ...' if len(missing) > 10 else ''}){why}; "
                "run the sweep again with resume=True (--resume)"
            )

    def chunks(self) -> Iterator[SweepResult]:
        """One :class:`SweepResult` per chunk, in order (raises if a chunk is missing)."""
        self._check()
        for k in range(self.store.n_chunks):
            lo, hi = self.store.rows(k)
            outputs = jtu.tree_unflatten(self.treedef, self.store.read(k))
            if self.grid is not None:  # the grid's rows stay lazy
                inputs = (None, None, self.grid.rows(lo, hi))
            else:
                inputs = jtu.tree_map(np.asarray, _rows(self.batched, lo, hi))
            yield SweepResult(outputs, inputs, hi - lo, 0.0)

    def load(self) -> SweepResult:
        """Every chunk, read into one :class:`SweepResult` (equal, bit for bit, to the
        in-memory sweep's)."""
        self._check()
        parts = [self.store.read(k) for k in range(self.store.n_chunks)]
        leaves = [np.concatenate(cols) for cols in zip(*parts, strict=True)]
        outputs = jtu.tree_unflatten(self.treedef, leaves)
        inputs = (None, None, self.grid) if self.grid is not None else self.batched
        return SweepResult(outputs, inputs, self.n, self.seconds, self.two_pass, grid=self.grid)

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write :meth:`SweepResult.columns` of every chunk as one CSV, chunk by chunk."""
        with open(path, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            for k, part in enumerate(self.chunks()):
                cols = part.columns()
                keys = list(cols)
                if k == 0:
                    w.writerow(keys)
                for i in range(part.n):
                    w.writerow([_cell(cols[c][i]) for c in keys])

    def __repr__(self) -> str:
        return (
            f"SweepRun({self.n} trajectories in {str(self.out)!r}: {self.computed} computed, "
            f"{self.resumed} resumed, {self.failed_rows} failed; {self.seconds:.2f} s)"
        )
