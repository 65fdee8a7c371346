"""Compiled solves kept on disk: a later process loads the executable, no tracing.

JAX's persistent compilation cache saves XLA's compile, but a new process still traces
and lowers every program before it can look the cache up (1.5-2.5 s for an exact solve
and a series on a 2-core machine). A *program store* keeps the compiled executable
itself (``jax.experimental.serialize_executable``), keyed by everything that decides
it: the function, the source of the installed jaxentry, the jax and jaxlib versions,
the backend and devices, the pytree structure and static (non-array) parts of the
arguments, and each array's shape and dtype. A later call with the same key loads it
and runs it directly.

It is off unless :func:`use_program_store` names a directory (the command line turns it
on beside its compilation cache). Off, or under a transformation (a traced argument),
:func:`compiled_call` is the plain call. A store that cannot be read or written is
skipped, never an error: the call then compiles as usual.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import os
import pickle
import re
import tempfile
import threading
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import equinox as eqx
import jax
import jax.extend
import numpy as np

__all__ = ["use_program_store", "program_store", "compiled_call"]

_STATE: dict[str, Any] = {"dir": None, "loaded": {}}
_LOCK = threading.Lock()


def use_program_store(directory: str | os.PathLike | None) -> None:
    """Keep compiled solves in ``directory`` (created if missing); None turns it off."""
    if directory is not None:
        directory = Path(directory)
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError:  # read-only: run without the store
            directory = None
    _STATE["dir"] = directory
    _STATE["loaded"] = {}


def program_store() -> Path | None:
    """The directory in use, or None (off)."""
    return _STATE["dir"]


@functools.cache
def _source_digest() -> str:
    """A digest of the installed package's Python source (a code change is a new key)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _environment() -> str:
    devices = jax.devices()
    backend = jax.extend.backend.get_backend()
    return repr(
        (
            _versions(),
            backend.platform,
            backend.platform_version,
            [(d.platform, d.device_kind) for d in devices],
            jax.config.jax_enable_x64,
        )
    )


class _NotKeyable(Exception):
    pass


#: The packages whose code a key stands for: jaxentry's by its source digest, the others
#: by their versions. A class or function from anywhere else (a user's aero model, a
#: lambda) is known only by its name, so a call that holds one bypasses the store.
_TRUSTED = ("jaxentry", "diffrax", "equinox", "optimistix", "lineax", "jax", "jaxlib")
_PLAIN = (int, float, complex, bool, str, bytes, type(None), enum.Enum, np.dtype, np.generic)

#: What a repr shows of an object with no value-based repr (a function, a closure): its
#: address, which differs in every process, so it cannot name a program on disk.
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+>")


def _trusted_module(obj) -> bool:
    module = getattr(obj, "__module__", None) or ""
    qualname = getattr(obj, "__qualname__", "") or ""
    return module.split(".")[0] in _TRUSTED + ("builtins", "numpy") and (
        "<locals>" not in qualname and "<lambda>" not in qualname
    )


def _check_known(obj, depth: int = 0) -> None:
    """Raise :class:`_NotKeyable` unless ``obj`` is plain data or jaxentry's (etc.) code."""
    if depth > 50:
        raise _NotKeyable
    if isinstance(obj, _PLAIN) or type(obj).__name__ == "_Missing":
        if isinstance(obj, enum.Enum) and not _trusted_module(type(obj)):
            raise _NotKeyable
        return
    if isinstance(obj, tuple | list | frozenset | set):
        for x in obj:
            _check_known(x, depth + 1)
        return
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_known(k, depth + 1)
            _check_known(v, depth + 1)
        return
    if isinstance(obj, type) or callable(obj) and hasattr(obj, "__qualname__"):
        if not _trusted_module(obj):
            raise _NotKeyable
        return
    if not _trusted_module(type(obj)):
        raise _NotKeyable
    leaves = jax.tree.leaves(obj)
    if leaves != [obj]:  # a pytree of trusted type: its parts
        for x in leaves:
            _check_known(x, depth + 1)
        return
    # an object that is a leaf (e.g. the frozen dataclass SolverOptions): its attributes,
    # which may hold a user's class (a step-size controller subclass, say)
    if dataclasses.is_dataclass(obj):
        parts = [getattr(obj, f.name) for f in dataclasses.fields(obj)]
    elif hasattr(obj, "__dict__"):
        parts = list(vars(obj).values())
    else:
        raise _NotKeyable
    for x in parts:
        _check_known(x, depth + 1)


def _check_treedef(treedef, depth: int = 0) -> None:
    if depth > 200:
        raise _NotKeyable
    node = treedef.node_data()
    if node is not None:
        kind, aux = node
        _check_known(kind)
        _check_known(aux)
    for child in treedef.children():
        _check_treedef(child, depth + 1)


