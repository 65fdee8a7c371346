"""Shaping a lift program: :func:`optimise_program`.

Minimise the peak load factor or the heat load, or maximise downrange (any float field of
:class:`jaxentry.Metrics`, in fact), subject to inequality constraints on metrics -- final
altitude and speed windows, load and heat-rate limits, no skip-out -- by an augmented
Lagrangian (Rockafellar's form for inequalities) or a quadratic penalty.

The metrics come from :func:`jaxentry.metrics`, whose peaks are the solver's own
root-found extrema of the load factor and heat rate, so the peak is a smooth function of
the parameters wherever the maximising peak is unique (Danskin); no sampling-based max
is involved. Gradients are forward mode (``jax.jacfwd`` with ``diffrax.ForwardMode``),
cheapest for the few parameters a program has. The inner problems are solved by BFGS
with an Armijo backtracking line search on parameters scaled by the initial gradient.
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
from jax.flatten_util import ravel_pytree
from jaxtyping import ArrayLike, Float, PyTree

from ..models._planet import Planet
from ..models._programs import default_parameters
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ..solvers._metrics import MetricsOptions, metrics
from ._sensitivity import METRIC_OUTPUTS

__all__ = [
    "Constraint",
    "OptimiseResult",
    "optimise_program",
    "final_altitude_window",
    "final_speed_window",
    "max_load_factor",
    "max_heat_rate",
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


def max_heat_rate(limit: float) -> Constraint:
    """peak heat rate <= limit [power/area] (needs ``vehicle.nose_radius``)."""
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
        constraints: one dict per constraint: name, metric, value, limit, holds (within
            ``constraint_tol`` of the normalised limit), violation (normalised, >= 0).
        feasible: every constraint holds.
        converged: the outer loop met its tolerances before ``max_outer``.
        history: objective value after each outer iteration.
        multipliers: final Lagrange multipliers (normalised constraints).
        gradient_norm: norm of the scaled Lagrangian gradient at the end (stationarity).
        kkt_residual: the KKT residual at the end (see ``kkt_tol``).
        message: why it stopped.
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


def optimise_program(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    objective: str = "peak_load_factor",
    maximise: bool = False,
    constraints: Sequence[Constraint] = (),
    parameters: Callable[[Any], PyTree] | None = None,
    method: str = "augmented_lagrangian",
    floor_altitude: Float[ArrayLike, ""] = 0.0,
    exit_altitude: Float[ArrayLike, ""] | None = None,
    interface_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    options: MetricsOptions | None = None,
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
        constraints: :class:`Constraint` s (see :func:`final_altitude_window`,
            :func:`final_speed_window`, :func:`max_load_factor`, :func:`max_heat_rate`,
            :func:`no_skip_out`).
        parameters: ``where``-function from ``vehicle.aero`` to the leaves to optimise
            (default :func:`jaxentry.programs.default_parameters`); bound them with the
            smooth transforms of :mod:`jaxentry.programs`.
        method: ``"augmented_lagrangian"`` or ``"penalty"`` (quadratic, growing weight).
        floor_altitude, exit_altitude, interface_altitude, min_speed, max_time: the
            flight's limits, as for :func:`jaxentry.metrics` [length, length/time, time].
        options: :class:`jaxentry.MetricsOptions` (its adjoint becomes ForwardMode;
            ``stop_at_apex`` and the solver set-up are kept).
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
    if method not in ("augmented_lagrangian", "penalty"):
        raise ValueError(f"method must be 'augmented_lagrangian' or 'penalty'; got {method!r}")
    for name, v in (("max_outer", max_outer), ("max_inner", max_inner)):
        if not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be an int >= 1; got {v!r}")
    if not penalty > 0:
        raise ValueError(f"penalty must be > 0; got {penalty}")
    cons = tuple(constraints)
    where = default_parameters if parameters is None else parameters
    x0, unravel = ravel_pytree(where(vehicle.aero))
    opts = MetricsOptions() if options is None else options
    opts_fwd = dataclasses.replace(opts, adjoint=diffrax.ForwardMode())
    limits = dict(
        floor_altitude=floor_altitude,
        exit_altitude=exit_altitude,
        interface_altitude=interface_altitude,
        min_speed=min_speed,
        max_time=max_time,
    )
    limits = {k: jnp.asarray(float(v)) for k, v in limits.items() if v is not None}
    sign = -1.0 if maximise else 1.0

    def values(x, o):
        v = eqx.tree_at(lambda v: where(v.aero), vehicle, unravel(x))
        m = metrics(planet, v, entry, options=o, **limits)
        g = jnp.stack([c.g(m) for c in cons]) if cons else jnp.zeros(0)
        return jnp.concatenate([jnp.atleast_1d(getattr(m, objective)), g])

    evaluate = eqx.filter_jit(lambda x: values(x, opts))

    def both(x):
        y = values(x, opts_fwd)
        return y, y

    jac_and_value = eqx.filter_jit(jax.jacfwd(both, has_aux=True))

    def jac(x):
        return jac_and_value(x)[0]

    f0 = float(evaluate(x0)[0])
    f_scale = abs(f0) if f0 != 0 and np.isfinite(f0) else 1.0
    J0 = np.asarray(jac(x0))
    col = np.abs(J0[0]) / f_scale
    if cons:
        col = np.maximum(col, np.max(np.abs(J0[1:]), axis=0))
    scale = np.where(col > 0, 1.0 / np.where(col > 0, col, 1.0), 1.0)
    x0 = np.asarray(x0)

    lam = np.zeros(len(cons))
    mu = float(penalty)

    def lagrangian(z, lam, mu):
        x = x0 + scale * z
        J, y = jac_and_value(jnp.asarray(x))
        J, y = np.asarray(J) * scale[None, :], np.asarray(y)
        f, df = sign * y[0] / f_scale, sign * J[0] / f_scale
        g, dg = y[1:], J[1:]
        if method == "augmented_lagrangian":
            t = np.maximum(0.0, g + lam / mu)
            val = f + 0.5 * mu * float(np.sum(t**2 - (lam / mu) ** 2))
        else:
            t = np.maximum(0.0, g)
            val = f + 0.5 * mu * float(np.sum(t**2))
        grad = df + mu * (t @ dg if len(g) else 0.0)
        return val, grad, (y, df, dg)

    z = np.zeros_like(x0)
    history, message, converged = [], "max_outer reached", False
    viol_prev = np.inf
    gnorm = np.inf
    kkt = np.inf
    for _ in range(max_outer):
        z_prev = z
        z, gnorm, (y, df, dg) = _bfgs(
            lambda z, lam=lam, mu=mu: lagrangian(z, lam, mu), z, max_inner, gtol
        )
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
    x = x0 + scale * z
    y = np.asarray(evaluate(jnp.asarray(x)))
    m_vals = y[1:]
    rows = []
    for c, gv in zip(cons, m_vals, strict=True):
        value = c.limit + (gv * c._scale() if c.upper else -gv * c._scale())
        rows.append(
            {
                "name": c.name,
                "metric": c.metric,
                "value": float(value),
                "limit": float(c.limit),
                "holds": bool(gv <= constraint_tol),
                "violation": float(max(gv, 0.0)),
            }
        )
    fitted = eqx.tree_at(lambda v: where(v.aero), vehicle, unravel(jnp.asarray(x)))
    return OptimiseResult(
        vehicle=fitted,
        parameters=unravel(jnp.asarray(x)),
        objective=float(y[0]),
        constraints=rows,
        feasible=all(r["holds"] for r in rows),
        converged=converged,
        history=np.asarray(history),
        multipliers=lam,
        gradient_norm=float(gnorm),
        message=message,
        kkt_residual=float(kkt),
    )


def _bfgs(fun, z, max_it, gtol):
    """Minimise ``fun(z) -> (value, grad, aux)`` by BFGS with Armijo backtracking."""
    f, g, aux = fun(z)
    n = z.size
    H = np.eye(n)
    for _ in range(max_it):
        gn = float(np.linalg.norm(g))
        if gn <= gtol or not np.isfinite(f):
            break
        p = -H @ g
        if g @ p >= 0:  # not a descent direction: reset
            H = np.eye(n)
            p = -g
        t, accepted = 1.0, False
        for _ in range(30):
            z_new = z + t * p
            f_new, g_new, aux_new = fun(z_new)
            if np.isfinite(f_new) and f_new <= f + 1e-4 * t * (g @ p):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            break
        s, yv = z_new - z, g_new - g
        sy = float(s @ yv)
        if sy > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(yv)):
            rho = 1.0 / sy
            eye = np.eye(n)
            H = (eye - rho * np.outer(s, yv)) @ H @ (eye - rho * np.outer(yv, s)) + rho * np.outer(
                s, s
            )
        z, f, g, aux = z_new, f_new, g_new, aux_new
    return z, float(np.linalg.norm(g)), aux
