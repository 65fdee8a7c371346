"""The results of a sweep, on the host: columns, rows, CSV, pandas and xarray."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from typing import Any

import equinox as eqx
import jax.tree_util as jtu
import numpy as np
from jaxtyping import ArrayLike

from ..core._display import code_names, to_pandas
from ..core._status import Outcome, Status
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..solvers._metrics_result import Metrics
from ._grid import Grid

__all__ = ["SweepResult", "leaf_names"]


def leaf_names(tree, prefix: str) -> list[tuple[str, Any]]:
    out = []
    for path, leaf in jtu.tree_flatten_with_path(tree)[0]:
        name = prefix + jtu.keystr(path, simple=True, separator=".")
        out.append((name, leaf))
    return out


class SweepResult:
    """Results of :func:`sweep`, on the host.

    Attributes:
        outputs: the per-trajectory function's output pytree (a :class:`Metrics` by
            default) with numpy leaves of leading length N.
        inputs: the batched inputs (planet, vehicle, entry) as a pytree with numpy leaves of
            leading length N (shared leaves are None).
        n: number of trajectories.
        seconds: wall time of the sweep (compilation included).
        two_pass: :class:`~jaxentry.studies._stragglers.TwoPass` (the first pass's budget,
            the elements re-run with the full budget and the lanes that took), or None
            for a single pass.
        grid: for a gridded sweep (``sweep(..., grid=)``), the :class:`Grid` of its rows
            (then ``inputs`` is ``(None, None, grid)``); else None.
    """

    def __init__(self, outputs, inputs, n: int, seconds: float, two_pass=None, grid=None):
        self.outputs = outputs
        self.inputs = inputs
        self.n = n
        self.seconds = seconds
        self.two_pass = two_pass
        self.grid = grid

    def columns(self) -> dict[str, np.ndarray]:
        """Named 1-D columns: every batched scalar input, then every scalar output."""
        cols: dict[str, np.ndarray] = {}
        planet, vehicle, entry = self.inputs
        if isinstance(entry, Grid):
            rows = entry[:]
            for j, name in enumerate(entry.names):
                cols[name] = rows[:, j]
            if "entry.flight_path_angle" in cols:
                cols["entry.flight_path_angle_deg"] = np.rad2deg(cols["entry.flight_path_angle"])
            entry = None
        for prefix, tree in (("planet.", planet), ("vehicle.", vehicle), ("entry.", entry)):
            for name, leaf in leaf_names(tree, prefix):
                if np.ndim(leaf) == 1:
                    cols[name] = np.asarray(leaf)
        if isinstance(entry, (EntryState, EntryState3D)) and np.ndim(entry.flight_path_angle) == 1:
            cols["entry.flight_path_angle_deg"] = np.rad2deg(entry.flight_path_angle)
        out = self.outputs
        if isinstance(out, eqx.Module):
            items = [(k, v) for k, v in vars(out).items()]
        else:
            items = leaf_names(out, "")
        for name, leaf in items:
            if leaf is not None and np.ndim(leaf) == 1:
                cols[name] = np.asarray(leaf)
        if "status" in cols:
            cols["status_name"] = code_names(cols["status"], Status).astype(str)
        if "outcome" in cols and isinstance(out, Metrics):
            cols["outcome_name"] = code_names(cols["outcome"], Outcome).astype(str)
        return cols

    def rows(self) -> list[dict]:
        """One dict per trajectory (for :func:`jaxentry.cli._output.render`)."""
        cols = self.columns()
        keys = list(cols)
        return [{k: cols[k][i].item() for k in keys} for i in range(self.n)]

    def to_pandas(self):
        """:meth:`columns` as a ``pandas.DataFrame``, one row per trajectory (``tables``)."""
        return to_pandas(self.columns())

    def to_xarray(self, grid: Mapping[str, ArrayLike] | None = None):
        """:meth:`columns` as an ``xarray.Dataset`` (needs the ``tables`` extra).

        Arguments:
            grid: for a gridded sweep, the grid's axes in order, name -> 1-D coordinate
                values, with the batch laid out in C order (the last axis fastest: what
                ``np.meshgrid(a, b, indexing="ij")`` then ``ravel()`` gives). Their sizes'
                product must be ``n``. Default: the axes of ``sweep(..., grid=)`` for a
                sweep made with one, else one ``trajectory`` dimension.

        Returns:
            A Dataset with one variable per column, shaped by ``grid``.

        Raises:
            ValueError: if the grid's sizes do not multiply to ``n``.
        """
        try:
            import xarray as xr
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise ImportError(
                'to_xarray() needs xarray, which is not installed: pip install "jaxentry[tables]"'
            ) from err
        if grid is None and self.grid is not None and len(self.grid) == self.n:
            grid = self.grid.coords()
        if grid is None:
            grid = {"trajectory": np.arange(self.n)}
        axes = {k: np.asarray(v).reshape(-1) for k, v in grid.items()}
        shape = tuple(a.size for a in axes.values())
        if int(np.prod(shape, dtype=int)) != self.n:
            raise ValueError(
                f"grid: the sizes {dict(zip(axes, shape, strict=True))} multiply to "
                f"{int(np.prod(shape, dtype=int))}, not to the sweep's n = {self.n}"
            )
        dims = tuple(axes)
        data = {
            k: (dims, np.asarray(v).reshape(shape))
            for k, v in self.columns().items()
            if k not in axes  # a gridded input is its coordinate
        }
        return xr.Dataset(data, coords=axes)

    def to_csv(self, path) -> None:
        """Write :meth:`columns` as CSV (one row per trajectory), streaming."""
        cols = self.columns()
        keys = list(cols)
        with open(path, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(keys)
            for i in range(self.n):
                w.writerow([_cell(cols[k][i]) for k in keys])

    def __repr__(self) -> str:
        st = getattr(self.outputs, "status", None)
        extra = ""
        if st is not None:
            codes, counts = np.unique(np.asarray(st), return_counts=True)
            extra = "; " + ", ".join(
                f"{name}: {k}" for name, k in zip(code_names(codes, Status), counts, strict=True)
            )
        return f"SweepResult({self.n} trajectories in {self.seconds:.2f} s{extra})"


def _cell(x):
    if isinstance(x, np.floating | float):
        return repr(float(x))
    if isinstance(x, np.generic):
        return x.item()
    return x
