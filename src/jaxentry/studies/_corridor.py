"""Entry and aerocapture corridors: bounds on the entry flight-path angle.

Each bound is a root, in the entry flight-path angle gamma, of a smooth function of the
flight computed by :func:`jaxentry.metrics` (the *residual*, feasible where <= 0):

* entry **overshoot** (shallow bound), flown full lift down: the capture margin (highest
  altitude after the first periapsis, or the exit orbit's Keplerian apoapsis, minus the
  interface altitude). It is negative when captured and, unlike the boolean "captured",
  has a magnitude on either side of the capture boundary (a super-circular entry flown
  lift down jumps there: see the cost below); a skip that re-enters counts as not
  captured (positive margin).
* entry **undershoot** (the limit's bound), flown full lift up: the chosen limit metric
  (peak load factor, peak heat rate or heat load) minus its limit.
* **aerocapture**: the exit orbit's apoapsis altitude minus the target, flown full lift
  down (the shallow, overshoot bound) and full lift up (the steep, undershoot bound).

**Which root.** A residual need not be monotone in gamma: a ballistic entry's peak load
falls as the entry shallows, then rises again just steeper than the capture boundary (a
barely captured flight pulls its peak on a late second descent), and the heat load grows
as the entry shallows up to the capture boundary, then drops for a skip. So each residual
is first scanned on ``scan_points`` equally spaced angles spanning the bracket (both ends
included; one batched ``vmap``, the same points for every element and bound). Neighbouring
points on opposite sides (f > 0 against f <= 0) are a *sign change*; their number is
reported (``Corridor.overshoot_roots``, ``undershoot_roots``). The bound is the sign change
its definition asks for, narrowed inside its grid cell to ``tol_deg`` (``root_find``:
the ITP method by default, or bisection; :mod:`._bracket`). The corridor being the
interval of feasible entry angles adjacent to the overshoot:

* entry overshoot (lift down): the **shallowest captured angle**, the sign change of the
  capture margin nearest the shallow end of the bracket; shallower, up to the shallow end
  (when it skips), no angle is captured.
* entry undershoot for ``load_factor`` and ``heat_rate`` (peaks that grow as the entry
  steepens), lift up: the **steepest angle such that every angle from it to the shallow
  end of the bracket is within the limit**, the sign change nearest the shallow end. No
  angle of [undershoot, overshoot] is over the limit. Where the flights just steeper than
  the capture boundary are over it (the ballistic case above, with a limit between the
  peak load's dip and its rise), the bound is the capture boundary itself: width about 0
  (of either sign, by the tolerances), no feasible corridor adjoins the overshoot, and
  ``undershoot_roots`` > 1 says that a feasible band lies further steep.
* entry undershoot for ``heat_load`` (which grows as the entry shallows, so that its limit
  bounds the corridor from the shallow side), lift up: the **shallowest angle such that
  every angle from the steep end of the bracket to it is within the limit**, the sign
  change nearest the *steep* end (the one nearest the shallow end is the heat load's drop
  at the skip boundary, no limit). The feasible interval is then [steep end, min(this,
  overshoot)]; the field keeps its name, and ``width`` is not a corridor width.
* aerocapture overshoot (lift down): the **shallowest angle at which full lift down brings
  the exit apoapsis down to the target**, the sign change nearest the shallow end.
* aerocapture undershoot (lift up): the **steepest angle such that at every angle from it
  to the shallow end full lift up keeps the exit apoapsis above the target**, the sign
  change nearest the shallow end; steeper, even full lift up leaves the apoapsis below the
  target (or captures the vehicle). Between the two bounds a bank profile between full
  lift down and full lift up reaches the target.

Every bound is reported on the f <= 0 side of its root, within ``tol_deg`` (captured;
within the limit; apoapsis at most the target). Several sign changes keep the status
``FOUND`` (the bound reported is the one asked for; code that checks ``FOUND`` keeps a
valid bound), with the counts and ``Corridor.several_roots`` to tell. The scan resolves
sign changes at least a grid spacing, (shallow - steep) / (scan_points - 1), apart; closer
ones can be missed (narrow the bracket or raise ``scan_points``), so a count is a lower
bound. With one sign change the bound is that of a plain root find of the whole bracket
(to within ``tol_deg``; with ``root_find="bisection"`` and ``scan_points = 2**k + 1``
the grid holds a bisection's points after k halvings, so the two agree to rounding;
``scan_points=2`` is that bisection).

A solve that fails (for example an event root find at a tangency: an apex exactly at the
interface) counts as infeasible (f = +inf), on the grid and in the root find, so the bound
is then the nearest feasible angle that solved normally, within the tolerance of the
failure. Each element costs ``scan_points`` solves, then at most n + 1 solves in its
cell (n = log2(cell / tol_deg), bisection's count): about 6-12 where the residual is
smooth (a peak load), n + 1 where it jumps (a super-circular entry's capture margin
jumps by metres to hundreds of kilometres at the capture boundary) or is so steep that
the solve's error shows (an aerocapture apoapsis, often); a ``vmap`` over a corridor
map runs until its slowest element is done. A bracket without a sign change gives its
own status instead of an error.
Derivatives use the implicit function theorem, d gamma* / d p = -(df/dp) / (df/dgamma) at
the root, with both partials from one reverse-mode pass through the solve (a custom VJP),
so ``jax.grad`` of a bound or of the corridor width with respect to any float of the
planet, the vehicle, the entry altitude and speed, or the limit works (it has no meaning
where the bound sits on a jump of the residual, such as the capture boundary above).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, Int, PyTree

from ..core._display import result_repr, table_columns, to_pandas
from ..core._status import CorridorStatus
from ..core._validate import as_float, check_positive, check_range
from ..equations._problem import EntryProblem
from ..models._aero import LiftSign
from ..models._planet import Planet
from ..models._programs import ConstantSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._flight import fly
from ..solvers._limits import Limits, resolve_limits
from ..solvers._metrics_result import Metrics, require_fast_kernel
from ..solvers._options import SolverOptions, resolve_options
from ..solvers._state_model import ThreeDOF
from ._bracket import bisect_cell, itp_cell
from ._padding import pad_rows, padded_length
from ._processes import gather_chunks, layout
from ._sweep import batch_mask, split_batch

__all__ = ["corridor", "Corridor", "CorridorLimit", "CorridorStatus", "LIMITS", "KINDS"]

KINDS = ("entry", "aerocapture")
ROOT_FINDS = ("itp", "bisection")  # how a bound's grid cell is narrowed


@dataclasses.dataclass(frozen=True)
class CorridorLimit:
    """A limit that bounds an entry corridor: a metric of the flight and its direction.

    Attributes:
        name: for messages and tables.
        metric: ``metric(m: Metrics) -> scalar``, the limited quantity of one flight (a
            module-level function: it is static, part of the compiled kernel's key).
        grows_steeper: True if the metric grows as the entry steepens (peak load, peak
            heat rate): the bound is the sign change nearest the shallow end. False if it
            grows as the entry shallows (heat load): nearest the steep end.
        needs_nose_radius: the metric is a heating output (``vehicle.nose_radius`` or a
            ``vehicle.heating`` model required).
        unit: of the limit value, for documentation (e.g. ``"g"``, ``"W/m^2 in SI"``).
        needs_fast_kernel: the metric reads an output only the fast kernel computes (the
            pressure peaks: ``Metrics.peak_dynamic_pressure``,
            ``peak_stagnation_pressure``); ``corridor`` then refuses ``kernel="diffrax"``
            before compiling, and takes the bound's derivative on the fast kernel too.
    """

    name: str
    metric: Callable[[Metrics], Array]
    grows_steeper: bool = True
    needs_nose_radius: bool = False
    unit: str = ""
    needs_fast_kernel: bool = False


def _peak_load(m: Metrics) -> Array:
    return m.peak_load_factor


def _peak_heat_rate(m: Metrics) -> Array:
    return m.peak_heat_rate


def _heat_load(m: Metrics) -> Array:
    return m.heat_load


def _peak_dynamic_pressure(m: Metrics) -> Array:
    return m.peak_dynamic_pressure


def _peak_stagnation_pressure(m: Metrics) -> Array:
    return m.peak_stagnation_pressure


#: The built-in limits, by name (``corridor(limit="load_factor")`` and the CLI's --limit).
LIMIT_TABLE = {
    c.name: c
    for c in (
        CorridorLimit("load_factor", _peak_load, True, False, "Earth g"),
        CorridorLimit("heat_rate", _peak_heat_rate, True, True, "W/m^2 in SI"),
        CorridorLimit("heat_load", _heat_load, False, True, "J/m^2 in SI"),
        CorridorLimit("dynamic_pressure", _peak_dynamic_pressure, True, False, "Pa in SI", True),
        CorridorLimit(
            "stagnation_pressure", _peak_stagnation_pressure, True, False, "Pa in SI", True
        ),
    )
}
LIMITS = tuple(LIMIT_TABLE)


class Corridor(eqx.Module):
    """Corridor bounds in entry flight-path angle [rad, negative below the horizontal].

    Which root is each bound where the residual changes sign more than once in the
    bracket: see :func:`corridor` (in short, the sign change nearest the shallow end of
    the bracket, except for a ``heat_load`` limit: nearest the steep end).

    Attributes:
        overshoot: the shallow bound (lift down): entry (the shallowest captured angle) or
            aerocapture (the shallowest angle with the exit apoapsis at most the target).
        undershoot: the limit's bound (lift up): entry (the steepest angle with every
            angle from it to the shallow end within the limit; for ``heat_load``, the
            shallowest with every angle from the steep end to it within the limit) or
            aerocapture (the steepest angle with full lift up still reaching the target).
        overshoot_status, undershoot_status: :class:`CorridorStatus`; a bound that was not
            found is NaN.
        overshoot_residual, undershoot_residual: the root function at the bound [its
            units: length for margins and apoapses, the limit's units otherwise]; <= 0.
        overshoot_roots, undershoot_roots: the number of sign changes of the residual
            between neighbouring points of the scan grid (0 with ``NO_SIGN_CHANGE``; more
            than 1: the bound is still the one the definition asks for, but the residual is
            not monotone over the bracket). A lower bound on the true number: sign changes
            closer than the grid spacing can be missed.
    """

    overshoot: Float[Array, "*batch"]
    undershoot: Float[Array, "*batch"]
    overshoot_status: Int[Array, "*batch"]
    undershoot_status: Int[Array, "*batch"]
    overshoot_residual: Float[Array, "*batch"]
    undershoot_residual: Float[Array, "*batch"]
    overshoot_roots: Int[Array, "*batch"]
    undershoot_roots: Int[Array, "*batch"]

    @property
    def width(self) -> Float[Array, "*batch"]:
        """overshoot - undershoot [rad] (positive for an open corridor)."""
        return self.overshoot - self.undershoot

    @property
    def several_roots(self) -> Bool[Array, "*batch"]:
        """Whether either residual changes sign more than once on the scan grid."""
        return (self.overshoot_roots > 1) | (self.undershoot_roots > 1)

    @property
    def overshoot_deg(self) -> Float[Array, "*batch"]:
        """The shallow bound [deg]."""
        return jnp.rad2deg(self.overshoot)

    @property
    def undershoot_deg(self) -> Float[Array, "*batch"]:
        """The limit's bound [deg]."""
        return jnp.rad2deg(self.undershoot)

    @property
    def width_deg(self) -> Float[Array, "*batch"]:
        """overshoot - undershoot [deg]."""
        return jnp.rad2deg(self.width)

    def _degrees(self) -> dict:
        return {
            "overshoot_deg": self.overshoot_deg,
            "undershoot_deg": self.undershoot_deg,
            "width_deg": self.width_deg,
        }

    def __repr__(self) -> str:
        """Bounds in radians and degrees, statuses by name (a summary for large batches)."""
        return result_repr(
            self, vocabularies=_VOCABULARIES, batch_field="overshoot", extra=self._degrees()
        )

    def columns(self) -> dict:
        """Named flat numpy columns, one row per corridor (bounds in rad and deg)."""
        return table_columns(
            self, vocabularies=_VOCABULARIES, batch_field="overshoot", extra=self._degrees()
        )

    def to_pandas(self):
        """A ``pandas.DataFrame``, one row per corridor (needs the ``tables`` extra)."""
        return to_pandas(self.columns())


_VOCABULARIES = {"overshoot_status": CorridorStatus, "undershoot_status": CorridorStatus}


class _Spec(eqx.Module):
    """Static description of a bound problem (the bracket itself is an array leaf)."""

    limit: CorridorLimit = eqx.field(static=True)
    options: SolverOptions = eqx.field(static=True)
    scan_points: int = eqx.field(static=True)
    n_iter: int = eqx.field(static=True)  # halvings of a grid cell
    method: str = eqx.field(static=True, default="itp")  # the cell's root find


class _Bound(eqx.Module):
    """The differentiable inputs of one bound problem."""

    planet: Planet
    vehicle: Vehicle
    altitude: Array
    speed: Array
    frame: tuple | None  # 3-DOF: (longitude, latitude, heading) [rad]; None: planar
    target: Array  # the limit, or the aerocapture apoapsis target [length]
    use_margin: Array  # bool: the capture margin (overshoot, aerocapture) or a limit metric
    aerocapture: Array  # bool: the margin is measured from the target apoapsis
    lift_sign: Array  # +1 lift up, -1 lift down
    limits: Limits  # floor, minimum speed, time limit (the exit and interface: the entry)
    from_steep: Array  # bool: the bound is the sign change nearest the steep end
    lo: Array  # the bracket [rad]: steep end
    hi: Array  # shallow end


def _residual(gamma, b: _Bound, spec: _Spec):
    """The root function of a bound, and whether its solve ended normally."""
    vehicle = eqx.tree_at(lambda v: v.aero, b.vehicle, LiftSign(b.vehicle.aero, b.lift_sign))
    if b.frame is None:
        entry, model = EntryState(b.altitude, b.speed, gamma), None
    else:  # the 3-DOF model, lift in the vertical plane (bank 0; LiftSign turns it down)
        entry = EntryState3D(b.altitude, b.speed, gamma, *b.frame)
        model = ThreeDOF(ConstantSchedule(jnp.zeros_like(gamma)))
    lim = b.limits
    limits = Limits(lim.floor_altitude, b.altitude, b.altitude, lim.min_speed, lim.max_time)
    problem = EntryProblem(b.planet, vehicle, entry)
    m = fly(
        problem,
        limits.resolve(b.planet, entry),
        spec.options,
        stop_at_apex=b.use_margin,
        model=model,
    )
    metric = spec.limit.metric(m)
    offset = jnp.where(b.aerocapture, b.target - b.altitude, 0.0)
    f = jnp.where(b.use_margin, m.capture_margin - offset, metric - b.target)
    return f, m.ok & ~jnp.isnan(f)


def _find_bound(b: _Bound, spec: _Spec):
    """Scan the bracket, pick the sign change the definition asks for, narrow its cell."""
    b = jax.lax.stop_gradient(b)
    n = spec.scan_points
    k = jnp.arange(n)
    # equally spaced, both ends exact: with n = 2**j + 1 these are the points a bisection
    # of the whole bracket reaches after j halvings
    grid = jnp.where(k == n - 1, b.hi, b.lo + (b.hi - b.lo) * (k / (n - 1)))
    f_grid, ok_grid = jax.vmap(lambda g: _residual(g, b, spec))(grid)
    # a failed solve counts as infeasible (f > 0), so that the reported (feasible) end is
    # always a point whose solve ended normally
    f_grid = jnp.where(ok_grid, f_grid, jnp.inf)
    positive = f_grid > 0
    change = positive[1:] != positive[:-1]  # per grid cell
    n_roots = jnp.sum(change)
    cells = jnp.arange(n - 1)
    cell = jnp.where(
        b.from_steep,
        jnp.min(jnp.where(change, cells, n - 2)),
        jnp.max(jnp.where(change, cells, 0)),
    )
    c_positive = positive[cell + 1]

    def fun(x):
        f_x, ok_x = _residual(x, b, spec)
        return jnp.where(ok_x, f_x, jnp.inf)  # a failed solve counts as infeasible

    state = (grid[cell], grid[cell + 1], f_grid[cell], f_grid[cell + 1])
    narrow = bisect_cell if spec.method == "bisection" else itp_cell
    (a, c, f_a, f_c), _ = narrow(fun, state, c_positive, spec.n_iter)
    # report the feasible (f <= 0) end: captured, within the limit, apoapsis <= target
    gamma = jnp.where(c_positive, a, c)
    f = jnp.where(c_positive, f_a, f_c)
    status = jnp.where(
        ~(ok_grid[0] & ok_grid[-1]) | ((n_roots > 0) & ~(f <= 0)),
        CorridorStatus.FAILED,
        jnp.where(n_roots > 0, CorridorStatus.FOUND, CorridorStatus.NO_SIGN_CHANGE),
    )
    found = status == CorridorStatus.FOUND
    return jnp.where(found, gamma, jnp.nan), status, jnp.where(found, f, jnp.nan), n_roots


@eqx.filter_custom_vjp
def _attach(b, gamma, spec):
    """``gamma`` (a root of ``_residual``) with its implicit derivative w.r.t. ``b``."""
    return gamma


@_attach.def_fwd
def _attach_fwd(perturbed, b, gamma, spec):
    return gamma, None


@_attach.def_bwd
def _attach_bwd(residuals, g_out, perturbed, b, gamma, spec):
    del residuals, perturbed

    # the residual's derivative on the diffrax path: the fast kernel's reverse mode gives
    # non-finite derivatives for some leaves of a capture margin stopped at an apex
    # (open work); at the bound the two paths agree to ~1e-9
    # (a limit that needs the fast kernel stays on it: the diffrax path has no pressure
    # peaks)
    kernel = "fast" if spec.limit.needs_fast_kernel else "diffrax"
    spec_d = dataclasses.replace(spec, options=spec.options.replace(kernel=kernel))

    def f(gb):
        return _residual(gb[0], gb[1], spec_d)[0]

    # a bound that was not found (NaN) gets a zero cotangent, not a NaN that would spread
    # through shared leaves of a batch
    found = jnp.isfinite(gamma)
    d_gamma, d_b = eqx.filter_grad(f)((jnp.where(found, gamma, b.lo), b))
    use = found & jnp.isfinite(d_gamma) & (d_gamma != 0)
    scale = jnp.where(use, -g_out / jnp.where(use, d_gamma, 1.0), 0.0)
    return jtu.tree_map(lambda d: jnp.where(use, scale * d, 0.0), d_b)


def _batched(f, inner_axes, n_extra: int):
    """vmap ``f(common, per_bound, *extra)`` over the two bounds, then over the batch.

    ``inner_axes`` is None (no batch) or the batch's ``in_axes`` for (common, per_bound).
    """
    if inner_axes is not None:
        f = jax.vmap(f, in_axes=tuple(inner_axes) + (0,) * n_extra)
    return jax.vmap(f, in_axes=(None, 0) + (0,) * n_extra)


@eqx.filter_jit
def _find_bounds(common, per_bound, spec: _Spec, inner_axes):
    """The scan and root find (no derivatives): its compilation is shared by plain and
    grad calls."""

    def one(c, p):
        return _find_bound(_Bound(*c, *p), spec)

    return _batched(one, inner_axes, 0)(common, per_bound)


@eqx.filter_jit
def _attach_bounds(common, per_bound, gamma, spec: _Spec, inner_axes):
    """The found bounds with their implicit derivatives (identity in the forward pass)."""

    def one(c, p, g):
        return _attach(_Bound(*c, *p), g, spec)

    return _batched(one, inner_axes, 1)(common, per_bound, gamma)


def _solve_bounds(common, per_bound, spec: _Spec, inner_axes):
    # Two compiled calls: the root find sees no tracers of an outer jax.grad (it is run on
    # stopped values, so it reuses the compilation of a plain call), and only the cheap
    # attachment is differentiated, its backward pass being one reverse-mode solve.
    found = _find_shared(
        jax.lax.stop_gradient(common), jax.lax.stop_gradient(per_bound), spec, inner_axes
    )
    gamma, status, resid, roots = found
    return _attach_bounds(common, per_bound, gamma, spec, inner_axes), status, resid, roots


def _find_shared(common, per_bound, spec: _Spec, inner_axes):
    """:func:`_find_bounds`, shared out over the processes of a ``jax.distributed``
    cluster: process ``p`` of ``P`` finds the bounds of the ``p``-th contiguous block of
    the batch, then every process receives all of them (``studies._processes``). With one
    process, traced inputs or fewer elements than processes, every process finds all."""
    index, count = layout()
    n = None
    if inner_axes is not None:
        n = int(np.shape(per_bound[0])[1])
    traced = any(isinstance(x, jax.core.Tracer) for x in jtu.tree_leaves((common, per_bound)))
    size = -(-n // count) if n else 0
    if count == 1 or n is None or (count - 1) * size >= n or traced:
        return _find_bounds(common, per_bound, spec, inner_axes)
    lo, hi = index * size, min((index + 1) * size, n)
    common_axes = inner_axes[0]
    if common_axes is None:
        mine = common
    else:
        mine = jtu.tree_map(lambda a, x: x if a is None else x[lo:hi], common_axes, common,
                            is_leaf=lambda a: a is None)  # fmt: skip
    mine_bound = (per_bound[0][:, lo:hi], *per_bound[1:])
    found = _find_bounds(mine, mine_bound, spec, inner_axes)
    rows = [np.asarray(x).swapaxes(0, 1) for x in found]  # (m, 2): rows lead
    structs = [(r.shape[1:], r.dtype) for r in rows]
    full = gather_chunks({index: rows}, structs, n, size, count)
    return tuple(jnp.asarray(x.swapaxes(0, 1)) for x in full)


def _batch_value(name: str, value, n: int | None):
    """A limit or target: 0-d (shared) or 1-d of the batch length N; returns (value, N)."""
    value = as_float(value)
    if value.ndim > 1:
        raise ValueError(
            f"{name} must be a scalar or a 1-D array (one value per batch element); got "
            f"shape {value.shape}"
        )
    if value.ndim == 1:
        if n is None:
            n = value.shape[0]
        elif value.shape[0] != n:
            raise ValueError(
                f"{name} has length {value.shape[0]}; expected length {n} (the batch length "
                f"N of the batched inputs) or a scalar shared by the batch"
            )
    return value, n


def _frame(latitude, longitude, heading) -> tuple[tuple | None, bool]:
    """The 3-DOF entry point (longitude, latitude, heading) [rad], or None (planar), and
    whether it is batched (any of them 1-D: all three broadcast to that length)."""
    if latitude is None and longitude is None and heading is None:
        return None, False
    lat = as_float(0.0 if latitude is None else latitude)
    lon = as_float(0.0 if longitude is None else longitude)
    head = as_float(np.pi / 2 if heading is None else heading)
    for name, value in (("latitude", lat), ("longitude", lon), ("heading", head)):
        if value.ndim > 1:
            raise ValueError(
                f"{name} must be a scalar [rad] (shared by the batch) or a 1-D array (one "
                f"per element); got shape {value.shape}"
            )
    check_range("latitude", lat, -np.pi / 2, np.pi / 2, lo_open=True, hi_open=True)
    check_range("longitude", lon, -np.inf, np.inf)
    check_range("heading", head, -np.inf, np.inf)
    sizes = {v.shape[0] for v in (lat, lon, head) if v.ndim == 1}
    if len(sizes) > 1:
        raise ValueError(
            f"latitude, longitude and heading given as arrays must share one length; got "
            f"lengths {sorted(sizes)}"
        )
    if not sizes:
        return (lon, lat, head), False
    (n,) = sizes
    return tuple(jnp.broadcast_to(v, (n,)) for v in (lon, lat, head)), True


def corridor(
    planet: Planet,
    vehicle: Vehicle,
    entry_altitude: Float[ArrayLike, "*batch"],
    entry_speed: Float[ArrayLike, "*batch"],
    *,
    kind: str = "entry",
    limit: str | CorridorLimit = "load_factor",
    limit_value: Float[ArrayLike, "*batch"] | None = None,
    target_apoapsis: Float[ArrayLike, "*batch"] | None = None,
    lift_modulation: bool = True,
    bracket_deg: tuple[float, float] = (-40.0, -0.01),
    tol_deg: float = 1e-7,
    scan_points: int = 33,
    root_find: str = "itp",
    in_axes: PyTree = (None, None, 0, 0),
    latitude: Float[ArrayLike, ""] | None = None,
    longitude: Float[ArrayLike, ""] | None = None,
    heading: Float[ArrayLike, ""] | None = None,
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    **option_kwargs,
) -> Corridor:
    """Entry or aerocapture corridor in entry flight-path angle (batched, differentiable).

    Each bound's residual is scanned on ``scan_points`` equally spaced angles of the
    bracket; where it changes sign more than once, the bound reported is the one its
    definition asks for, and ``overshoot_roots`` / ``undershoot_roots`` count the sign
    changes (the status stays ``FOUND``). The definitions (more in
    :mod:`jaxentry.studies._corridor`), the corridor being the feasible interval adjacent to the
    overshoot:

    * overshoot: the shallowest captured angle (lift down), the sign change nearest the
      shallow end of the bracket; for aerocapture the shallowest angle at which full lift
      down brings the exit apoapsis to the target or below.
    * undershoot, ``load_factor`` or ``heat_rate``: the steepest angle (lift up) such that
      every angle from it to the shallow end is within the limit, the sign change nearest
      the shallow end. No angle of [undershoot, overshoot] exceeds the limit; if the
      flights just steeper than the capture boundary already exceed it (a ballistic
      vehicle's peak load rises again there), the bound is the capture boundary (width
      about 0) and ``undershoot_roots`` > 1 flags the feasible band further steep.
    * undershoot, ``heat_load`` (which grows as the entry shallows, so limits the corridor
      from the shallow side): the shallowest angle such that every angle from the steep
      end to it is within the limit, the sign change nearest the steep end.
    * undershoot, aerocapture: the steepest angle such that at every angle from it to the
      shallow end full lift up keeps the exit apoapsis above the target.

    Every bound is reported on the feasible (residual <= 0) side of its root, within
    ``tol_deg``. With one sign change on the scan the result is that of a root find of
    the whole bracket (to rounding with ``scan_points = 2**k + 1``).

    Arguments:
        planet, vehicle: the problem (user's units). ``vehicle.aero``'s lift is taken as
            the lift magnitude: with ``lift_modulation`` the overshoot bound is flown with
            it turned down and the undershoot bound with it up (full lift down / up).
        entry_altitude: the interface altitude [length], where the flight starts and above
            which a climbing vehicle has skipped out.
        entry_speed: entry speed [length/time].
        kind: ``"entry"`` (overshoot = shallowest captured entry, undershoot = the limit's
            bound) or ``"aerocapture"`` (both bounds reach ``target_apoapsis``).
        limit, limit_value: for ``kind="entry"``: ``"load_factor"`` [Earth g],
            ``"heat_rate"`` [W/m^2 in SI], ``"heat_load"`` [J/m^2 in SI],
            ``"dynamic_pressure"`` or ``"stagnation_pressure"`` (peaks, [Pa in SI]) and its
            limit. (Heat limits need ``vehicle.nose_radius`` or a ``vehicle.heating``
            model. Heat load usually falls as the entry
            steepens; its bound then limits from the shallow side.) Or a
            :class:`CorridorLimit`: any metric of the flight with its direction.
        target_apoapsis: for ``kind="aerocapture"``, the exit orbit's apoapsis altitude
            [length].
            ``limit_value`` and ``target_apoapsis`` are batched by their shape, whatever
            ``in_axes``: a scalar is shared by every element, a 1-D array of length N
            gives each element its own (N is the batch length of the other batched inputs,
            or the array's length if nothing else is batched).
        bracket_deg: the flight-path angles [deg] searched, (steep, shallow). It is an
            array input of the compiled kernel: another bracket with the same number of
            halvings does not recompile.
        tol_deg: root-find tolerance [deg]; the bound is within it of the exact root.
        scan_points: number of equally spaced angles (>= 2, static) on which the residual
            is scanned for sign changes before the root find; sign changes at least
            (shallow - steep) / (scan_points - 1) apart are resolved. Each bound costs
            ``scan_points`` solves (one batched call) plus at most log2(cell / tol_deg)
            + 1 in the chosen cell; 2 is a plain root find of the bracket's ends.
        root_find: how the chosen cell is narrowed to ``tol_deg``: ``"itp"`` (default:
            the ITP method, a safeguarded regula falsi that converges superlinearly on a
            smooth residual, about 6-12 solves instead of bisection's 20, and never more
            than one solve beyond bisection's count where the residual jumps) or
            ``"bisection"`` (the fixed halvings of jaxentry 0.1). The two give the same
            bound to within ``tol_deg``.
        in_axes: ``jax.vmap``-style prefix over ``(planet, vehicle, entry_altitude,
            entry_speed)``, entries 0 (batched, leading axis N; 0-d leaves broadcast) or
            None. The default batches altitude and speed: pass arrays of speeds for a
            corridor against speed; ``(None, 0, 0, 0)`` also batches the vehicle.
        latitude, longitude, heading: the entry point's geocentric latitude, longitude
            and heading (clockwise from north) [rad]: scalars shared by the batch, or 1-D
            arrays of the batch length N, one entry point per element (a corridor over a
            range of latitudes or headings; a scalar among them is broadcast). Giving any of
            them flies every bound on the 3-DOF model over the planet's rotation and J2
            (:class:`~jaxentry.EntryState3D`; defaults 0, 0 and pi/2, due east), full
            lift up or down being bank 0 or 180 deg; the corridor then depends on where
            and which way the vehicle enters.
        limits: a :class:`~jaxentry.Limits` with the floor altitude (the ground by
            default), minimum speed and time limit of every flight (defaults as for
            :func:`jaxentry.metrics`); or those as keywords. Its exit and interface
            altitudes must be None: a corridor's are the entry altitude.
        options, option_kwargs: a :class:`~jaxentry.SolverOptions` or its fields as
            keywords, as for :func:`jaxentry.metrics`.

    Returns:
        :class:`Corridor` with the batch shape (N,) or scalars.

    Raises:
        ValueError: for a bad kind, limit, bracket or scan, a missing limit or target, or
            a ``limit_value`` / ``target_apoapsis`` whose length is not the batch length.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}; got {kind!r}")
    if isinstance(limit, str):
        if limit not in LIMIT_TABLE:
            raise ValueError(f"limit must be one of {LIMITS} or a CorridorLimit; got {limit!r}")
        limit = LIMIT_TABLE[limit]
    elif not isinstance(limit, CorridorLimit):
        raise ValueError(f"limit must be one of {LIMITS} or a CorridorLimit; got {limit!r}")
    lo, hi = (float(x) for x in bracket_deg)
    if not (-90.0 <= lo < hi <= 0.0):
        raise ValueError(f"bracket_deg must satisfy -90 <= steep < shallow <= 0; got {bracket_deg}")
    if not tol_deg > 0:
        raise ValueError(f"tol_deg must be > 0; got {tol_deg}")
    if isinstance(scan_points, bool) or not isinstance(scan_points, int) or scan_points < 2:
        raise ValueError(f"scan_points must be an int >= 2; got {scan_points!r}")
    if root_find not in ROOT_FINDS:
        raise ValueError(f"root_find must be one of {ROOT_FINDS}; got {root_find!r}")
    if kind == "entry":
        if limit_value is None:
            raise ValueError("limit_value must be given (> 0) for kind='entry'")
        check_positive("limit_value", limit_value)
        if limit.needs_nose_radius and not vehicle.has_heating:
            raise ValueError(
                f"limit={limit.name!r} needs vehicle.nose_radius (> 0, length) or a "
                "vehicle.heating model"
            )
        value_name, value = "limit_value", limit_value
    else:
        if target_apoapsis is None:
            raise ValueError("target_apoapsis must be given (length) for kind='aerocapture'")
        check_range("target_apoapsis", target_apoapsis, 0.0, np.inf, lo_open=True)
        value_name, value = "target_apoapsis", target_apoapsis
    check_positive("entry_speed", entry_speed, unit="(length/time)")
    check_range("entry_altitude", entry_altitude, 0.0, np.inf, lo_open=True)
    options = resolve_options(options, option_kwargs, "corridor")
    if kind == "entry" and limit.needs_fast_kernel:
        require_fast_kernel(
            f"limit {limit.name!r} (needs_fast_kernel=True)", options.use_fast_kernel
        )
    lim = resolve_limits(
        limits,
        dict(floor_altitude=floor_altitude, min_speed=min_speed, max_time=max_time),
        "corridor",
    )
    if lim.exit_altitude is not None or lim.interface_altitude is not None:
        raise ValueError(
            "corridor: limits.exit_altitude and limits.interface_altitude must be None "
            "(a corridor's exit and interface are the entry altitude)"
        )
    n_iter = max(1, math.ceil(math.log2((hi - lo) / (scan_points - 1) / tol_deg)))
    spec = _Spec(limit, options, scan_points, n_iter, root_find)

    frame, frame_batched = _frame(latitude, longitude, heading)
    inputs = (planet, vehicle, as_float(entry_altitude), as_float(entry_speed), frame)
    frame_axis = 0 if frame_batched else None
    if isinstance(in_axes, (tuple, list)):
        axes = (*in_axes, frame_axis)
    else:
        axes = (in_axes,) * 4 + (frame_axis,)
    mask = batch_mask(inputs, axes)
    batched, shared, n_inputs = split_batch(inputs, axes)
    common = eqx.combine(jtu.tree_map(jnp.asarray, batched), shared)
    value, n = _batch_value(value_name, value, n_inputs)
    sign_over = -1.0 if lift_modulation else 1.0
    per_bound = [
        None,  # the target, below
        jnp.array([True, kind == "aerocapture"]),  # use_margin
        jnp.full((2,), kind == "aerocapture"),
        jnp.array([sign_over, 1.0]),
        jtu.tree_map(lambda x: jnp.stack([x, x]), lim),  # the same limits for both bounds
        jnp.array([False, kind == "entry" and not limit.grows_steeper]),  # from_steep
        jnp.full((2,), math.radians(lo)),
        jnp.full((2,), math.radians(hi)),
    ]
    if n is None:
        inner_axes = None
    else:
        # the target is batched (a shared one broadcast), so that a batch of limits and a
        # shared limit run the same compiled kernel
        value = jnp.broadcast_to(value, (n,))
        common_axes = None
        if n_inputs is not None:
            common_axes = jtu.tree_map(lambda m: 0 if m else None, mask)
        inner_axes = (common_axes, (0,) + (None,) * (len(per_bound) - 1))
    if kind == "entry":
        per_bound[0] = jnp.stack([jnp.zeros_like(value), value])
    else:
        per_bound[0] = jnp.stack([value, value])
    if n is not None:
        # nearby batch lengths share one compiled kernel: the batch is padded with copies
        # of its last element up to a few sizes (studies/_padding.py), sliced off below
        size = padded_length(n)
        per_bound[0] = pad_rows(per_bound[0], size, axis=1)
        if inner_axes[0] is not None:
            common = jtu.tree_map(lambda a, x: x if a is None else pad_rows(x, size),
                                  inner_axes[0], common, is_leaf=lambda a: a is None)  # fmt: skip
    found = _solve_bounds(common, tuple(per_bound), spec, inner_axes)
    if n is not None:
        found = tuple(x[:, :n] for x in found)
    gamma, status, resid, roots = found
    return Corridor(
        overshoot=gamma[0],
        undershoot=gamma[1],
        overshoot_status=status[0].astype(jnp.int32),
        undershoot_status=status[1].astype(jnp.int32),
        overshoot_residual=resid[0],
        undershoot_residual=resid[1],
        overshoot_roots=roots[0].astype(jnp.int32),
        undershoot_roots=roots[1].astype(jnp.int32),
    )
