"""Entry and aerocapture corridors: bounds on the entry flight-path angle.

Each bound is the root, in the entry flight-path angle gamma, of a smooth function of the
flight computed by :func:`jaxentry.metrics`:

* entry **overshoot** (shallow bound), flown full lift down: the capture margin (highest
  altitude after the first periapsis, or the exit orbit's Keplerian apoapsis, minus the
  interface altitude). It is negative when captured and varies continuously across the
  capture boundary, unlike the boolean "captured"; a skip that re-enters counts as not
  captured (positive margin).
* entry **undershoot** (steep bound), flown full lift up: the chosen limit metric (peak
  load factor, peak heat rate or heat load) minus its limit.
* **aerocapture**: the exit orbit's apoapsis altitude minus the target, flown full lift
  down (the shallow, overshoot bound) and full lift up (the steep, undershoot bound).

A solve that fails inside the bracket (for example an event root find at a tangency: an
apex exactly at the interface) is treated as infeasible, so the bound is then the nearest
feasible angle that solved normally, within the bisection tolerance of the failure.
Roots are found by batched bisection (a fixed number of halvings of the bracket, the same
for every element, so that a ``vmap`` over a corridor map does no wasted iterations and a
bracket without a sign change gives its own status instead of an error). Derivatives use
the implicit function theorem, d gamma* / d p = -(df/dp) / (df/dgamma) at the root, with
both partials from one reverse-mode pass through the solve (a custom VJP), so ``jax.grad``
of a bound or of the corridor width with respect to any float of the planet, the vehicle,
the entry altitude and speed, or the limit works.
"""

from __future__ import annotations

import enum
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from jaxtyping import Array, ArrayLike, Float, Int, PyTree

from ._metrics import MetricsOptions, _metrics_core
from ._planet import Planet
from ._problem import EntryProblem
from ._state import EntryState
from ._sweep import batch_mask, split_batch
from ._validate import as_float, check_positive, check_range
from ._vehicle import Vehicle
from .aero import AbstractAero

__all__ = ["corridor", "Corridor", "CorridorStatus", "LiftSign", "LIMITS", "KINDS"]

LIMITS = ("load_factor", "heat_rate", "heat_load")
KINDS = ("entry", "aerocapture")


class CorridorStatus(enum.IntEnum):
    """Per-bound status of :func:`corridor`."""

    FOUND = 0
    NO_SIGN_CHANGE = 1  # the bracket's ends are on the same side: no bound inside it
    FAILED = 2  # a solve at the bracket's ends or at the bound did not end normally


class LiftSign(AbstractAero):
    """An aero model flown with its lift turned up (``sign = +1``) or down (``-1``).

    Full lift down is a 180 deg bank angle of a vehicle that can modulate its lift.
    """

    aero: AbstractAero
    sign: Float[Array, ""] = eqx.field(converter=as_float)

    def __call__(self, condition):
        cl, cd = self.aero(condition)
        return self.sign * cl, cd

    def reference_drag(self):
        return self.aero.reference_drag()


class Corridor(eqx.Module):
    """Corridor bounds in entry flight-path angle [rad, negative below the horizontal].

    Attributes:
        overshoot: the shallow bound (lift down): entry ("just captured") or aerocapture
            (exit apoapsis at the target).
        undershoot: the steep bound (lift up): entry (the limit reached) or aerocapture
            (exit apoapsis at the target).
        overshoot_status, undershoot_status: :class:`CorridorStatus`; a bound that was not
            found is NaN.
        overshoot_residual, undershoot_residual: the root function at the bound [its
            units: length for margins and apoapses, the limit's units otherwise]; <= 0.
    """

    overshoot: Float[Array, "*batch"]
    undershoot: Float[Array, "*batch"]
    overshoot_status: Int[Array, "*batch"]
    undershoot_status: Int[Array, "*batch"]
    overshoot_residual: Float[Array, "*batch"]
    undershoot_residual: Float[Array, "*batch"]

    @property
    def width(self) -> Float[Array, "*batch"]:
        """overshoot - undershoot [rad] (positive for an open corridor)."""
        return self.overshoot - self.undershoot

    @property
    def overshoot_deg(self):
        return jnp.rad2deg(self.overshoot)

    @property
    def undershoot_deg(self):
        return jnp.rad2deg(self.undershoot)

    @property
    def width_deg(self):
        return jnp.rad2deg(self.width)


