"""The series solution in eps = H / R, to any order.

With s = log(rho / rho_e) as the independent variable (exponential atmosphere), the state
y = (v, c = cos(theta), t, phi, w) obeys dy/ds = F(s, y, eps) = eps * G(s, y, eps)
(``_dynamics.log_density_vector_field``; (7a), (7b) for ``equations="reduced"``, and
(4a), (4b) with 1 + r = 1 + r_e - eps s for ``"full"``). Expanding

    y = y_0 + eps y_1 + eps^2 y_2 + ...,    y_0 = (v_e, cos(theta_e), 0, 0, 0),

and equating powers of eps gives, for every n >= 1, one quadrature

    y_n(s) = integral_0^s [eps^n] F(s', y_0 + sum_{k<n} eps^k y_k(s'), eps) ds',

since [eps^n] F = [eps^(n-1)] G depends on y_1 .. y_(n-1) only. The Taylor coefficient is
taken by Taylor-mode autodiff (``jax.experimental.jet``; jet works with derivatives, so
the k-th input series term is k! y_k and the n-th output term is divided by n!), for any
aero model C_L(v, rho, ...), C_D(v, rho, ...). The quadrature is spectral (Chebyshev, see
``_quadrature.py``). Order 2 of the reduced equations is the paper's (19a)-(20b), which
:func:`series_terms_paper` implements literally as an independent check.

Time, downrange angle and the heating integral come out of the same expansion.

The expansion parameter eps is every eps inside ``log_density_vector_field``: the factor
of the right-hand side and, for ``"full"`` (and for aero models that read the altitude),
the altitude r = r_e - eps s. Aero models that depend on time are not supported (the
series has no time axis while it evaluates the coefficients): they give NaN coefficients
and the status ``NONFINITE``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import jet
from jaxtyping import Array, ArrayLike, Float

from ..core._status import Status
from ..core._validate import (
    as_float,
    check_altitudes,
    check_finite,
    check_positive,
    check_range,
    concrete_array,
)
from ..equations._dynamics import check_equations, log_density_vector_field
from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ._program_store import compiled_call
from ._quadrature import ChebyshevQuadrature
from ._segments import sanitise as _sanitise
from ._trajectory import SeriesDiagnostics, Trajectory

__all__ = [
    "solve_series",
    "solve_series_orders",
    "series_terms",
    "series_terms_paper",
    "SeriesTerms",
    "PaperTerms",
    "SeriesOptions",
    "DEFAULT_NODES",
]

#: Quadrature degree used by the benchmarks and tests as "the default at order 6".
DEFAULT_NODES = 48


def default_nodes(order: int) -> int:
    """The default Chebyshev degree for ``order``: 12 + 6 * order (24 at order 2, 48 at 6).

    The order-n integrands grow like exp(n s) (rho^n), so the degree that resolves them
    to round-off over the paper's span (s up to ~7, 300,000 to ~144,000 ft) grows with n;
    tested against twice the degree at every order to 8. Pass ``nodes`` for deeper spans.
    """
    return 12 + 6 * int(order)


class SeriesOptions(eqx.Module):
    """Static options of the series solver (changing them recompiles)."""

    order: int = eqx.field(static=True)
    equations: str = eqx.field(static=True)
    nodes: int = eqx.field(static=True)
    min_sin_theta: float = eqx.field(static=True)
    max_eps_rho: float = eqx.field(static=True)


class SeriesTerms(eqx.Module):
    """The terms of the expansion at the output points (dimensionless).

    Attributes:
        s: log(rho / rho_e) at the outputs, shape (*batch, n).
        eps: the expansion parameter H / R, shape (*batch,).
        terms: y_k for k = 0 .. order, shape (*batch, order + 1, n, 5); the components are
            (v, cos(theta), t, phi, w) in the paper's units (speed in circular speeds,
            time in T = sqrt(R^3 / mu), downrange angle in rad, w = integral of
            sqrt(rho) v^3 dt). The order-N solution is sum_{k<=N} eps^k y_k.
    """

    s: Float[Array, "*batch n"]
    eps: Float[Array, "*batch"]
    terms: Float[Array, "*batch k n 5"]

    def partial_sum(self, order: int) -> Float[Array, "*batch n 5"]:
        """sum_{k <= order} eps^k y_k (the order-``order`` solution, dimensionless)."""
        if not 0 <= order < self.terms.shape[-3]:
            raise ValueError(f"order must lie in [0, {self.terms.shape[-3] - 1}]; got {order}")
        k = jnp.arange(order + 1)
        w = jnp.asarray(self.eps)[..., None] ** k  # (*batch, order + 1)
        return jnp.einsum("...k,...knc->...nc", w, self.terms[..., : order + 1, :, :])


class PaperTerms(NamedTuple):
    """The paper's f^(1), h^(1), f^(2), h^(2) of (19a)-(20b) at the outputs (dimensionless)."""

    f1: Float[Array, " n"]
    h1: Float[Array, " n"]
    f2: Float[Array, " n"]
    h2: Float[Array, " n"]


