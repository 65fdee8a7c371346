"""Batched sweeps: many entry states and vehicles, in fixed-size chunks, on every device.

A sweep evaluates a per-trajectory function (by default :func:`jaxentry.metrics`) over a
batch of inputs whose batched leaves carry a leading axis of length N. The batch is cut
on the host into *calls* of a fixed size ``batch_size * chunks_per_call * n_devices``;
the last call is padded with copies of the first element, so the compiled kernel never
changes with N (no recompilation) and device memory is bounded whatever N. Inside a call,
each device runs ``jax.lax.map(..., batch_size=batch_size)`` over its share (a vmap of
``batch_size`` trajectories at a time); with several devices the call is cut into one
contiguous slice per device, and each device runs the same single-device program on its
slice (dispatched from one host thread per device, so the devices run, and compile, side
by side). Every trajectory is therefore computed by the same compiled program whatever the
number of devices, and a sweep is **bit-identical on 1 and on n devices**; a partitioned
(SPMD) program, which the sweep used before, fused differently and agreed only to ~1e-15.
The cost: each device compiles the program once (XLA's CPU and GPU executables are tied
to a device), in parallel. On a multi-host JAX cluster each process does this on its
local devices. Results go back to host numpy arrays after every call.
"""

from __future__ import annotations

import functools
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from jaxtyping import ArrayLike, Float, PyTree

from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._programs import AbstractSchedule, ConstantSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._flight import fly
from ..solvers._limits import Limits, resolve_limits
from ..solvers._metrics_result import Metrics
from ..solvers._options import SolverOptions, resolve_options
from ..solvers._program_store import compiled_call
from ..solvers._state_model import state_model
from ._grid import Grid, grid_point
from ._processes import layout
from ._progress import Progress
from ._stragglers import DEFAULT_FIRST_PASS_STEPS, OptionsBudget, budget_of, run_passes
from ._stream import ChunkJob, SweepRun, check_chunk_size
from ._sweep_result import SweepResult

__all__ = ["sweep", "SweepResult", "SweepRun", "MetricsFn", "split_batch"]


class MetricsFn(eqx.Module):
    """The default per-trajectory function of a sweep: :func:`jaxentry.metrics`.

    Its limits are array leaves (changing them does not recompile); its options static.
    ``MetricsFn(limits, options)``; the old form ``MetricsFn(floor_altitude,
    exit_altitude, interface_altitude, min_speed, max_time, options)`` still works.
    ``bank`` (a number [rad] or a schedule; 3-DOF entries only) is shared by the batch.
    """

    limits: Limits
    options: SolverOptions = eqx.field(static=True)
    bank: AbstractSchedule | None = None

    def __init__(
        self,
        *args,
        limits: Limits | None = None,
        options: SolverOptions | None = None,
        bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    ):
        if len(args) == 6:  # the old positional form
            *values, options = args
            limits = Limits(*values)
        elif len(args) == 2:
            limits, options = args
        elif args:
            raise TypeError("MetricsFn(limits, options) or MetricsFn(floor, exit, interface, "
                            "min_speed, max_time, options)")  # fmt: skip
        self.limits = Limits() if limits is None else limits
        self.options = SolverOptions() if options is None else options
        if bank is not None and not isinstance(bank, AbstractSchedule):
            bank = ConstantSchedule(bank)
        self.bank = bank

    def __call__(
        self, planet: Planet, vehicle: Vehicle, entry: EntryState | EntryState3D
    ) -> Metrics:
        problem = EntryProblem(planet, vehicle, entry)
        model = state_model(entry, self.bank, self.options, planet.atmosphere)
        return fly(problem, self.limits.resolve(planet, entry), self.options, model=model)


class _Static(eqx.Module):
    fn: Callable = eqx.field(static=True)

    def __call__(self, *args):
        return self.fn(*args)


def batch_mask(tree: PyTree, in_axes: PyTree) -> PyTree:
    """A bool per leaf of ``tree``: batched by the ``jax.vmap``-style ``in_axes`` prefix."""

    def spread(ax, sub):
        if ax not in (0, None):
            raise ValueError(f"in_axes entries must be 0 or None; got {ax!r}")
        return jtu.tree_map(lambda _: ax == 0, sub)

    return jtu.tree_map(spread, in_axes, tree, is_leaf=lambda x: x is None)