@functools.cache
def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    found = []
    for name in ("jax", "jaxlib", "diffrax", "equinox", "optimistix", "lineax"):
        try:
            found.append(f"{name}={version(name)}")
        except PackageNotFoundError:
            found.append(f"{name}=-")
    return ",".join(found)


def _key(fn: Callable, leaves, treedef, static) -> str:
    static_leaves, static_def = jax.tree.flatten(static)
    _check_known(fn)
    _check_known(static_leaves)
    _check_treedef(treedef)
    _check_treedef(static_def)
    static_repr = repr(static)
    if _ADDRESS.search(static_repr) or _ADDRESS.search(str(treedef)):
        raise _NotKeyable
    h = hashlib.sha256()
    for part in (
        f"{fn.__module__}.{fn.__qualname__}",
        _source_digest(),
        _environment(),
        str(treedef),
        static_repr,
        repr([(x.shape, str(x.dtype), getattr(x, "weak_type", False)) for x in leaves]),
    ):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()[:40]


def _traced(leaves) -> bool:
    return any(isinstance(x, jax.core.Tracer) for x in leaves)


def _compile(fn: Callable, leaves, treedef, static):
    """The executable of ``fn`` over the array leaves, and the skeleton of its output."""
    skeleton: list = []

    def flat(*array_leaves):
        out = fn(*eqx.combine(jax.tree.unflatten(treedef, array_leaves), static))
        arrays, out_static = eqx.partition(out, eqx.is_array)
        out_leaves, out_def = jax.tree.flatten(arrays)
        # where each output leaf goes, and the output's static part
        skeleton.append((jax.tree.unflatten(out_def, list(range(len(out_leaves)))), out_static))
        return out_leaves

    # A unique name: JAX's persistent compilation cache never holds this program. An
    # executable it loaded from there serializes without its kernels ("Function
    # ..._fusion not found" when run again), so the store's copy must be compiled afresh.
    flat.__name__ = flat.__qualname__ = f"stored_{uuid.uuid4().hex[:16]}"
    compiled = jax.jit(flat).lower(*leaves).compile()
    return compiled, skeleton[0]


def _save(path: Path, compiled, skeleton) -> None:
    from jax.experimental.serialize_executable import serialize

    payload, in_tree, out_tree = serialize(compiled)
    blob = pickle.dumps((payload, in_tree, out_tree, skeleton))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
        os.replace(tmp, path)  # atomic: a reader never sees half a file
    except OSError:
        Path(tmp).unlink(missing_ok=True)


#: The store keeps this many programs, the most recently used (each 1-3 MB; a new
#: jaxentry version or an edited source makes new keys, and the old files go this way).
MAX_PROGRAMS = 64


def _prune(directory: Path) -> None:
    files = sorted(directory.glob("*.xla"), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in files[MAX_PROGRAMS:]:
        old.unlink(missing_ok=True)


def _load(path: Path):
    from jax.experimental.serialize_executable import deserialize_and_load

    with open(path, "rb") as f:
        payload, in_tree, out_tree, skeleton = pickle.load(f)
    return deserialize_and_load(payload, in_tree, out_tree), skeleton


def _rebuild(out_leaves, skeleton):
    index_tree, out_static = skeleton
    arrays = jax.tree.map(lambda i: out_leaves[i], index_tree)
    return eqx.combine(arrays, out_static)


def compiled_call(fn: Callable, *args):
    """``fn(*args)``, through the program store when it is on and ``args`` are concrete.

    ``fn`` is a pure function of ``args`` (jit-able: arrays are its inputs, everything
    else is static). Its compiled executable is loaded from the store, or compiled and
    saved there; the result is the same pytree ``fn`` returns.
    """
    directory = _STATE["dir"]
    if directory is None or jax.process_count() > 1:  # one process's executables only
        return fn(*args)
    dynamic, static = eqx.partition(args, eqx.is_array)
    leaves, treedef = jax.tree.flatten(dynamic)
    if _traced(leaves):
        return fn(*args)
    try:
        key = _key(fn, leaves, treedef, static)
    except _NotKeyable:  # e.g. a closure among the static parts: no store for this call
        return fn(*args)
    with _LOCK:
        entry = _STATE["loaded"].get(key)
    if entry is None:
        path = directory / f"{key}.xla"
        entry = None
        if path.exists():
            try:
                entry = _load(path)
                os.utime(path)  # recently used: kept by _prune
            except Exception:  # stale or foreign: compile it again
                entry = None
        if entry is None:
            entry = _compile(fn, leaves, treedef, static)
            try:
                _save(path, *entry)
                _prune(directory)
            except Exception:  # not serializable here: keep it in memory only
                pass
        with _LOCK:
            _STATE["loaded"][key] = entry
    compiled, skeleton = entry
    return _rebuild(compiled(*leaves), skeleton)