# -- input checks ---------------------------------------------------------------------------
def _check_inputs(vehicle, entry, altitudes, order, equations, nodes):
    check_equations(equations)
    if not isinstance(order, int | np.integer) or isinstance(order, bool) or order < 1:
        raise ValueError(f"order must be an int >= 1; got {order!r}")
    if not isinstance(nodes, int | np.integer) or isinstance(nodes, bool) or nodes < 4:
        raise ValueError(f"nodes must be an int >= 4; got {nodes!r}")
    if altitudes is None:
        raise ValueError("altitudes must be given: the series is a function of altitude")
    check_positive("entry.speed", entry.speed, unit="(length/time)")
    check_range("entry.altitude", entry.altitude, 0.0, np.inf)
    check_finite("entry.flight_path_angle", entry.flight_path_angle)
    gamma = concrete_array(entry.flight_path_angle)
    if gamma is not None and np.any((gamma >= 0) | (gamma < -np.pi / 2)):
        raise ValueError(
            "entry.flight_path_angle must lie in [-pi/2, 0) rad: the series solution needs a "
            "descending entry (density must grow along the path; it fails at a skip); got "
            f"{gamma.tolist()}"
        )
    check_positive("vehicle.area_over_mass", vehicle.area_over_mass, unit="(length^2/mass)")
    check_altitudes(altitudes, entry.altitude)


def _input_ok(problem: EntryProblem, alts):
    e = problem.entry
    ok = jnp.isfinite(e.speed) & (e.speed > 0)
    ok &= jnp.isfinite(e.altitude) & (e.altitude >= 0)
    ok &= jnp.isfinite(e.flight_path_angle)
    ok &= (e.flight_path_angle < 0) & (e.flight_path_angle >= -jnp.pi / 2)
    ok &= jnp.isfinite(problem.vehicle.area_over_mass) & (problem.vehicle.area_over_mass > 0)
    ok &= jnp.all(jnp.isfinite(alts)) & (alts[0] <= e.altitude)
    if alts.shape[0] > 1:
        ok &= jnp.all(jnp.diff(alts) < 0)
    return ok


# -- the expansion --------------------------------------------------------------------------
def _log_density_ratio(problem: EntryProblem, altitudes):
    """s = log(rho(h) / rho_e) at ``altitudes`` (>= 0 below the entry altitude)."""
    return jnp.log(problem.rho(problem.r_of_altitude(altitudes)) / problem.rho_entry)