def split_batch(tree: PyTree, in_axes: PyTree) -> tuple[PyTree, PyTree, int | None]:
    """Split ``tree`` into (batched, shared, N) by a ``jax.vmap``-style ``in_axes`` prefix.

    ``in_axes`` entries are 0 (batched along the leading axis) or None (shared). Batched
    0-d leaves are broadcast to shape (N,); every other batched leaf must have a leading
    axis of length N. N is None when no batched leaf has an axis (nothing to batch).

    Raises:
        ValueError: when the batched leaves disagree on N, or an axis is neither 0 nor None.
    """

    mask = batch_mask(tree, in_axes)
    batched = eqx.filter(tree, mask)
    shared = eqx.filter(tree, mask, inverse=True)
    sizes = {int(np.shape(x)[0]) for x in jtu.tree_leaves(batched) if np.ndim(x) >= 1}
    if len(sizes) > 1:
        raise ValueError(
            f"batched inputs must share one leading axis length N; got lengths {sorted(sizes)}"
        )
    n = sizes.pop() if sizes else None
    if n is None:
        return batched, shared, None

    def bcast(x):
        if isinstance(x, Grid):  # lazy rows, computed chunk by chunk
            return x
        # traced leaves (under jax.grad of a corridor) stay traced; the rest go to numpy
        xp = jnp if isinstance(x, jax.core.Tracer) else np
        x = xp.asarray(x)
        return xp.broadcast_to(x, (n,)) if x.ndim == 0 else x

    return jtu.tree_map(bcast, batched), shared, n


# -- kernels -------------------------------------------------------------------------------


def _local(fn, shared, xs, batch_size):
    def one(x):
        return fn(*eqx.combine(x, shared))

    return jax.lax.map(one, xs, batch_size=batch_size)


@eqx.filter_jit
def _kernel(fn, shared, xs, batch_size: int):
    return _local(fn, shared, xs, batch_size)


def _per_device(fn, shared, xs, batch_size: int, devices) -> PyTree:
    # one contiguous slice of the call per device, each run by the single-device _kernel
    # on its device (its inputs committed there) from its own host thread: the devices
    # compile and run side by side, and each row meets the program a one-device sweep
    # runs (bit-identical results)
    n_dev = len(devices)
    rows = jtu.tree_leaves(xs)[0].shape[0] // n_dev
    # the function's and the shared inputs' arrays go to each device too (an array a user
    # committed to one device would otherwise clash with the others)
    arrays, static = eqx.partition((fn, shared), eqx.is_array)

    def one(d):
        part = jtu.tree_map(lambda x: x[d * rows : (d + 1) * rows], xs)
        part = jax.device_put(part, devices[d])
        fn_d, shared_d = eqx.combine(jax.device_put(arrays, devices[d]), static)
        out = _kernel(fn_d, shared_d, part, batch_size)
        return [np.asarray(a) for a in jtu.tree_leaves(out)], jtu.tree_structure(out)

    with ThreadPoolExecutor(n_dev) as pool:
        parts = list(pool.map(one, range(n_dev)))
    leaves = [np.concatenate(col) for col in zip(*(p[0] for p in parts), strict=True)]
    return jtu.tree_unflatten(parts[0][1], leaves)


# -- the sweep -----------------------------------------------------------------------------


