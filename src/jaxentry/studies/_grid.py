"""Gridded sweeps without the grid in memory: the product of named input axes.

``sweep(planet, vehicle, entry, grid={"entry.speed": v, "entry.flight_path_angle": g})``
evaluates every combination of the axes' values (C order: the last axis fastest, as
``np.meshgrid(..., indexing="ij")`` then ``ravel()``). The batch is a :class:`Grid`, a
lazy (N, k) array whose rows are computed from their index when a chunk needs them, so a
sweep of 1e7 or 1e9 trajectories holds only the axes and one chunk in memory; each row is
set into the named inputs by :class:`GridPoint` (the parameter names of
:func:`jaxentry.sensitivities`: ``"entry.speed"``, ``"vehicle.area_over_mass"``,
``"vehicle.aero.lift[2]"``, ...).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from typing import Any

import equinox as eqx
import numpy as np
from jaxtyping import ArrayLike

from ._sensitivity import get_parameter, set_parameters
from ._stragglers import OptionsBudget, StepBudget, budget_of

__all__ = ["Grid", "GridPoint", "grid_point"]


class Grid:
    """Rows ``[start, stop)`` of the product of named axes, a lazy (m, k) float array.

    Arguments:
        axes: name -> 1-D values (k axes, in order; the last varies fastest).
        start, stop: the rows of the product this view holds (default: all of them).

    Row ``i`` holds, for every axis, the value at ``np.unravel_index(start + i, shape)``.
    Indexing with an int, a slice or an integer array computes those rows only.
    """

    def __init__(
        self, axes: Mapping[str, ArrayLike], start: int = 0, stop: int | None = None
    ) -> None:
        if not axes:
            raise ValueError("grid: give at least one axis, name -> 1-D values")
        self.names = tuple(axes)
        self.axes = tuple(np.asarray(v, np.float64).reshape(-1) for v in axes.values())
        for name, a in zip(self.names, self.axes, strict=True):
            if a.size == 0:
                raise ValueError(f"grid: axis {name!r} has no values")
        self.grid_shape = tuple(a.size for a in self.axes)
        total = int(np.prod(self.grid_shape, dtype=np.int64))
        self.start = int(start)
        self.stop = total if stop is None else int(stop)
        if not 0 <= self.start <= self.stop <= total:
            raise ValueError(f"grid rows [{start}, {stop}) outside [0, {total})")
        self.shape = (self.stop - self.start, len(self.axes))
        self.ndim = 2
        self.dtype = np.dtype(np.float64)

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    def __len__(self) -> int:
        return self.shape[0]

    def coords(self) -> dict[str, np.ndarray]:
        """The axes, name -> values (for :meth:`SweepResult.to_xarray`)."""
        return dict(zip(self.names, self.axes, strict=True))

    def rows(self, lo: int, hi: int) -> Grid:
        """The view of this view's rows ``[lo, hi)``."""
        lo, hi, _ = slice(lo, hi).indices(len(self))
        return Grid(self.coords(), self.start + lo, self.start + max(hi, lo))

    def __getitem__(self, index) -> np.ndarray:
        if isinstance(index, slice):
            lo, hi, step = index.indices(len(self))
            idx = np.arange(lo, hi, step, dtype=np.int64)
        else:
            idx = np.asarray(index, dtype=np.int64)
            if np.any((idx < -len(self)) | (idx >= len(self))):
                raise IndexError(f"grid row out of range for {len(self)} rows")
            idx = np.where(idx < 0, idx + len(self), idx)
        flat = idx.reshape(-1) + self.start
        parts = np.unravel_index(flat, self.grid_shape)
        out = np.stack([a[p] for a, p in zip(self.axes, parts, strict=True)], axis=-1)
        return out.reshape(idx.shape + (len(self.axes),))

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        out = self[:]
        return out if dtype is None else out.astype(dtype)

    def fingerprint_bytes(self) -> bytes:
        """What identifies the grid (for a streamed sweep's manifest)."""
        h = hashlib.sha256(repr((self.names, self.start, self.stop)).encode())
        for a in self.axes:
            h.update(a.tobytes())
        return h.digest()

    def __repr__(self) -> str:
        axes = ", ".join(f"{n}: {a.size}" for n, a in zip(self.names, self.axes, strict=True))
        return f"Grid({axes}; rows {self.start}..{self.stop})"


class GridPoint(eqx.Module):
    """``(planet, vehicle, row) -> fn(planet, vehicle, entry)`` with the row's values set
    into the named inputs of ``(planet, vehicle, self.entry)``.

    A :class:`~jaxentry.studies._stragglers.StepBudget` when ``fn`` is one (the default
    metrics are), so a gridded sweep runs in two passes as an ungridded one does.
    """

    fn: Callable
    names: tuple[str, ...] = eqx.field(static=True)
    entry: Any

    def __call__(self, planet, vehicle, row):
        planet, vehicle, entry, _ = set_parameters(
            (planet, vehicle, self.entry, None), self.names, row
        )
        return self.fn(planet, vehicle, entry)

    def _inner(self) -> StepBudget | None:
        from ._sweep import MetricsFn  # noqa: PLC0415

        return OptionsBudget(self.fn) if isinstance(self.fn, MetricsFn) else budget_of(self.fn)

    @property
    def max_steps(self) -> int:
        inner = self._inner()
        return 0 if inner is None else inner.max_steps

    def with_max_steps(self, max_steps: int) -> GridPoint:
        inner = self._inner()
        return GridPoint(inner.with_max_steps(max_steps), self.names, self.entry)

    def over_budget(self, outputs) -> np.ndarray:
        return self._inner().over_budget(outputs)


def grid_point(fn: Callable, axes: Mapping[str, ArrayLike], planet, vehicle, entry):
    """Check ``axes``' names against the inputs and return (:class:`GridPoint`, :class:`Grid`).

    Raises:
        ValueError: an axis names no scalar input of ``(planet, vehicle, entry)``.
    """
    grid = Grid(axes)
    for name in grid.names:
        if not name.startswith(("planet.", "vehicle.", "entry.")):
            raise ValueError(
                f"grid: axis {name!r} must name an input as 'planet.<field>', "
                "'vehicle.<field>' or 'entry.<field>' (e.g. 'entry.speed')"
            )
        try:
            value = get_parameter((planet, vehicle, entry, None), name)
        except (AttributeError, ValueError, TypeError, IndexError) as err:
            raise ValueError(f"grid: axis {name!r} names no scalar input: {err}") from err
        if np.ndim(value) != 0:
            raise ValueError(f"grid: axis {name!r} must name a scalar input")
    return GridPoint(fn, grid.names, entry), grid