def _jet_field(problem, equations, n, s, y0, terms):
    """Jet of F(s, y0 + sum_{k=1}^{n} eps^k terms[k-1], eps) in eps at eps = 0."""

    def field(y, e):
        return log_density_vector_field(s, y, e, problem, equations)

    y_series = [math.factorial(k) * terms[k - 1] for k in range(1, n + 1)]
    e0 = jnp.zeros((), dtype=y0.dtype)
    e_series = [jnp.ones_like(e0)] + [jnp.zeros_like(e0)] * (n - 1)
    _, out = jet.jet(field, (y0, e0), (y_series, e_series))
    return out  # out[k - 1] = k! [eps^k] F (jet's derivative convention)


def _taylor_coefficient(problem, equations, n, s, y0, lower):
    """[eps^n] F(s, y0 + sum_{k=1}^{n-1} eps^k lower[k-1], eps), F the log-density field."""
    terms = jnp.concatenate([lower, jnp.zeros((1, 5), dtype=y0.dtype)], axis=0)
    return _jet_field(problem, equations, n, s, y0, terms)[n - 1] / math.factorial(n)


def _taylor_coefficients(problem, equations, order, s, y0, terms):
    """[eps^k] F for k = 1 .. order along y0 + sum_k eps^k terms[k-1], shape (order, 5)."""
    out = _jet_field(problem, equations, order, s, y0, terms)
    return jnp.stack([out[k - 1] / math.factorial(k) for k in range(1, order + 1)])


#: Orders up to this are expanded stage by stage (unrolled: fastest to run); higher orders
#: by a loop of the same order-N jet (Picard iteration; half the compile time at order 6).
_UNROLL_MAX_ORDER = 3


def _expand(problem: EntryProblem, eps, s_out, order: int, equations: str, nodes: int):
    """Terms y_0 .. y_order at the outputs s_out, shape (order + 1, m, 5)."""
    quad = ChebyshevQuadrature(nodes)
    length = jnp.max(s_out)
    s_nodes = quad.nodes(length)
    out_matrix = quad.cumulative_matrix_at(length, s_out)
    zero = 0.0 * eps
    y0 = jnp.stack([problem.v_entry, jnp.cos(problem.entry.flight_path_angle), zero, zero, zero])
    n_nodes = s_nodes.shape[0]
    y0_out = jnp.broadcast_to(y0, (1, s_out.shape[0], 5))
    if order <= _UNROLL_MAX_ORDER:
        at_nodes = []  # y_1 .. y_(n-1) at the nodes, each (n_nodes, 5)
        at_out = []
        for n in range(1, order + 1):
            lower = jnp.stack(at_nodes, axis=1) if at_nodes else jnp.zeros((n_nodes, 0, 5))

            def coefficient(s, lower_j, n=n):
                return _taylor_coefficient(problem, equations, n, s, y0, lower_j)

            integrand = jax.vmap(coefficient)(s_nodes, lower)  # (n_nodes, 5)
            at_out.append(out_matrix @ integrand)
            if n < order:
                at_nodes.append(quad.cumulative(integrand, length))
        return jnp.concatenate([y0_out, jnp.stack(at_out, axis=0)], axis=0)

    # Picard iteration on the whole truncated series: after iteration m the terms
    # y_1 .. y_m are final (the e^k coefficient of F needs y_1 .. y_(k-1) only), so after
    # `order` iterations every integrand is the one the stage-by-stage recursion gives.
    def coefficients(s, lower_j):
        return _taylor_coefficients(problem, equations, order, s, y0, lower_j)

    def body(_, carry):
        ys, _ = carry
        integrand = jax.vmap(coefficients)(s_nodes, ys)  # (n_nodes, order, 5)
        return quad.cumulative(integrand, length), integrand

    z = jnp.zeros((n_nodes, order, 5), dtype=y0.dtype)
    _, integrand = jax.lax.fori_loop(0, order, body, (z, z))
    at_out = jnp.tensordot(out_matrix, integrand, axes=1)  # (m, order, 5)
    return jnp.concatenate([y0_out, jnp.moveaxis(at_out, 1, 0)], axis=0)


