"""A sweep across the processes of a JAX cluster (``jax.distributed``).

Under ``jax.distributed.initialize(...)`` every process runs the same script and calls
:func:`jaxentry.sweep` with the same arguments. The batch is cut into chunks of
``chunk_size`` rows; process ``p`` of ``P`` evaluates chunks ``p, p + P, p + 2P, ...`` on
its own (local) devices, round robin so that a slow region of the batch is shared out.
No data moves during the computation. At the end the results are either gathered to every
process (in memory, :func:`gather_chunks`) or already written by their process to a
shared output directory (``out=``), and the processes meet at a barrier.

Processes finish their shares at different times (a slow region of the batch, a busy
host), minutes or hours apart on a long sweep, far longer than the 30 s in which a CPU
collective (gloo) must start. So the processes first meet at a barrier of the cluster's
coordination service, which waits up to :data:`BARRIER_TIMEOUT_S` (environment variable
``JAXENTRY_BARRIER_TIMEOUT``, seconds), and small values (counts) travel through its
key-value store; only the gathering of in-memory outputs uses a collective, right after
such a barrier.

With one process (no ``jax.distributed``) every function here is the identity.
"""

from __future__ import annotations

import itertools
import json
import os

import jax
import numpy as np

__all__ = ["layout", "my_chunks", "gather_chunks", "gather_ints", "barrier", "BARRIER_TIMEOUT_S"]

#: How long a process waits at a barrier for the others (default one day).
BARRIER_TIMEOUT_S = float(os.environ.get("JAXENTRY_BARRIER_TIMEOUT", 24 * 3600))
_calls = itertools.count()  # every process makes the same calls in the same order


def _client():
    """The ``jax.distributed`` coordination client (None with one process)."""
    if jax.process_count() == 1:
        return None
    from jax._src import distributed  # noqa: PLC0415 - no public handle on the client

    return distributed.global_state.client


def layout() -> tuple[int, int]:
    """(this process's index, number of processes)."""
    return jax.process_index(), jax.process_count()


def my_chunks(n_chunks: int, index: int, count: int) -> range:
    """The chunks process ``index`` of ``count`` evaluates (round robin)."""
    return range(index, n_chunks, count)


def gather_ints(values: list[int]) -> np.ndarray:
    """Every process's ``values`` (the same length everywhere), shape (P, len(values)),
    through the coordination service's key-value store (no collective)."""
    client = _client()
    if client is None:
        return np.asarray(values, np.int64)[None]
    key = f"jaxentry/ints/{next(_calls)}"
    client.key_value_set(f"{key}/{jax.process_index()}", json.dumps([int(v) for v in values]))
    ms = int(BARRIER_TIMEOUT_S * 1000)
    rows = [json.loads(client.blocking_key_value_get(f"{key}/{p}", ms))
            for p in range(jax.process_count())]  # fmt: skip
    return np.asarray(rows, np.int64)


def gather_chunks(
    mine: dict[int, list[np.ndarray]],
    structs: list[tuple[tuple[int, ...], np.dtype]],
    n: int,
    chunk_size: int,
    count: int,
) -> list[np.ndarray]:
    """Assemble the full outputs from every process's chunks.

    ``mine``: this process's chunks, chunk -> output leaves (leading length: the chunk's
    rows); ``structs``: every leaf's (per-row shape, dtype). Returns the leaves of leading
    length ``n``, identical on every process. A process that owns no chunk (more
    processes than chunks) takes part with empty rows.
    """
    n_chunks = -(-n // chunk_size)
    owned = [list(my_chunks(n_chunks, p, count)) for p in range(count)]
    width = max(len(o) for o in owned) * chunk_size
    index = jax.process_index() if count > 1 else 0
    barrier("jaxentry-gather")  # everyone ready: the collectives below start together
    out = []
    for i, (shape, dtype) in enumerate(structs):
        packed = np.zeros((width, *shape), dtype)
        at = 0
        for k in owned[index]:
            a = mine[k][i]
            packed[at : at + a.shape[0]] = a
            at += chunk_size
        everyone = _allgather(packed)  # (P, width, ...)
        full = np.empty((n, *shape), dtype)
        for p in range(count):
            for j, k in enumerate(owned[p]):
                lo, hi = k * chunk_size, min((k + 1) * chunk_size, n)
                full[lo:hi] = everyone[p, j * chunk_size : j * chunk_size + hi - lo]
        out.append(full)
    return out


def _allgather(a: np.ndarray) -> np.ndarray:
    if jax.process_count() == 1:
        return a[None]
    from jax.experimental import multihost_utils  # noqa: PLC0415

    return np.asarray(multihost_utils.process_allgather(a))


def barrier(name: str) -> None:
    """Wait until every process reaches this point, up to :data:`BARRIER_TIMEOUT_S`
    (no-op with one process)."""
    client = _client()
    if client is not None:
        client.wait_at_barrier(f"{name}/{next(_calls)}", int(BARRIER_TIMEOUT_S * 1000))
