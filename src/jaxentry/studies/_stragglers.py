"""Heterogeneous batches: a first pass with a small step budget, then the stragglers.

Under ``vmap`` every segment solve of a chunk loops until its slowest lane stops, so one
element that needs the whole step budget (a stiff or extreme entry: 16,384 steps in one
segment) costs its chunk as much as if every lane needed it. :func:`run_passes` bounds that:

1. **First pass**: every element with a per-segment step budget ``first_pass_steps``
   (default :data:`DEFAULT_FIRST_PASS_STEPS`), otherwise the same options.
2. **Second pass**: the elements that ended that pass at the budget (status
   ``MAX_STEPS``) are gathered, compacted into whole chunks of their own (each in its
   first-pass lane, :func:`lane_layout`) and run again **from scratch** with the full
   budget; their results are written back in place.

Every other element's first-pass result is its full-budget result: a solve that ends before
the budget takes the same steps, whatever the budget. Only the budget differs between the
passes, so the outputs are those of one full-budget pass (the tests check it bit for bit),
and the work of the second pass is counted in :class:`TwoPass`. (A lane stopped by its
budget is ``MAX_STEPS`` whatever its neighbours: diffrax's vmapped event path may leave it a
non-finite last state when another lane had an event, which once made it ``NONFINITE``.)

A per-trajectory function takes part through the :class:`StepBudget` protocol (the
default metrics and :func:`jaxentry.monte_carlo` do); any other ``fn`` runs in one pass.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import jax.tree_util as jtu
import numpy as np

from ..core._status import Status

__all__ = [
    "DEFAULT_FIRST_PASS_STEPS",
    "BUDGET_STATUSES",
    "StepBudget",
    "OptionsBudget",
    "TwoPass",
    "check_first_pass_steps",
    "lane_layout",
    "run_passes",
]

#: Default per-segment step budget of a sweep's first pass. Measured on random Earth entries
#: (``benchmarks/results/heterogeneous_profile.md``): at the default tolerances the longest
#: segment of a plausible entry takes at most ~1,200 steps (99 % under 950), so that none
#: is re-run, while extreme ones (1,000 km/s, area over mass 1,000 m^2/kg) run the whole
#: 16,384-step budget and are isolated (``benchmarks/results/heterogeneous.json``).
DEFAULT_FIRST_PASS_STEPS = 2048

#: Statuses with which an element may end a pass because of its step budget.
BUDGET_STATUSES = (int(Status.MAX_STEPS),)


@runtime_checkable
class StepBudget(Protocol):
    """How a per-trajectory function runs with a smaller per-segment step budget.

    ``max_steps`` is its full budget; ``with_max_steps(k)`` the same function (same options
    otherwise) with budget ``k``; ``over_budget(outputs)`` takes host outputs of leading
    length m and says, per element, whether it may have ended because of its budget.
    """

    @property
    def max_steps(self) -> int: ...

    def with_max_steps(self, max_steps: int) -> Callable: ...

    def over_budget(self, outputs: Any) -> np.ndarray: ...


def with_static(module: Any, **changes) -> Any:
    """A shallow copy of a frozen module with static fields replaced (no ``__init__``)."""
    new = copy.copy(module)
    for name, value in changes.items():
        object.__setattr__(new, name, value)
    return new


def _by_status(outputs) -> np.ndarray:
    return np.isin(np.asarray(outputs.status), BUDGET_STATUSES)


@dataclasses.dataclass(frozen=True)
class OptionsBudget:
    """:class:`StepBudget` of a module whose static options (a dataclass with a
    ``max_steps`` field, at the attribute path ``path``) set its budget.

    ``over`` maps host outputs to the per-element mask of elements that may have ended
    because of the budget; by default ``outputs.status`` in :data:`BUDGET_STATUSES`.
    """

    fn: Any
    path: tuple[str, ...] = ("options",)
    over: Callable[[Any], np.ndarray] = _by_status

    @property
    def max_steps(self) -> int:
        return int(self._get(self.fn, self.path).max_steps)

    def with_max_steps(self, max_steps: int) -> Any:
        opts = dataclasses.replace(self._get(self.fn, self.path), max_steps=max_steps)
        return self._set(self.fn, self.path, opts)

    def over_budget(self, outputs) -> np.ndarray:
        return np.asarray(self.over(outputs), bool)

    @staticmethod
    def _get(obj, path):
        for name in path:
            obj = getattr(obj, name)
        return obj

    @classmethod
    def _set(cls, obj, path, value):
        if len(path) == 1:
            return with_static(obj, **{path[0]: value})
        inner = cls._set(getattr(obj, path[0]), path[1:], value)
        return with_static(obj, **{path[0]: inner})


@dataclasses.dataclass(frozen=True)
class TwoPass:
    """Counted work of a two-pass sweep.

    Attributes:
        first_pass_steps: the first pass's per-segment step budget.
        max_steps: the full budget of the second pass.
        n: elements of the sweep (every one ran in the first pass).
        rerun: indices of the elements run again with the full budget.
        rerun_lanes: lanes the second pass ran: whole chunks of ``batch_size`` in which
            every element keeps its first-pass lane (see :func:`lane_layout`), so at least
            ``rerun.size`` rounded up to a chunk, more where two share a lane; rounded up
            to whole calls of ``batch_size * n_devices``.
    """

    first_pass_steps: int
    max_steps: int
    n: int
    rerun: np.ndarray
    rerun_lanes: int

    @property
    def n_rerun(self) -> int:
        return int(self.rerun.size)

    def __repr__(self) -> str:
        return (
            f"TwoPass(first_pass_steps={self.first_pass_steps}, max_steps={self.max_steps}: "
            f"{self.n_rerun} of {self.n} re-run in {self.rerun_lanes} lanes)"
        )


def check_first_pass_steps(first_pass_steps) -> None:
    if first_pass_steps is None:
        return
    if (
        isinstance(first_pass_steps, bool)
        or not isinstance(first_pass_steps, int)
        or first_pass_steps < 16
    ):
        raise ValueError(
            f"first_pass_steps must be None (one pass) or an int >= 16; got {first_pass_steps!r}"
        )


def budget_of(fn) -> StepBudget | None:
    """``fn`` itself if it implements :class:`StepBudget`, else None (one pass)."""
    return fn if isinstance(fn, StepBudget) else None


def lane_layout(rerun: np.ndarray, lanes: int) -> tuple[np.ndarray, np.ndarray]:
    """Second-pass layout that keeps every element in its first-pass lane.

    Element ``i`` ran in lane ``i % lanes`` of its chunk (sweeps cut the batch into chunks
    of ``lanes`` from the start). The last bits of a lane's result may depend on its
    position in the vmapped chunk (XLA vectorises lanes in groups; on CPU the last lanes of
    a chunk can take another code path), so the second pass puts each element in the same
    lane again: chunk ``k`` holds, in lane ``j``, the k-th re-run element of lane ``j``.
    Empty lanes repeat an element of the same chunk (no extra work: a chunk costs its
    slowest lane). Returns (gather index of length ``K * lanes``, its real positions).
    """
    lane = rerun % lanes
    rank = np.zeros(rerun.size, int)  # how many re-run elements of its lane come before
    for j in np.unique(lane):
        at = np.flatnonzero(lane == j)
        rank[at] = np.arange(at.size)
    k = int(rank.max()) + 1 if rerun.size else 0
    gather = np.repeat([rerun[rank == c][0] for c in range(k)], lanes).astype(int)
    slot = rank * lanes + lane
    gather[slot] = rerun
    return gather, slot


RunCalls = Callable[[Any, Any, int, bool], tuple[list, Any, int]]


def run_passes(
    run: RunCalls,
    fn: Callable,
    budget: StepBudget | None,
    batched: Any,
    n: int,
    first_pass_steps: int | None,
    lanes: int,
) -> tuple[list, Any, TwoPass | None]:
    """Run ``fn`` over the ``n`` batched elements, in two passes where ``budget`` allows.

    ``run(fn, part, m, compact)`` evaluates ``fn`` over the m elements of the batched
    pytree ``part`` in chunks of ``lanes`` vmapped elements, and returns (host output
    leaves of leading length m, treedef, lanes run); ``compact`` asks for the second
    pass's calls (one chunk per device). Returns (output leaves, treedef,
    :class:`TwoPass` or None for a single pass).
    """
    check_first_pass_steps(first_pass_steps)
    if budget is None or first_pass_steps is None or first_pass_steps >= budget.max_steps:
        leaves, treedef, _ = run(fn, batched, n, False)
        return leaves, treedef, None
    fast = budget.with_max_steps(first_pass_steps)
    leaves, treedef, _ = run(fast, batched, n, False)
    over = np.asarray(budget.over_budget(jtu.tree_unflatten(treedef, leaves)), bool)
    if over.shape != (n,):
        raise ValueError(f"over_budget must give one bool per element, shape ({n},)")
    redo = np.flatnonzero(over)
    ran = 0
    if redo.size:
        gather, slot = lane_layout(redo, lanes)
        part = jtu.tree_map(lambda x: np.asarray(x)[gather], batched)
        again, _, ran = run(fn, part, int(gather.size), True)
        for dst, src in zip(leaves, again, strict=True):
            dst[redo] = src[slot]
    return leaves, treedef, TwoPass(first_pass_steps, budget.max_steps, n, redo, ran)