# -- public API -----------------------------------------------------------------------------
def series_terms(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    altitudes: Float[ArrayLike, " n"],
    order: int = 2,
    equations: str = "reduced",
    nodes: int | None = None,
) -> SeriesTerms:
    """The individual terms y_0 .. y_order of the expansion at ``altitudes`` (dimensionless).

    Same arguments as :func:`solve_series`. Useful to see each order's contribution, and
    to get every order 1 .. N from one expansion (``SeriesTerms.partial_sum``).
    """
    nodes = default_nodes(order) if nodes is None else nodes
    _check_inputs(vehicle, entry, altitudes, order, equations, nodes)
    problem = EntryProblem(planet, vehicle, entry)
    problem.eps  # noqa: B018  (raises ValueError unless the atmosphere is exponential)
    return _series_terms(problem, as_float(altitudes), order, equations, int(nodes))


@eqx.filter_jit
def _series_terms(problem, alts, order, equations, nodes):
    ok = _input_ok(problem, alts)
    problem = _sanitise(problem, ok)
    eps = problem.eps
    s = jnp.where(ok, _log_density_ratio(problem, alts), 0.0)
    terms = _expand(problem, eps, s, order, equations, nodes)
    return SeriesTerms(s=s, eps=eps, terms=jnp.where(ok, terms, jnp.nan))


def solve_series(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    altitudes: Float[ArrayLike, " n"],
    order: int = 2,
    equations: str = "reduced",
    nodes: int | None = None,
    min_sin_theta: float = 1e-2,
    max_eps_rho: float = 0.1,
) -> Trajectory:
    """The series solution in eps = H / R at ``altitudes``, to any ``order``.

    Arguments:
        planet: the planet; its atmosphere must be
            :class:`~jaxentry.atmosphere.Exponential` (the expansion is in eps = H / R).
        vehicle, entry: the vehicle (any aero model of speed and density) and a
            descending entry state (``flight_path_angle`` in [-pi/2, 0)).
        altitudes: output altitudes [length], strictly descending, at most the entry
            altitude. The series is a function of altitude (through s = log(rho/rho_e)),
            so the outputs need no solve: every point is one evaluation.
        order: N >= 1; the solution is y_0 + eps y_1 + ... + eps^N y_N. Order 2 with
            ``equations="reduced"`` is the paper's (19a)-(20b).
        equations: ``"reduced"`` (the paper's (7a), (7b): r dropped against 1) or
            ``"full"`` ((4a), (4b) with 1 + r = 1 + r_e - eps s, the 1 + r terms expanded
            too).
        nodes: Chebyshev quadrature degree; the default, :func:`default_nodes` (24 at
            order 2, 48 at order 6), is at round-off for the paper's cases (s up to ~7) to
            order 8. Raise it for much deeper outputs.
        min_sin_theta: an output with sin(theta) below this (theta the angle below the
            horizontal) is not valid: the terms grow like 1 / sin(theta)^(2N-1) near a skip.
        max_eps_rho: ``diagnostics.valid`` is False where eps * rho exceeds this
            (the expansion assumes eps * rho small; rho is the dimensionless density).

    Returns:
        A :class:`~jaxentry.Trajectory` (user's units) with ``diagnostics`` a
        :class:`~jaxentry.SeriesDiagnostics`: per point, the size of the last term in
        speed [length/time] and angle [rad] (the truncation estimate), eps * rho,
        sin(theta), and ``valid``. From the first point where cos(theta) leaves (-1, 1)
        or sin(theta) < ``min_sin_theta`` on, outputs are NaN, ``reached`` is False and
        ``status`` is ``Status.SERIES_INVALID``; ``eps * rho > max_eps_rho`` only clears
        ``diagnostics.valid``. ``time`` is the time since entry, ``downrange`` the surface
        arc, ``heat_integral`` the integral of sqrt(rho) v^3 dt, as for ``solve_exact``.

    Raises:
        ValueError: for bad concrete input (naming the argument and its allowed range),
            a non-descending entry, or a non-exponential atmosphere. Traced (batched) bad
            input gives ``Status.INVALID_INPUT`` instead.

    ``solve_series`` works under ``jax.jit``, ``jax.vmap`` (over entry states, vehicles,
    planets' leaves) and ``jax.grad`` / ``jax.jacfwd``.
    """
    problem, opts = _checked(
        planet, vehicle, entry, altitudes, order, equations, nodes, min_sin_theta, max_eps_rho
    )
    return compiled_call(_solve, problem, as_float(altitudes), opts)


