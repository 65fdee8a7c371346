"""Shaping a lift program: :func:`optimise_program`.

Minimise the peak load factor or the heat load, or maximise downrange (any float field of
:class:`jaxentry.Metrics`, in fact), subject to inequality constraints on metrics -- final
altitude and speed windows, load and heat-rate limits, no skip-out -- by an augmented
Lagrangian (Rockafellar's form for inequalities) or a quadratic penalty.

The metrics come from :func:`jaxentry.metrics`, whose peaks are the solver's own
root-found extrema of the load factor and heat rate, so the peak is a smooth function of
the parameters wherever the maximising peak is unique (Danskin); no sampling-based max
is involved. Gradients are forward mode (``jax.jacfwd`` with ``diffrax.ForwardMode``),
cheapest for the few parameters a program has. The inner problems are solved by
``optimistix.minimise`` with ``optimistix.BFGS`` (Armijo backtracking line search) on
parameters scaled by the initial gradient, one jitted solve per outer iteration (the
multipliers and the penalty weight are its arguments, so it compiles once).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jax.flatten_util import ravel_pytree
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._programs import AbstractSchedule, ConstantSchedule, default_parameters
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._limits import Limits, resolve_limits
from ..solvers._metrics import metrics
from ..solvers._metrics_result import check_pressure_outputs
from ..solvers._options import SolverOptions, resolve_options
from ._free_parameters import FreeParameters
from ._optimise_slsqp import slsqp
from ._path_constraints import PathConstraint, path_quantity
from ._sensitivity import LATERAL_OUTPUTS, METRIC_OUTPUTS

__all__ = [
    "Constraint",
    "OptimiseResult",
    "optimise_program",
    "final_altitude_window",
    "final_speed_window",
    "max_load_factor",
    "max_heat_rate",
    "max_dynamic_pressure",
    "no_skip_out",
]


@dataclasses.dataclass(frozen=True)
class Constraint:
    """``metric <= limit`` (``upper=True``) or ``metric >= limit``, in the metric's units.

    ``scale`` normalises the violation (default |limit|, or 1 if the limit is 0).
    """

    name: str
    metric: str
    limit: float
    upper: bool = True
    scale: float | None = None

    def __post_init__(self):
        if self.metric not in METRIC_OUTPUTS:
            raise ValueError(f"metric must be one of {METRIC_OUTPUTS}; got {self.metric!r}")
        if not np.isfinite(self.limit):
            raise ValueError(f"limit of {self.name} must be finite; got {self.limit}")

    def _scale(self) -> float:
        if self.scale is not None:
            return float(self.scale)
        return abs(float(self.limit)) if self.limit != 0 else 1.0

    def g(self, m):
        """Normalised constraint value, <= 0 where it holds."""
        v = getattr(m, self.metric)
        d = (v - self.limit) if self.upper else (self.limit - v)
        return d / self._scale()


def final_altitude_window(low: float, high: float) -> list[Constraint]:
    """low <= final altitude <= high [length] (a skip-out ends above it)."""
    return [
        Constraint("final_altitude >= low", "final_altitude", low, upper=False, scale=high),
        Constraint("final_altitude <= high", "final_altitude", high, upper=True, scale=high),
    ]


def final_speed_window(low: float, high: float) -> list[Constraint]:
    """low <= final speed <= high [length/time]."""
    return [
        Constraint("final_speed >= low", "final_speed", low, upper=False),
        Constraint("final_speed <= high", "final_speed", high, upper=True),
    ]


def max_load_factor(limit: float) -> Constraint:
    """peak load factor <= limit [g]."""
    return Constraint("peak_load_factor <= limit", "peak_load_factor", limit)


def max_dynamic_pressure(limit: float) -> Constraint:
    """peak dynamic pressure rho V^2 / 2 <= limit [pressure: Pa in SI]."""
    return Constraint("peak_dynamic_pressure <= limit", "peak_dynamic_pressure", limit)


def max_heat_rate(limit: float) -> Constraint:
    """peak heat rate <= limit [power/area] (needs ``vehicle.nose_radius`` or a
    ``vehicle.heating`` model)."""
    return Constraint("peak_heat_rate <= limit", "peak_heat_rate", limit)


def no_skip_out(margin: float, scale: float) -> Constraint:
    """capture margin <= -margin [length]: stays ``margin`` below the interface after the
    first periapsis (see :attr:`jaxentry.Metrics.capture_margin`); ``scale`` [length]."""
    return Constraint("no skip-out", "capture_margin", -margin, upper=True, scale=scale)


@dataclasses.dataclass(frozen=True)
class OptimiseResult:
    """What :func:`optimise_program` returns.

    Attributes:
        vehicle: the vehicle with the optimised program; ``parameters``: its leaves.
        objective: the objective metric's value at the optimum (its own units; for
            ``maximise=True`` the metric itself, not its negative).
        constraints: one dict per constraint: name, metric (a path constraint's
            quantity), value (a path constraint's at its worst node), limit, holds (within
            ``constraint_tol`` of the normalised limit), violation (normalised, >= 0).
        feasible: every constraint holds.
        converged: the outer loop met its tolerances before ``max_outer``.
        history: objective value after each outer iteration.
        multipliers: final Lagrange multipliers (normalised constraints; one per node of
            a path constraint, in the order of ``constraints``).
        gradient_norm: norm of the scaled Lagrangian gradient at the end (stationarity).
        kkt_residual: the KKT residual at the end (see ``kkt_tol``).
        message: why it stopped.
        bank: the optimised bank program (3-DOF), or None.
    """

    vehicle: Vehicle
    parameters: PyTree
    objective: float
    constraints: list
    feasible: bool
    converged: bool
    history: np.ndarray
    multipliers: np.ndarray
    gradient_norm: float
    message: str
    kkt_residual: float = float("nan")
    bank: Any = None


def optimise_program(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    *,
    objective: str = "peak_load_factor",
    maximise: bool = False,
    constraints: Sequence[Constraint | PathConstraint] = (),
    parameters: Callable[[Any], PyTree] | None = None,
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    bank_parameters: Callable[[Any], PyTree] | None = None,
    method: str = "augmented_lagrangian",
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    exit_altitude: Float[ArrayLike, ""] | None = None,
    interface_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    penalty: float = 10.0,
    max_outer: int = 10,
    max_inner: int = 40,
    gtol: float = 1e-8,
    constraint_tol: float = 1e-6,
    kkt_tol: float = 1e-5,
    xtol: float = 1e-8,
) -> OptimiseResult:
    """Optimise the lift program of ``vehicle`` (see the module docstring).

    Arguments:
        objective: a :class:`jaxentry.Metrics` float field (``"peak_load_factor"``,
            ``"heat_load"``, ``"downrange"``...); ``maximise=True`` maximises it.
        constraints: :class:`Constraint` s on metrics (see :func:`final_altitude_window`,
            :func:`final_speed_window`, :func:`max_load_factor`, :func:`max_heat_rate`,
            :func:`max_dynamic_pressure`, :func:`no_skip_out`) and
            :class:`~jaxentry.PathConstraint` s (a limit on the heat rate, load
            factor or dynamic pressure at sample times, e.g.
            :func:`~jaxentry.heat_rate_path`: the form for a limit the optimum
            rides along an arc; each node is one constraint, the states there come from a
            second solve, :func:`jaxentry.solve_exact` with ``times=``).
        parameters: ``where``-function from ``vehicle.aero`` to the leaves to optimise
            (default :func:`jaxentry.programs.default_parameters`; with a ``bank``
            program the default is to keep the aerodynamics fixed); bound them with the
            smooth transforms of :mod:`jaxentry.programs`.
        bank: for a 3-DOF entry (:class:`~jaxentry.EntryState3D`), the bank program (a
            schedule of :mod:`jaxentry.programs`, or a constant angle [rad]), whose
            leaves are optimised too: the objective and constraints may then be the
            lateral metrics (``"crossrange"``, ``"final_latitude"``, ...).
        bank_parameters: ``where``-function from the bank program to the leaves to
            optimise (default: its :func:`~jaxentry.programs.default_parameters`, e.g.
            a constant's value, a schedule's knot values, the reversal switch points);
            ``lambda b: ()`` keeps the bank program fixed.
        method: ``"augmented_lagrangian"``, ``"penalty"`` (quadratic, growing weight) or
            ``"slsqp"`` (scipy's sequential quadratic programming on the same values and
            forward-mode Jacobian, each constraint row linearised on its own: for many
            constraint rows, e.g. path constraints, or limits active along an arc;
            at most ``max_outer * max_inner`` iterations, ``penalty`` unused; stopped
            short on a point that misses a constraint, it returns the best feasible
            iterate it passed through, and its message says so).
        limits: a :class:`jaxentry.Limits`, or its fields as keywords
            (``floor_altitude``, ``exit_altitude``, ``interface_altitude``, ``min_speed``,
            ``max_time``): the flight's limits, as for :func:`jaxentry.metrics` [length,
            length/time, time].
        options: a :class:`jaxentry.SolverOptions` (its adjoint becomes ForwardMode;
            ``stop_at_apex`` and the solver set-up, controller and root finder are kept).
        penalty: initial penalty weight mu (normalised units).
        max_outer, max_inner: outer (multiplier/penalty) and inner (BFGS) iterations.
        gtol: inner stop on the scaled gradient norm.
        constraint_tol: a normalised constraint holds when g <= constraint_tol.
        kkt_tol: the outer loop has converged when the point is feasible and the KKT
            residual -- stationarity ``|grad f + sum lambda_i grad g_i|`` (inf-norm, in
            the scaled parameters and normalised objective) and complementarity
            ``max |lambda_i g_i|`` -- is below it ...
        xtol: ... or, feasible, when an outer iteration moved the scaled parameters by
            less than ``xtol`` (no further progress is possible at this precision).

    Returns:
        :class:`OptimiseResult`; ``converged`` and ``message`` say which test was met.
    """
    if objective not in METRIC_OUTPUTS:
        raise ValueError(f"objective must be one of {METRIC_OUTPUTS}; got {objective!r}")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}; got {method!r}")
    for name, v in (("max_outer", max_outer), ("max_inner", max_inner)):
        if not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be an int >= 1; got {v!r}")
    if not penalty > 0:
        raise ValueError(f"penalty must be > 0; got {penalty}")
    cons = tuple(constraints)
    for c in cons:
        if not isinstance(c, (Constraint, PathConstraint)):
            raise TypeError(
                f"constraints must be Constraint or PathConstraint objects; got {type(c).__name__}"
            )
    metric_cons = [c for c in cons if isinstance(c, Constraint)]
    paths = [c for c in cons if isinstance(c, PathConstraint)]
    if not isinstance(entry, EntryState3D):
        lateral = [m for m in (objective, *(c.metric for c in metric_cons)) if m in LATERAL_OUTPUTS]
        if lateral:
            raise ValueError(
                f"{lateral[0]!r} is a metric of the 3-DOF model: give an EntryState3D entry "
                "(and a bank program, bank=)"
            )
    if bank is not None and not isinstance(bank, AbstractSchedule):
        bank = ConstantSchedule(bank)  # a constant angle: its value is a parameter
    if bank is None and bank_parameters is not None:
        raise ValueError("bank_parameters needs a bank program (bank=, a 3-DOF entry)")
    if parameters is not None:
        where = parameters
    elif bank is None:
        where = default_parameters
    else:
        where = lambda aero: ()  # noqa: E731 - a bank program: the aerodynamics stay fixed
    bank_where = default_parameters if bank_parameters is None else bank_parameters
    start = (where(vehicle.aero), () if bank is None else bank_where(bank))
    x0, unravel = ravel_pytree(start)
    if x0.size == 0:
        raise ValueError("nothing to optimise: parameters and bank_parameters select no leaves")
    opts = resolve_options(options, {}, "optimise_program")
    check_pressure_outputs([objective], opts.use_fast_kernel, "objective")
    check_pressure_outputs([c.metric for c in metric_cons], opts.use_fast_kernel, "constraints")
    if any(c.quantity == "heat_rate" for c in paths) and not vehicle.has_heating:
        raise ValueError("a heat_rate path constraint needs vehicle.nose_radius or vehicle.heating")
    opts_fwd = opts.replace(adjoint=diffrax.ForwardMode())
    lim = resolve_limits(
        limits,
        dict(floor_altitude=floor_altitude, exit_altitude=exit_altitude,
             interface_altitude=interface_altitude, min_speed=min_speed, max_time=max_time),
        "optimise_program",
    )  # fmt: skip
    sign = -1.0 if maximise else 1.0

    programs = FreeParameters(where, None if bank is None else bank_where, pair=True)

    def rebuilt(x):
        """The vehicle and bank program with the parameters ``x``."""
        return programs.rebuilt(vehicle, bank, unravel(x))

    # the path constraints' nodes: one solve at the union of their times
    nodes = np.unique(np.concatenate([np.asarray(c.times) for c in paths])) if paths else None
    node_index = [np.searchsorted(nodes, c.times) for c in paths]
    rows_of = [1 if isinstance(c, Constraint) else len(c.times) for c in cons]

    def values(x, o):
        v, b = rebuilt(x)
        m = metrics(planet, v, entry, bank=b, options=o, limits=lim)
        parts = [jnp.atleast_1d(getattr(m, objective))]
        if paths:
            traj = solve_exact(planet, v, entry, bank=b, times=nodes, options=o, limits=lim)
            problem = EntryProblem(planet, v, entry)
            quantity = {q: path_quantity(problem, traj, q) for q in {c.quantity for c in paths}}
        k = 0
        for c in cons:
            if isinstance(c, Constraint):
                parts.append(jnp.atleast_1d(c.g(m)))
            else:
                i = node_index[k]
                parts.append(c.g(quantity[c.quantity][i], traj.reached[i]))
                k += 1
        return jnp.concatenate(parts)

    x0 = np.asarray(x0)
    n_par, n_val = x0.size, 1 + sum(rows_of)
    if method == "slsqp":
        jac = eqx.filter_jit(_jacobian(values, opts_fwd))
        y0, J0 = (np.asarray(a) for a in jac(np.zeros(n_par), x0, np.ones(n_par)))
        f_scale, scale = _scaling(y0, J0, cons)
        out = slsqp(
            lambda z: tuple(np.asarray(a) for a in jac(z, x0, scale)),
            n_par, n_val - 1, sign, f_scale, max_outer * max_inner, _SLSQP_FTOL, constraint_tol,
        )  # fmt: skip
        z, y, lam, kkt = out.z, out.y, out.multipliers, out.kkt
        gnorm, history = out.gradient_norm, out.history
        feasible = float(np.max(y[1:], initial=-np.inf)) <= constraint_tol
        converged = out.success and feasible and np.isfinite(y).all()
        message = f"SLSQP: {out.message} (KKT residual {kkt:.1e})"
        return _result(
            x0 + scale * z, y, cons, rows_of, constraint_tol, rebuilt, unravel, bank,
            history, lam, gnorm, kkt, converged, message,
        )  # fmt: skip
    inner = _inner_solver(values, opts_fwd, sign, method, max_inner, gtol)

    def solve(z, lam, mu, scale, f_scale, max_iterations):
        out = inner(
            jnp.asarray(z), jnp.asarray(lam, dtype=float).reshape(n_val - 1),
            jnp.asarray(mu, dtype=float), jnp.asarray(x0), jnp.asarray(scale),
            jnp.asarray(f_scale, dtype=float), jnp.asarray(max_iterations),
        )  # fmt: skip
        return tuple(np.asarray(v) for v in out)

    # values and Jacobian (in x) at the start: the jitted inner solve stopped after its
    # first evaluation (one compilation serves both; the forward-mode solve's values are
    # the plain solve's, only the adjoint differs)
    _, _, y0, J0 = solve(np.zeros(n_par), np.zeros(n_val - 1), penalty, np.ones(n_par), 1.0, 0)
    f_scale, scale = _scaling(y0, J0, cons)

    lam = np.zeros(n_val - 1)
    mu = float(penalty)
    z = np.zeros_like(x0)
    history, message, converged = [], "max_outer reached", False
    viol_prev = np.inf
    gnorm = np.inf
    kkt = np.inf
    for _ in range(max_outer):
        z_prev = z
        z, gnorm, y, Jz = solve(z, lam, mu, scale, f_scale, max_inner)
        gnorm = float(gnorm)
        df, dg = sign * Jz[0] / f_scale, Jz[1:]
        g = y[1:]
        history.append(float(y[0]))
        viol = float(np.max(np.maximum(g, 0.0))) if len(g) else 0.0
        if method == "augmented_lagrangian":
            lam = np.maximum(0.0, lam + mu * g)
        else:
            lam = mu * np.maximum(0.0, g)  # the penalty's multiplier estimate
        stationarity = df + (lam @ dg if len(g) else 0.0)
        complementarity = float(np.max(np.abs(lam * g))) if len(g) else 0.0
        kkt = max(float(np.max(np.abs(stationarity))), complementarity)
        step = float(np.max(np.abs(z - z_prev)))
        feasible = viol <= constraint_tol and np.isfinite(y).all()
        if feasible and kkt <= kkt_tol:
            converged, message = True, f"KKT conditions met (residual {kkt:.1e})"
            break
        if feasible and step <= xtol:
            converged = True
            message = f"feasible, step {step:.1e} below xtol (KKT residual {kkt:.1e})"
            break
        if viol > 0.25 * viol_prev or method == "penalty":
            mu *= 10.0
        viol_prev = viol
    if not converged:
        message = f"max_outer reached (KKT residual {kkt:.1e})"
    return _result(
        x0 + scale * z, y, cons, rows_of, constraint_tol, rebuilt, unravel, bank,
        history, lam, gnorm, kkt, converged, message,
    )  # fmt: skip


def _scaling(y0, J0, cons):
    """The objective's scale and the parameters' (1 / the largest first derivative of
    the normalised objective and constraints)."""
    f0 = float(y0[0])
    f_scale = abs(f0) if f0 != 0 and np.isfinite(f0) else 1.0
    col = np.abs(J0[0]) / f_scale
    if cons:
        col = np.maximum(col, np.max(np.abs(J0[1:]), axis=0))
    col = np.where(np.isfinite(col), col, 0.0)
    return f_scale, np.where(col > 0, 1.0 / np.where(col > 0, col, 1.0), 1.0)


def _result(
    x, y, cons, rows_of, constraint_tol, rebuilt, unravel, bank,
    history, lam, gnorm, kkt, converged, message,
) -> OptimiseResult:  # fmt: skip
    """The result table at the parameters ``x`` with values ``y``."""
    m_vals = y[1:]
    rows = []
    per_constraint = np.split(m_vals, np.cumsum(rows_of)[:-1]) if cons else []
    for c, gv in zip(cons, per_constraint, strict=True):
        worst = float(np.max(gv))  # a path constraint's worst node
        value = c.limit + (worst * c._scale() if c.upper else -worst * c._scale())
        rows.append(
            {
                "name": c.name,
                "metric": c.metric if isinstance(c, Constraint) else c.quantity,
                "value": float(value),
                "limit": float(c.limit),
                "holds": bool(worst <= constraint_tol),
                "violation": float(max(worst, 0.0)),
            }
        )
    fitted, fitted_bank = rebuilt(jnp.asarray(x))
    aero_x, bank_x = unravel(jnp.asarray(x))
    return OptimiseResult(
        vehicle=fitted,
        # the aero leaves (as before), or with a bank program (aero, bank) leaves
        parameters=aero_x if bank is None else (aero_x, bank_x),
        objective=float(y[0]),
        constraints=rows,
        feasible=all(r["holds"] for r in rows),
        converged=converged,
        history=np.asarray(history),
        multipliers=lam,
        gradient_norm=float(gnorm),
        message=message,
        kkt_residual=float(kkt),
        bank=fitted_bank,
    )


_METHODS = ("augmented_lagrangian", "penalty", "slsqp")
# SLSQP's stop on the change of the normalised objective (its scale is the start's |f|)
_SLSQP_FTOL = 1e-10
_MAX_BACKTRACKS = 30  # halvings of the BFGS step before the line search gives up
# optimistix's own (Cauchy) test for the inner solves, at machine precision: the step and
# the change of the Lagrangian both below 1e-14 (absolute and relative) -- no progress left
_INNER_CAUCHY_TOL = 1e-14
_RUNNING, _GTOL, _MAX_INNER, _LINE_SEARCH, _NONFINITE, _CAUCHY = range(6)


class _InnerState(eqx.Module):
    inner: Any  # optimistix's quasi-Newton state
    reason: Array
    rejections: Array


class _TestedBFGS(optx.AbstractMinimiser):
    """``optx.BFGS`` (Armijo backtracking, halving, slope 1e-4) stopped on the scaled
    gradient norm (``gtol``), after ``max_iterations`` accepted steps, after
    ``_MAX_BACKTRACKS`` rejected trials in a row, or on a non-finite value: the tests of
    the NumPy BFGS this replaces; optimistix's own test stays, at machine precision."""

    bfgs: optx.BFGS
    gtol: float
    max_iterations: Array

    @property
    def rtol(self):
        return self.bfgs.rtol

    @property
    def atol(self):
        return self.bfgs.atol

    @property
    def norm(self):
        return self.bfgs.norm

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        inner = self.bfgs.init(fn, y, args, options, f_struct, aux_struct, tags)
        return _InnerState(inner, jnp.array(_RUNNING), jnp.array(0))

    def step(self, fn, y, args, options, state, tags):
        old = state.inner
        y_new, new, aux = self.bfgs.step(fn, y, args, options, old, tags)
        accepted = new.num_accepted_steps > old.num_accepted_steps
        rejections = jnp.where(accepted, 0, state.rejections + 1)
        f, grad = new.f_info.f, new.f_info.grad
        reason = jnp.array(_RUNNING)
        for test, code in (
            (jnp.linalg.norm(grad) <= self.gtol, _GTOL),
            (~jnp.isfinite(f), _NONFINITE),
            (new.num_accepted_steps - 1 >= self.max_iterations, _MAX_INNER),
            (rejections >= _MAX_BACKTRACKS, _LINE_SEARCH),
            (accepted & new.terminate, _CAUCHY),
        )[::-1]:
            reason = jnp.where(test, code, reason)
        return y_new, _InnerState(new, reason, rejections), aux

    def terminate(self, fn, y, args, options, state, tags):
        return state.reason != _RUNNING, optx.RESULTS.successful

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        return y, aux, {}