class _Spec(eqx.Module):
    """Static description of a bound problem."""

    limit: str = eqx.field(static=True)
    options: MetricsOptions = eqx.field(static=True)
    lo: float = eqx.field(static=True)
    hi: float = eqx.field(static=True)
    n_iter: int = eqx.field(static=True)


class _Bound(eqx.Module):
    """The differentiable inputs of one bound problem."""

    planet: Planet
    vehicle: Vehicle
    altitude: Array
    speed: Array
    target: Array  # the limit, or the aerocapture apoapsis target [length]
    use_margin: Array  # bool: the capture margin (overshoot, aerocapture) or a limit metric
    aerocapture: Array  # bool: the margin is measured from the target apoapsis
    lift_sign: Array  # +1 lift up, -1 lift down
    floor: Array


def _residual(gamma, b: _Bound, spec: _Spec):
    """The root function of a bound, and whether its solve ended normally."""
    vehicle = eqx.tree_at(lambda v: v.aero, b.vehicle, LiftSign(b.vehicle.aero, b.lift_sign))
    problem = EntryProblem(b.planet, vehicle, EntryState(b.altitude, b.speed, gamma))
    m = _metrics_core(
        problem,
        b.floor,
        b.altitude,
        b.altitude,
        1e-3 * b.planet.circular_speed,
        20.0 * b.planet.time_scale,
        spec.options,
        stop_at_apex=b.use_margin,
    )
    metric = {
        "load_factor": m.peak_load_factor,
        "heat_rate": m.peak_heat_rate,
        "heat_load": m.heat_load,
    }[spec.limit]
    offset = jnp.where(b.aerocapture, b.target - b.altitude, 0.0)
    f = jnp.where(b.use_margin, m.capture_margin - offset, metric - b.target)
    return f, m.ok & ~jnp.isnan(f)


def _bisect(b: _Bound, spec: _Spec):
    b = jax.lax.stop_gradient(b)
    lo, hi = jnp.asarray(spec.lo), jnp.asarray(spec.hi)
    f_lo, ok_lo = _residual(lo, b, spec)
    f_hi, ok_hi = _residual(hi, b, spec)
    hi_positive = f_hi > 0
    bracketed = (f_lo > 0) != hi_positive

    def body(_, ab):
        a, c = ab  # f(a) has the sign of f(lo), f(c) that of f(hi)
        mid = 0.5 * (a + c)
        f_mid, ok_mid = _residual(mid, b, spec)
        # a failed solve inside the bracket counts as infeasible (f > 0), so that the
        # reported (feasible) end is always a point whose solve ended normally
        f_mid = jnp.where(ok_mid, f_mid, jnp.inf)
        towards_hi = (f_mid > 0) == hi_positive
        return jnp.where(towards_hi, a, mid), jnp.where(towards_hi, mid, c)

    a, c = jax.lax.fori_loop(0, spec.n_iter, body, (lo, hi))
    # report the feasible (f <= 0) end: captured, within the limit, apoapsis <= target
    gamma = jnp.where(hi_positive, a, c)
    f, ok = _residual(gamma, b, spec)
    status = jnp.where(
        ~(ok_lo & ok_hi) | ~ok,
        CorridorStatus.FAILED,
        jnp.where(bracketed, CorridorStatus.FOUND, CorridorStatus.NO_SIGN_CHANGE),
    )
    found = status == CorridorStatus.FOUND
    return jnp.where(found, gamma, jnp.nan), status, jnp.where(found, f, jnp.nan)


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

    def f(gb):
        return _residual(gb[0], gb[1], spec)[0]

    # a bound that was not found (NaN) gets a zero cotangent, not a NaN that would spread
    # through shared leaves of a batch
    found = jnp.isfinite(gamma)
    d_gamma, d_b = eqx.filter_grad(f)((jnp.where(found, gamma, spec.lo), b))
    use = found & jnp.isfinite(d_gamma) & (d_gamma != 0)
    scale = jnp.where(use, -g_out / jnp.where(use, d_gamma, 1.0), 0.0)
    return jtu.tree_map(lambda d: jnp.where(use, scale * d, 0.0), d_b)