def solve_series_orders(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    altitudes: Float[ArrayLike, " n"],
    orders: tuple[int, ...] | list[int],
    equations: str = "reduced",
    nodes: int | None = None,
    min_sin_theta: float = 1e-2,
    max_eps_rho: float = 0.1,
) -> tuple[Trajectory, ...]:
    """The series solution at several ``orders`` from one expansion, one
    :class:`~jaxentry.Trajectory` per order (in the order given).

    The terms are expanded once, to the highest order, and each order's trajectory is
    its partial sum: one compiled program instead of one per order (the ``jaxentry
    paper`` command's order-2 and higher-order columns). Each equals
    :func:`solve_series` at that order with the same ``nodes`` to round-off; ``nodes``
    defaults to :func:`default_nodes` of the highest order. The other arguments, the
    outputs and the errors are those of :func:`solve_series`.
    """
    orders = tuple(orders) if isinstance(orders, list | tuple) else orders
    if not isinstance(orders, tuple) or not orders:
        raise ValueError(f"orders must be a non-empty tuple of ints >= 1; got {orders!r}")
    for k in orders:
        if not isinstance(k, int | np.integer) or isinstance(k, bool) or k < 1:
            raise ValueError(f"orders must hold ints >= 1; got {k!r} in {orders!r}")
    top = int(max(orders))
    problem, opts = _checked(
        planet, vehicle, entry, altitudes, top, equations, nodes, min_sin_theta, max_eps_rho
    )
    orders = tuple(int(k) for k in orders)
    return compiled_call(_solve_orders, problem, as_float(altitudes), opts, orders)


def _checked(planet, vehicle, entry, altitudes, order, equations, nodes, min_sin, max_eps_rho):
    """The problem and the series options, after every concrete input check."""
    nodes = default_nodes(order) if nodes is None else nodes
    _check_inputs(vehicle, entry, altitudes, order, equations, nodes)
    for name, val in (("min_sin_theta", min_sin), ("max_eps_rho", max_eps_rho)):
        if not isinstance(val, int | float) or not np.isfinite(val) or val < 0:
            raise ValueError(f"{name} must be a finite float >= 0; got {val!r}")
    problem = EntryProblem(planet, vehicle, entry)
    problem.eps  # noqa: B018  (raises ValueError unless the atmosphere is exponential)
    opts = SeriesOptions(
        order=int(order),
        equations=equations,
        nodes=int(nodes),
        min_sin_theta=float(min_sin),
        max_eps_rho=float(max_eps_rho),
    )
    return problem, opts


@eqx.filter_jit
def _solve(problem: EntryProblem, alts, opts: SeriesOptions) -> Trajectory:
    problem, ok, s, terms = _expansion(problem, alts, opts)
    return _trajectory(problem, alts, ok, s, terms, opts)


@eqx.filter_jit
def _solve_orders(
    problem: EntryProblem, alts, opts: SeriesOptions, orders: tuple[int, ...]
) -> tuple[Trajectory, ...]:
    problem, ok, s, terms = _expansion(problem, alts, opts)
    return tuple(_trajectory(problem, alts, ok, s, terms[: k + 1], opts) for k in orders)