def _jacobian(values, opts_fwd):
    """``(z, x0, scale) -> (y, dy/dz)``: the metric vector at x = x0 + scale z and its
    Jacobian in z, by ``jax.jacfwd`` (forward mode through the solver)."""
    # jitted on its own so that its trace (and that of its JVP) is reused by the several
    # traces optimistix makes of the Lagrangian
    values_fwd = eqx.filter_jit(lambda x: values(x, opts_fwd))

    def jac_values(z, x0, scale):
        def both(zz):
            v = values_fwd(x0 + scale * zz)
            return v, v

        Jz, y = jax.jacfwd(both, has_aux=True)(z)
        return y, Jz

    return jac_values


def _inner_solver(values, opts_fwd, sign, method, max_inner, gtol):
    """The jitted inner solve of the augmented Lagrangian (or penalty) in the scaled
    parameters z (x = x0 + scale z), by ``optx.minimise`` with :class:`_TestedBFGS`:
    ``(z, lam, mu, x0, scale, f_scale, max_iterations) -> (z, |grad|, y, dy/dz)`` with
    y the metric vector (objective, normalised constraints) at the returned z.

    The metrics' Jacobian is formed once per evaluation by ``jax.jacfwd`` (forward mode,
    ``diffrax.ForwardMode``) in the JVP rule of the metric vector, so optimistix's
    gradient (a transposed JVP) costs no reverse-mode pass through the solver, and the
    Jacobian comes back as auxiliary output (for the multipliers and the KKT test).
    """

    jac_values = _jacobian(values, opts_fwd)

    @eqx.filter_custom_jvp
    def scaled_values(z, x0, scale):
        return jac_values(z, x0, scale)

    @scaled_values.def_jvp
    def _scaled_values_jvp(primals, tangents):
        z, x0, scale = primals
        tz, t0, ts = tangents
        if t0 is not None or ts is not None:
            raise NotImplementedError("the inner solve differentiates in z only")
        y, Jz = jac_values(z, x0, scale)
        # dy/dz is auxiliary output: its own tangent is not formed
        return (y, Jz), (None if tz is None else Jz @ tz, None)

    def lagrangian(z, a):
        lam, mu, x0, scale, f_scale = a
        y, Jz = scaled_values(z, x0, scale)
        f, g = sign * y[0] / f_scale, y[1:]
        if method == "augmented_lagrangian":
            t = jnp.maximum(0.0, g + lam / mu)
            val = f + 0.5 * mu * jnp.sum(t**2 - (lam / mu) ** 2)
        else:
            val = f + 0.5 * mu * jnp.sum(jnp.maximum(0.0, g) ** 2)
        return val, (y, Jz)

    bfgs = optx.BFGS(rtol=_INNER_CAUCHY_TOL, atol=_INNER_CAUCHY_TOL)
    bfgs = eqx.tree_at(
        lambda b: b.search, bfgs, optx.BacktrackingArmijo(decrease_factor=0.5, slope=1e-4)
    )

    @eqx.filter_jit
    def solve(z, lam, mu, x0, scale, f_scale, max_iterations):
        sol = optx.minimise(
            lagrangian,
            _TestedBFGS(bfgs, gtol=gtol, max_iterations=max_iterations),
            z,
            (lam, mu, x0, scale, f_scale),
            has_aux=True,
            max_steps=(max_inner + 1) * (_MAX_BACKTRACKS + 1),
            throw=False,
        )
        st = sol.state.inner  # at the last accepted point (= sol.value)
        y, Jz = st.aux
        return sol.value, jnp.linalg.norm(st.f_info.grad), y, Jz

    return solve