def sweep(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    *,
    in_axes: PyTree = (None, None, 0),
    fn: Callable | None = None,
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    batch_size: int = 128,
    chunks_per_call: int = 8,
    devices: Sequence[jax.Device] | None = None,
    progress: bool | None = None,
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    exit_altitude: Float[ArrayLike, ""] | None = None,
    interface_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    first_pass_steps: int | None = DEFAULT_FIRST_PASS_STEPS,
    grid: Mapping[str, ArrayLike] | None = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    chunk_size: int | None = None,
    format: str = "npz",
    **option_kwargs,
) -> SweepResult | SweepRun:
    """Evaluate metrics (or ``fn``) over a batch of entry states and vehicles.

    Arguments:
        planet, vehicle, entry: the inputs. Leaves selected by ``in_axes`` carry a leading
            batch axis of length N (0-d ones are broadcast), for example an
            :class:`EntryState` of arrays of shape (N,) or a vehicle whose
            ``area_over_mass`` and ``aero.lift`` have shape (N,). An
            :class:`~jaxentry.EntryState3D` sweeps the 3-DOF model (diffrax path).
        in_axes: ``jax.vmap``-style prefix tree over ``(planet, vehicle, entry)`` with
            entries 0 (batched) or None (shared). Default: only the entry state batched.
            Example: ``(None, 0, 0)`` batches every leaf of the vehicle and the entry.
        fn: per-trajectory function ``fn(planet, vehicle, entry) -> pytree of arrays``
            (default: :func:`jaxentry.metrics` with the keywords below). Pass the same
            object between calls to reuse its compilation.
        bank: the 3-DOF model's bank angle [rad] or bank schedule, shared by the batch
            (as for :func:`~jaxentry.metrics`); only for an ``EntryState3D``. For a
            batched bank, pass ``fn`` (e.g. ``jax.vmap`` over a bank parameter inside
            it).
        batch_size: trajectories vmapped together (``jax.lax.map`` batch size).
        chunks_per_call: batches per compiled call and device; a call holds
            ``batch_size * chunks_per_call * n_devices`` trajectories and bounds memory.
            A smaller batch (or the last call's remainder) runs in the fewest batches
            per device that hold it, rounded up to a power of two (each such size is
            compiled once).
        devices: devices to share the calls over, each running the same single-device
            program on its slice (default: all of ``jax.devices()``); the results are
            bit-identical whatever the devices.
        progress: report progress on stderr: a note while the first call compiles,
            then a bar (tqdm's, where installed) whose rate and ETA are measured after
            compilation. Default: when there is more than one call and stderr is a
            terminal.
        limits, options: a :class:`~jaxentry.Limits` and a :class:`~jaxentry.SolverOptions`
            for :func:`jaxentry.metrics`, or their fields as keywords
            (``floor_altitude``, ``exit_altitude``, ``interface_altitude``, ``min_speed``,
            ``max_time``; ``rtol``, ``max_steps``, ...). Not allowed with ``fn``.
        first_pass_steps: per-segment step budget of a first pass over every element
            (default 2048); the elements that end it at the budget (``MAX_STEPS``) run
            again from scratch with the full ``max_steps``, compacted
            into chunks of their own (each in its first-pass lane), so that they no longer
            hold up the chunks of fast elements. The outputs are those of one full-budget
            pass, bit for bit; ``.two_pass`` counts the second pass's work. ``None``: one
            pass. Applies to the default metrics and to an ``fn`` that is an equinox
            Module implementing :class:`jaxentry.studies._stragglers.StepBudget` (others
            run one pass).
        grid: name -> 1-D values: sweep every combination of the named scalar inputs
            (``"entry.speed"``, ``"vehicle.area_over_mass"``, ...; C order, the last axis
            fastest) instead of batched arrays. The grid is never built in memory: each
            call computes its rows (:class:`~jaxentry.Grid`). ``to_xarray()`` of the
            result is shaped by it.
        out: a directory: stream the results there, one file per chunk, written
            atomically as soon as it is computed (memory stays flat whatever N), and
            return a :class:`SweepRun`. See the guide "Large runs".
        resume: with ``out``: keep the chunks already written by an earlier run with the
            same arguments and compute only the rest (bit-identical to an uninterrupted
            run). False: a directory holding a run is refused.
        chunk_size: rows per chunk (a multiple of ``batch_size``; default one compiled
            call) for ``out`` and for several processes.
        format: the chunk files: ``"npz"`` (default) or ``"parquet"`` (``store`` extra).

    Under ``jax.distributed`` (several processes, each running the same call), the chunks
    are shared out round robin, each process on its local devices; the results are
    gathered to every process, or, with ``out``, written by their process.

    Returns:
        :class:`SweepResult` with host numpy arrays, ``.columns()``, ``.rows()`` and
        ``.to_csv(path)``; with ``out``, a :class:`SweepRun` (counts of trajectories
        computed, resumed and failed; ``.load()`` for the :class:`SweepResult`). Every
        trajectory has its own status; a failing or non-finite one does not change the
        others.

    Raises:
        ValueError: for inconsistent batch shapes, bad options, a bad ``grid`` name or
            ``chunk_size``, or an ``out`` that holds a different run.
        FileExistsError: ``out`` holds a run and ``resume`` is False.
    """
    t_start = time.perf_counter()
    if not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be an int >= 1; got {batch_size!r}")
    if not isinstance(chunks_per_call, int) or chunks_per_call < 1:
        raise ValueError(f"chunks_per_call must be an int >= 1; got {chunks_per_call!r}")
    limit_keywords = dict(
        floor_altitude=floor_altitude, exit_altitude=exit_altitude,
        interface_altitude=interface_altitude, min_speed=min_speed, max_time=max_time,
    )  # fmt: skip
    if fn is None:
        lim = resolve_limits(limits, limit_keywords, "sweep")
        opts = resolve_options(options, option_kwargs, "sweep")
        state_model(entry, bank, opts, planet.atmosphere)  # the model's checks, up front
        fn = MetricsFn(lim, opts, bank=bank)
    elif (
        bank is not None
        or limits is not None
        or options is not None
        or option_kwargs
        or any(v is not None for v in limit_keywords.values())
    ):
        raise ValueError("sweep: bank, limits and options are for the default metrics; with "
                         "fn, give them to fn itself")  # fmt: skip
    elif not isinstance(fn, eqx.Module):
        fn = _Static(fn)
    if out is None and (resume or chunk_size is not None and layout()[1] == 1):
        raise ValueError("resume and chunk_size are for a streamed sweep: give out= (a "
                         "directory)")  # fmt: skip
    grid_axes = None
    if grid is not None:
        fn, grid_axes = _gridded(fn, grid, planet, vehicle, entry, in_axes)
        entry, in_axes = grid_axes, (None, None, 0)
    batched, shared, n = split_batch((planet, vehicle, entry), in_axes)
    if n is None:
        raise ValueError("nothing to sweep: no batched leaf has a leading axis (see in_axes)")
    index, count = layout()
    if devices is None:
        devices = jax.local_devices() if count > 1 else jax.devices()
    devices = list(devices)
    calls = _Calls(shared, batch_size, chunks_per_call, devices)
    n_calls = -(-n // calls.per_call)  # of the first pass
    show = progress if progress is not None else (n_calls > 1 and sys.stderr.isatty())
    budget = OptionsBudget(fn) if isinstance(fn, MetricsFn) else budget_of(fn)
    if out is None and count == 1:
        calls.bar = Progress(n, bool(show))
        host_out, treedef, two_pass = run_passes(
            calls, fn, budget, batched, n, first_pass_steps, batch_size
        )
        outputs = jtu.tree_unflatten(treedef, host_out)
        return SweepResult(outputs, batched, n, time.perf_counter() - t_start,
                           two_pass=two_pass, grid=grid_axes)  # fmt: skip
    chunk_size = check_chunk_size(chunk_size, batch_size, calls.per_call)
    job = ChunkJob(calls, fn, budget, batched, shared, n, chunk_size, first_pass_steps,
                   batch_size, bool(show))  # fmt: skip
    if out is None:  # several processes, results gathered in memory
        leaves, treedef, two_pass = job.gather(index, count)
        outputs = jtu.tree_unflatten(treedef, leaves)
        return SweepResult(outputs, batched, n, time.perf_counter() - t_start,
                           two_pass=two_pass, grid=grid_axes)  # fmt: skip
    return job.stream(out, resume=resume, format=format, index=index, count=count,
                      t_start=t_start, grid=grid_axes)  # fmt: skip


def _gridded(fn, grid, planet, vehicle, entry, in_axes):
    if split_batch((planet, vehicle, entry), in_axes)[2] is not None:
        raise ValueError("grid: the inputs must be scalars (every batched value goes in the "
                         "grid, name -> values)")  # fmt: skip
    return grid_point(fn, grid, planet, vehicle, entry)


class _Calls:
    """Fixed-size compiled calls over a batched pytree (the sweep's inner loop).

    ``calls(fn, part, m, compact)`` evaluates ``fn`` over the m elements of ``part`` in
    calls of ``batch_size * chunks_per_call * n_devices`` (the second pass of a two-pass
    sweep, ``compact``, in calls of one chunk per device, so its few elements fill whole
    chunks; a last call with fewer rows in the fewest chunks per device that hold them,
    rounded up to a power of two) and returns (host output leaves, treedef, lanes run). ``bar`` (a
    :class:`Progress`) is told the finished count plus ``offset``.
    """

    def __init__(self, shared, batch_size: int, chunks_per_call: int, devices):
        self.shared, self.batch_size, self.devices = shared, batch_size, devices
        self.n_dev = len(devices)
        self.per_call = batch_size * chunks_per_call * self.n_dev
        self.bar: Progress | None = None
        self.offset = 0

    def __call__(self, fn_, part, m, compact):
        step = self.batch_size * self.n_dev  # one chunk per device
        size = step if compact else self.per_call
        host_out, treedef, lanes = None, None, 0
        for c in range(-(-m // size)):
            lo, hi = c * size, min((c + 1) * size, m)
            # a last (or only) call with fewer rows runs the fewest chunks per device that
            # hold them, rounded up to a power of two: at most four more programs to compile
            # (chunks_per_call 8), and a 256-row sweep no longer computes 1024 padded rows
            call = min(size, step * (1 << (-(-(hi - lo) // step) - 1).bit_length()))
            lanes += call
            xs = jtu.tree_map(functools.partial(_padded, lo=lo, hi=hi, size=call), part)
            if self.n_dev == 1:
                xs = jtu.tree_map(jnp.asarray, xs)
                out = compiled_call(_kernel, fn_, self.shared, xs, self.batch_size)
            else:
                out = _per_device(fn_, self.shared, xs, self.batch_size, self.devices)
            leaves, treedef = jtu.tree_flatten(out)
            leaves = [np.asarray(a)[: hi - lo] for a in leaves]
            if host_out is None:
                host_out = [np.empty((m,) + a.shape[1:], a.dtype) for a in leaves]
            for dst, src in zip(host_out, leaves, strict=True):
                dst[lo:hi] = src
            if not compact and self.bar is not None:
                self.bar.update(self.offset + hi)
        return host_out, treedef, lanes


def _padded(x, lo: int, hi: int, size: int) -> np.ndarray:
    part = np.asarray(x[lo:hi])
    if part.shape[0] == size:
        return part
    pad = np.broadcast_to(np.asarray(x[:1]), (size - part.shape[0],) + part.shape[1:])
    return np.concatenate([part, pad], axis=0)