def _expansion(problem: EntryProblem, alts, opts: SeriesOptions):
    """(the sanitised problem, input ok, s at the outputs, the terms y_0 .. y_order)."""
    ok = _input_ok(problem, alts)
    problem = _sanitise(problem, ok)
    s = jnp.where(ok, _log_density_ratio(problem, alts), 0.0)
    terms = _expand(problem, problem.eps, s, opts.order, opts.equations, opts.nodes)
    return problem, ok, s, terms


def _trajectory(problem: EntryProblem, alts, ok, s, terms, opts: SeriesOptions) -> Trajectory:
    """The trajectory of the partial sum of ``terms`` (its order: ``len(terms) - 1``)."""
    eps = problem.eps
    powers = eps ** jnp.arange(terms.shape[0])
    y = jnp.einsum("k,knc->nc", powers, terms)
    last = powers[-1] * terms[-1]
    c = y[:, 1]
    c_prev = c - last[:, 1]
    inside = jnp.abs(c) < 1.0
    sin_theta = jnp.sqrt(jnp.where(inside, 1.0 - c**2, 0.0))
    theta = jnp.arccos(jnp.clip(c, -1.0, 1.0))
    theta_prev = jnp.arccos(jnp.clip(c_prev, -1.0, 1.0))
    rho = problem.rho_entry * jnp.exp(s)
    eps_rho = eps * rho
    finite = jnp.all(jnp.isfinite(y), axis=-1)
    geometric = inside & (sin_theta >= opts.min_sin_theta)
    point_ok = ok & finite & geometric
    # reached[k] = all(point_ok[: k + 1]) (an explicit mask; n is small)
    idx = jnp.arange(point_ok.shape[0])
    reached = jnp.all(point_ok[None, :] | (idx[None, :] > idx[:, None]), axis=1)
    # the status is the reason of the first failing point (0 = REACHED if none fails).
    # (Built per point: a scalar jnp.where(ok, status, ...) here made XLA compiles of
    # vmapped solves take over a minute.)
    before = jnp.concatenate([jnp.ones((1,), bool), reached[:-1]])
    first = before & ~reached
    code = jnp.where(finite, int(Status.SERIES_INVALID), int(Status.NONFINITE))
    code = jnp.where(ok, code, int(Status.INVALID_INPUT))  # then no point is reached
    status = jnp.max(jnp.where(first, code, int(Status.REACHED)))

    R, T, vc = problem.length_scale, problem.time_scale, problem.speed_scale
    w_scale = jnp.sqrt(problem.density_scale) * vc**3 * T
    nan = jnp.nan

    def keep(x):
        return jnp.where(reached, x, nan)

    altitude = keep(jnp.broadcast_to(alts, s.shape))
    speed = keep(y[:, 0] * vc)
    gamma = keep(-theta)
    time = keep(y[:, 2] * T)
    downrange = keep(y[:, 3] * R)
    heat = keep(y[:, 4] * w_scale)
    i_last = jnp.maximum(jnp.sum(reached) - 1, 0)
    any_reached = jnp.any(reached)

    def final(x):
        return jnp.where(any_reached, x[i_last], nan)

    diagnostics = SeriesDiagnostics(
        speed_truncation=jnp.where(ok, jnp.abs(last[:, 0]) * vc, nan),
        angle_truncation=jnp.where(ok, jnp.abs(theta - theta_prev), nan),
        eps_rho=jnp.where(ok, eps_rho, nan),
        sin_theta=jnp.where(ok, sin_theta, nan),
        valid=point_ok & (eps_rho <= opts.max_eps_rho),
    )
    return Trajectory(
        altitude=altitude,
        speed=speed,
        flight_path_angle=gamma,
        time=time,
        downrange=downrange,
        heat_integral=heat,
        reached=reached,
        status=jnp.asarray(status, dtype=jnp.int32),
        final_altitude=final(altitude),
        final_speed=final(speed),
        final_flight_path_angle=final(gamma),
        final_time=final(time),
        final_downrange=final(downrange),
        diagnostics=diagnostics,
    )