def _batched(f, inner_axes, n_extra: int):
    """vmap ``f(common, per_bound, *extra)`` over the two bounds, then over the batch."""
    if inner_axes is not None:
        f = jax.vmap(f, in_axes=(inner_axes, None) + (0,) * n_extra)
    return jax.vmap(f, in_axes=(None, 0) + (0,) * n_extra)


@eqx.filter_jit
def _find_bounds(common, per_bound, spec: _Spec, inner_axes):
    """The bisection (no derivatives): its compilation is shared by plain and grad calls."""

    def one(c, p):
        return _bisect(_Bound(*c, *p), spec)

    return _batched(one, inner_axes, 0)(common, per_bound)


@eqx.filter_jit
def _attach_bounds(common, per_bound, gamma, spec: _Spec, inner_axes):
    """The found bounds with their implicit derivatives (identity in the forward pass)."""

    def one(c, p, g):
        return _attach(_Bound(*c, *p), g, spec)

    return _batched(one, inner_axes, 1)(common, per_bound, gamma)


def _solve_bounds(common, per_bound, spec: _Spec, inner_axes):
    # Two compiled calls: the bisection sees no tracers of an outer jax.grad (it is run on
    # stopped values, so it reuses the compilation of a plain call), and only the cheap
    # attachment is differentiated, its backward pass being one reverse-mode solve.
    found = _find_bounds(
        jax.lax.stop_gradient(common), jax.lax.stop_gradient(per_bound), spec, inner_axes
    )
    gamma, status, resid = found
    return _attach_bounds(common, per_bound, gamma, spec, inner_axes), status, resid


