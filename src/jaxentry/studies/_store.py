"""A sweep's results on disk: fixed-size chunks, a manifest, atomic writes.

A streamed sweep (:func:`jaxentry.sweep` with ``out=``) cuts its N trajectories into
chunks of ``chunk_size`` rows (the last one shorter) and writes each chunk, as soon as it
is computed, to a file of its own in the output directory::

    out/
      manifest.json          what the run is (fingerprint, n, chunk_size, format, outputs)
      chunks/000000.npz      rows [0, chunk_size): one array per output leaf
      chunks/000001.npz      ...
      chunks/000007.failed.json   a chunk whose computation raised twice (the error)

Every file is written under a temporary name in the same directory and then renamed
(``os.replace``, atomic on POSIX and Windows), so a reader (or a process killed
mid-write) never sees half a file, and two processes writing the same chunk leave one
whole copy. A chunk is *done* when its file exists; the manifest of completed chunks is the
directory itself (:meth:`ChunkStore.done`), which no two writers can corrupt, and failures
are recorded beside it. A resumed run computes only the chunks that are not done.

Formats: ``"npz"`` (numpy, exact, any leaf shape; no extra dependency) or ``"parquet"``
(one table per chunk, a column per scalar output, ``name[j]`` columns for trailing axes;
needs pyarrow, the ``store`` extra).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import jax.tree_util as jtu
import numpy as np

__all__ = ["ChunkStore", "FORMATS", "fingerprint"]

FORMATS = ("npz", "parquet")
_VERSION = 1
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def fingerprint(*trees: Any) -> str:
    """A SHA-256 over pytrees: their structure (static fields included, memory addresses
    dropped) and the bytes, dtype and shape of every array leaf. Equal inputs give the
    same fingerprint in any process."""
    h = hashlib.sha256()
    for tree in trees:
        leaves, treedef = jtu.tree_flatten(tree)
        h.update(_ADDRESS.sub("", str(treedef)).encode())
        for leaf in leaves:
            if hasattr(leaf, "fingerprint_bytes"):  # a lazy input (studies._grid.Grid)
                h.update(leaf.fingerprint_bytes())
                continue
            if callable(leaf) and not hasattr(leaf, "shape"):
                h.update(f"{getattr(leaf, '__module__', '')}.{getattr(leaf, '__qualname__', '')}"
                         .encode())  # fmt: skip
                continue
            a = np.ascontiguousarray(np.asarray(leaf))
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
    return h.hexdigest()


def _atomic_write(path: Path, write) -> None:
    """``write(file object)`` to a temporary file beside ``path``, then rename it."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class ChunkStore:
    """The chunk files and manifest of one streamed sweep in directory ``root``.

    Arguments:
        root: the output directory (created if missing).
        manifest: the run's description (``n``, ``chunk_size``, ``format``,
            ``fingerprint``, ``names``: the output leaves' names, ...).
        resume: True: an existing manifest must describe the same run (its chunks are
            kept); False: the directory must not hold another run's manifest.
        barrier, writer: for several processes: a barrier every process calls at the
            same points (all look for a manifest, then only ``writer`` writes it, then
            all go on), so that they agree on whether a run was there.

    Raises:
        FileExistsError: ``root`` holds a run and ``resume`` is False.
        ValueError: ``root`` holds a different run (another fingerprint, n, chunk size
            or format) than the one asked for, naming the field that differs.
    """

    def __init__(self, root: str | os.PathLike, manifest: dict, *, resume: bool,
                 barrier: Callable[[str], None] | None = None, writer: bool = True):  # fmt: skip
        self.root = Path(root)
        self.chunks_dir = self.root / "chunks"
        self.manifest = dict(manifest, version=_VERSION)
        if self.manifest["format"] not in FORMATS:
            raise ValueError(f"format must be one of {FORMATS}; got {self.manifest['format']!r}")
        if self.manifest["format"] == "parquet":
            _pyarrow()
        sync = barrier if barrier is not None else (lambda name: None)
        path = self.root / "manifest.json"
        # several processes: all look before any writes, so that they agree on whether the
        # run was there (and process 0's new manifest is not taken for an old run)
        existed = path.exists()
        sync("jaxentry-store-looked")
        if existed:
            old = json.loads(path.read_text())
            if not resume:
                raise FileExistsError(
                    f"out: {str(self.root)!r} already holds a sweep; pass resume=True "
                    "(--resume) to continue it, or choose another directory"
                )
            for key in ("fingerprint", "n", "chunk_size", "format", "version"):
                if old.get(key) != self.manifest.get(key):
                    raise ValueError(
                        f"out: {str(self.root)!r} holds a different sweep ({key} "
                        f"{old.get(key)!r} there, {self.manifest.get(key)!r} asked for); "
                        "resume needs the same arguments, or choose another directory"
                    )
        elif writer:
            self.chunks_dir.mkdir(parents=True, exist_ok=True)
            text = json.dumps(self.manifest, indent=1, sort_keys=True)
            _atomic_write(path, lambda f: f.write(text.encode()))
        sync("jaxentry-store-written")
        self.chunks_dir.mkdir(parents=True, exist_ok=True)

    # -- layout --------------------------------------------------------------------------

    @property
    def n(self) -> int:
        return int(self.manifest["n"])

    @property
    def chunk_size(self) -> int:
        return int(self.manifest["chunk_size"])

    @property
    def n_chunks(self) -> int:
        return -(-self.n // self.chunk_size)

    def rows(self, k: int) -> tuple[int, int]:
        """The rows ``[lo, hi)`` of chunk ``k``."""
        lo = k * self.chunk_size
        return lo, min(lo + self.chunk_size, self.n)

    def _path(self, k: int) -> Path:
        return self.chunks_dir / f"{k:06d}.{self.manifest['format']}"

    def _failed_path(self, k: int) -> Path:
        return self.chunks_dir / f"{k:06d}.failed.json"

    # -- state ---------------------------------------------------------------------------

    def done(self) -> set[int]:
        """Chunks whose file is written (the completed ones)."""
        ext = "." + self.manifest["format"]
        return {
            int(p.name[: -len(ext)])
            for p in self.chunks_dir.iterdir()
            if p.name.endswith(ext) and not p.name.startswith(".")
        }

    def failed(self) -> dict[int, str]:
        """Chunks recorded as failed (and not written since): chunk -> the error."""
        done = self.done()
        out = {}
        for p in self.chunks_dir.glob("*.failed.json"):
            k = int(p.name.split(".")[0])
            if k not in done:
                out[k] = json.loads(p.read_text())["error"]
        return out

    # -- writing and reading -------------------------------------------------------------

    def write(self, k: int, leaves: Sequence[np.ndarray]) -> None:
        """Write chunk ``k``'s output leaves (each of leading length ``hi - lo``)."""
        lo, hi = self.rows(k)
        names = self.manifest["names"]
        if len(leaves) != len(names) or any(np.shape(a)[0] != hi - lo for a in leaves):
            raise ValueError(f"chunk {k}: expected {len(names)} leaves of {hi - lo} rows")
        if self.manifest["format"] == "npz":
            arrays = {f"leaf{i}": np.asarray(a) for i, a in enumerate(leaves)}
            _atomic_write(self._path(k), lambda f: np.savez(f, **arrays))
        else:
            table = _to_table(names, leaves)
            pq = _pyarrow().parquet
            _atomic_write(self._path(k), lambda f: pq.write_table(table, f))
        failed = self._failed_path(k)
        if failed.exists():
            failed.unlink(missing_ok=True)

    def record_failure(self, k: int, error: BaseException, attempts: int) -> None:
        """Record that chunk ``k`` raised ``error`` on each of ``attempts`` tries."""
        lo, hi = self.rows(k)
        text = json.dumps({"chunk": k, "rows": [lo, hi], "attempts": attempts,
                           "error": f"{type(error).__name__}: {error}"})  # fmt: skip
        _atomic_write(self._failed_path(k), lambda f: f.write(text.encode()))

    def read(self, k: int) -> list[np.ndarray]:
        """Chunk ``k``'s output leaves, as written."""
        if self.manifest["format"] == "npz":
            with np.load(self._path(k)) as z:
                return [z[f"leaf{i}"] for i in range(len(self.manifest["names"]))]
        table = _pyarrow().parquet.read_table(self._path(k))
        return _from_table(self.manifest, table)


def _pyarrow():
    try:
        import pyarrow  # noqa: PLC0415
        import pyarrow.parquet  # noqa: F401, PLC0415
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            'format="parquet" needs pyarrow, which is not installed: '
            'pip install "jaxentry[store]" (or use format="npz")'
        ) from err
    return pyarrow


def _columns(name: str, a: np.ndarray):
    if a.ndim == 1:
        yield name, a
        return
    flat = a.reshape(a.shape[0], -1)
    for j in range(flat.shape[1]):
        yield f"{name}[{j}]", flat[:, j]


def _to_table(names, leaves):
    pa = _pyarrow()
    cols = {}
    for name, a in zip(names, leaves, strict=True):
        cols.update(_columns(name, np.asarray(a)))
    return pa.table(cols)


def _from_table(manifest, table) -> list[np.ndarray]:
    out = []
    for name, shape, dtype in zip(
        manifest["names"], manifest["shapes"], manifest["dtypes"], strict=True
    ):
        if not shape:
            out.append(table.column(name).to_numpy().astype(dtype, copy=False))
            continue
        width = int(np.prod(shape))
        cols = [table.column(f"{name}[{j}]").to_numpy() for j in range(width)]
        a = np.stack(cols, axis=1).astype(dtype, copy=False)
        out.append(a.reshape((a.shape[0], *shape)))
    return out