# -- the paper's (19a)-(20b), literally ---------------------------------------------------
def series_terms_paper(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    altitudes: Float[ArrayLike, " n"],
    nodes: int | None = None,
) -> PaperTerms:
    """The paper's f^(1), h^(1), f^(2), h^(2), equations (19a)-(20b), term by term.

    An implementation of the printed formulas, independent of the general expansion (it
    shares only the quadrature): integrals over rho become integrals over
    s = log(rho / rho_e) with d rho = rho ds, C_D(v_e, rho), C_L(v_e, rho) and their
    v-derivatives (by autodiff) are evaluated at the entry speed. Speeds in circular
    speeds; v = v_e + eps f1 + eps^2 f2, cos(theta) = cos(theta_e) + eps h1 + eps^2 h2.
    """
    nodes = default_nodes(2) if nodes is None else nodes
    _check_inputs(vehicle, entry, altitudes, 2, "reduced", nodes)
    problem = EntryProblem(planet, vehicle, entry)
    problem.eps  # noqa: B018
    return _paper_terms(problem, as_float(altitudes), int(nodes))


@eqx.filter_jit
def _paper_terms(problem: EntryProblem, alts, nodes: int) -> PaperTerms:
    quad = ChebyshevQuadrature(nodes)
    s_out = _log_density_ratio(problem, alts)
    length = jnp.max(s_out)
    s = quad.nodes(length)
    ve = problem.v_entry
    gamma_e = problem.entry.flight_path_angle
    ce, se = jnp.cos(gamma_e), -jnp.sin(gamma_e)  # theta_e = -gamma_e
    rho = problem.rho_entry * jnp.exp(s)
    r = problem.r_entry - problem.eps * s

    def coefficients(v, rho_j, r_j):
        return problem.coefficients(v, rho_j, r_j, jnp.nan, gamma_e)

    def with_dv(rho_j, r_j):
        (cl, cd), (dcl, dcd) = jax.jvp(
            lambda v: coefficients(v, rho_j, r_j), (ve,), (jnp.ones_like(ve),)
        )
        return cl, cd, dcl, dcd

    cl, cd, dcl, dcd = jax.vmap(with_dv)(rho, r)

    def cum(f):  # integral_0^s f ds at the nodes
        return quad.cumulative(f, length)

    def cum_out(f):  # ... at the outputs
        return quad.cumulative_at(f, length, s_out)

    a = 1.0 - 1.0 / ve**2
    icd, icl = cum(cd * rho), cum(cl * rho)  # integral C_D d rho, integral C_L d rho
    icd_o, icl_o = cum_out(cd * rho), cum_out(cl * rho)
    f1 = s_out / ve - ve / (2.0 * se) * icd_o  # (19a)
    h1 = a * ce * s_out + 0.5 * icl_o  # (19b)
    f2 = (  # (20a)
        -(f1**2) / (2.0 * ve)
        - 1.0 / (2.0 * se) * cum_out(((2.0 / ve) * cd + dcd) * s * rho)
        + ve / (4.0 * se**2) * cum_out(rho * (2.0 * cd + ve * dcd) * icd)
        - ve * ce**2 / (2.0 * se**3) * a * cum_out(cd * s * rho)
        - ve * ce / (4.0 * se**3) * cum_out(rho * cd * icl)
    )
    h2 = (  # (20b)
        0.5 * a**2 * ce * s_out**2
        + 0.5 * a * cum_out(icl)
        + 1.0 / (2.0 * ve) * cum_out(dcl * s * rho)
        - ve / (4.0 * se) * cum_out(rho * dcl * icd)
        + ce / ve**4 * s_out**2
        - ce / (ve**2 * se) * cum_out(icd)
    )
    return PaperTerms(f1, h1, f2, h2)