def corridor(
    planet: Planet,
    vehicle: Vehicle,
    entry_altitude: Float[ArrayLike, "*batch"],
    entry_speed: Float[ArrayLike, "*batch"],
    *,
    kind: str = "entry",
    limit: str = "load_factor",
    limit_value: Float[ArrayLike, ""] | None = None,
    target_apoapsis: Float[ArrayLike, ""] | None = None,
    lift_modulation: bool = True,
    bracket_deg: tuple[float, float] = (-40.0, -0.01),
    tol_deg: float = 1e-7,
    in_axes: PyTree = (None, None, 0, 0),
    floor_altitude: Float[ArrayLike, ""] = 0.0,
    options: MetricsOptions | None = None,
    **option_kwargs,
) -> Corridor:
    """Entry or aerocapture corridor in entry flight-path angle (batched, differentiable).

    Arguments:
        planet, vehicle: the problem (user's units). ``vehicle.aero``'s lift is taken as
            the lift magnitude: with ``lift_modulation`` the overshoot bound is flown with
            it turned down and the undershoot bound with it up (full lift down / up).
        entry_altitude: the interface altitude [length], where the flight starts and above
            which a climbing vehicle has skipped out.
        entry_speed: entry speed [length/time].
        kind: ``"entry"`` (overshoot = shallowest captured entry, undershoot = steepest
            entry within the limit) or ``"aerocapture"`` (both bounds reach
            ``target_apoapsis``).
        limit, limit_value: for ``kind="entry"``: ``"load_factor"`` [Earth g],
            ``"heat_rate"`` [W/m^2 in SI] or ``"heat_load"`` [J/m^2 in SI] and its limit.
            (Heat limits need ``vehicle.nose_radius``. Heat load usually falls as the entry
            steepens; its bound then limits from the shallow side.)
        target_apoapsis: for ``kind="aerocapture"``, the exit orbit's apoapsis altitude
            [length].
        bracket_deg: the flight-path angles [deg] searched, (steep, shallow).
        tol_deg: bisection tolerance [deg]; the bound is within it of the exact root.
        in_axes: ``jax.vmap``-style prefix over ``(planet, vehicle, entry_altitude,
            entry_speed)``, entries 0 (batched, leading axis N; 0-d leaves broadcast) or
            None. The default batches altitude and speed: pass arrays of speeds for a
            corridor against speed; ``(None, 0, 0, 0)`` also batches the vehicle.
        floor_altitude: the ground [length].
        options, option_kwargs: solver options as for :func:`jaxentry.metrics`.

    Returns:
        :class:`Corridor` with the batch shape (N,) or scalars.

    Raises:
        ValueError: for a bad kind, limit or bracket, or a missing limit or target.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}; got {kind!r}")
    if limit not in LIMITS:
        raise ValueError(f"limit must be one of {LIMITS}; got {limit!r}")
    lo, hi = (float(x) for x in bracket_deg)
    if not (-90.0 <= lo < hi <= 0.0):
        raise ValueError(f"bracket_deg must satisfy -90 <= steep < shallow <= 0; got {bracket_deg}")
    if not tol_deg > 0:
        raise ValueError(f"tol_deg must be > 0; got {tol_deg}")
    if kind == "entry":
        if limit_value is None:
            raise ValueError("limit_value must be given (> 0) for kind='entry'")
        check_positive("limit_value", limit_value)
        if limit != "load_factor" and vehicle.nose_radius is None:
            raise ValueError(f"limit={limit!r} needs vehicle.nose_radius (> 0, length)")
    else:
        if target_apoapsis is None:
            raise ValueError("target_apoapsis must be given (length) for kind='aerocapture'")
        check_range("target_apoapsis", target_apoapsis, 0.0, np.inf, lo_open=True)
    check_positive("entry_speed", entry_speed, unit="(length/time)")
    check_range("entry_altitude", entry_altitude, 0.0, np.inf, lo_open=True)
    if options is None:
        options = MetricsOptions(**option_kwargs)
    elif option_kwargs:
        raise ValueError("give either options or option keywords, not both")
    n_iter = max(1, math.ceil(math.log2((hi - lo) / tol_deg)))
    spec = _Spec(limit, options, math.radians(lo), math.radians(hi), n_iter)

    inputs = (planet, vehicle, as_float(entry_altitude), as_float(entry_speed))
    mask = batch_mask(inputs, in_axes)
    batched, shared, n = split_batch(inputs, in_axes)
    common = eqx.combine(jtu.tree_map(jnp.asarray, batched), shared)
    inner_axes = None if n is None else jtu.tree_map(lambda m: 0 if m else None, mask)
    sign_over = -1.0 if lift_modulation else 1.0
    if kind == "entry":
        target = jnp.stack([as_float(0.0), as_float(limit_value)])
        use_margin = jnp.array([True, False])
    else:
        target = jnp.stack([as_float(target_apoapsis)] * 2)
        use_margin = jnp.array([True, True])
    per_bound = (
        target,
        use_margin,
        jnp.full((2,), kind == "aerocapture"),
        jnp.array([sign_over, 1.0]),
        jnp.full((2,), as_float(floor_altitude)),
    )
    gamma, status, resid = _solve_bounds(common, per_bound, spec, inner_axes)
    return Corridor(
        overshoot=gamma[0],
        undershoot=gamma[1],
        overshoot_status=status[0].astype(jnp.int32),
        undershoot_status=status[1].astype(jnp.int32),
        overshoot_residual=resid[0],
        undershoot_residual=resid[1],
    )
