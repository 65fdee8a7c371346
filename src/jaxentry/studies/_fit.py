"""Fitting a lift program to a target trajectory: :func:`fit_lift_program`.

The loss is the least-squares misfit of speeds and flight-path angles at the target's
altitudes (or times), each normalised by a scale (``FitTarget.speed_scale``,
``FitTarget.angle_scale``). Methods:

* ``"lm"`` (default): Levenberg-Marquardt with Marquardt's column scaling, so the result
  does not depend on the parameters' units (the paper's C_L coefficients differ by six
  orders of magnitude). The Jacobian comes from ``jax.jacfwd`` through the solver
  (``diffrax.ForwardMode`` for the exact solve), cheapest for few parameters.
* ``"lbfgs"`` and ``"adam"``: optax, on parameters rescaled by the initial Jacobian's
  column norms, with reverse-mode gradients.

The model is the exact solver (``"exact"``), the series (``"series"``, cheap, needs
:func:`jaxentry.solve_series`), or ``"series+exact"`` (series first, then exact from there).
Every method stops on a tolerance (loss, relative loss reduction, step, gradient) or on
``max_iterations``, and says which.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jax.flatten_util import ravel_pytree
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..core._validate import as_float, check_positive
from ..models._planet import Planet
from ..models._programs import default_parameters
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._trajectory import Trajectory

__all__ = ["FitTarget", "FitResult", "fit_lift_program", "MODELS", "METHODS"]

MODELS = ("exact", "series", "series+exact")
METHODS = ("lm", "lbfgs", "adam")
_BIG = 1e3  # residual given to points a trial trajectory did not reach (per component)


class FitTarget(eqx.Module):
    """Speeds and flight-path angles to fit, at altitudes or at times.

    Attributes:
        altitudes: [length], strictly descending (or ``None`` when ``times`` is given).
        times: [time] since entry, strictly increasing (or ``None``).
        speed: target speeds [length/time], shape (n,).
        flight_path_angle: target angles [rad] (negative below the horizontal).
        speed_scale: residual divisor for speeds [length/time] (default 1e-3 of the first
            target speed).
        angle_scale: residual divisor for angles [rad] (default 1e-3 rad = 0.057 deg).
    """

    altitudes: Float[Array, " n"] | None
    times: Float[Array, " n"] | None
    speed: Float[Array, " n"]
    flight_path_angle: Float[Array, " n"]
    speed_scale: Float[Array, ""]
    angle_scale: Float[Array, ""]

    def __init__(
        self,
        speed: Float[ArrayLike, " n"],
        flight_path_angle: Float[ArrayLike, " n"],
        *,
        altitudes: Float[ArrayLike, " n"] | None = None,
        times: Float[ArrayLike, " n"] | None = None,
        speed_scale: Float[ArrayLike, ""] | None = None,
        angle_scale: Float[ArrayLike, ""] = 1e-3,
    ):
        if (altitudes is None) == (times is None):
            raise ValueError("give exactly one of altitudes or times")
        self.speed = as_float(speed)
        self.flight_path_angle = as_float(flight_path_angle)
        self.altitudes = None if altitudes is None else as_float(altitudes)
        self.times = None if times is None else as_float(times)
        where = self.altitudes if self.altitudes is not None else self.times
        n = self.speed.shape
        if self.speed.ndim != 1 or self.flight_path_angle.shape != n or where.shape != n:
            raise ValueError(
                "speed, flight_path_angle and altitudes/times must be 1-D of one length; got "
                f"{self.speed.shape}, {self.flight_path_angle.shape}, {where.shape}"
            )
        self.speed_scale = as_float(1e-3 * self.speed[0] if speed_scale is None else speed_scale)
        self.angle_scale = as_float(angle_scale)
        check_positive("speed_scale", self.speed_scale, unit="(length/time)")
        check_positive("angle_scale", self.angle_scale, unit="(rad)")

    @classmethod
    def from_trajectory(cls, trajectory: Trajectory, *, at: str = "altitude", **kw) -> FitTarget:
        """A target from a (single, unbatched) trajectory's outputs, at its altitudes or times."""
        if at not in ("altitude", "time"):
            raise ValueError(f"at must be 'altitude' or 'time'; got {at!r}")
        if not bool(np.all(np.asarray(trajectory.reached))):
            raise ValueError("trajectory has points that were not reached (NaN); drop them")
        key = "altitudes" if at == "altitude" else "times"
        where = trajectory.altitude if at == "altitude" else trajectory.time
        return cls(trajectory.speed, trajectory.flight_path_angle, **{key: where}, **kw)


@dataclasses.dataclass(frozen=True)
class FitResult:
    """What :func:`fit_lift_program` returns.

    Attributes:
        vehicle: the vehicle with the fitted program.
        parameters: the fitted leaves (the structure ``parameters=`` selects).
        loss_history: loss after each iteration (index 0: the start), numpy array.
        loss: final loss 0.5 * sum(residual**2).
        residual: final normalised residuals (speeds first, then angles).
        speed_residual: model - target speeds [length/time].
        angle_residual: model - target angles [rad].
        iterations: iterations used (all stages).
        converged: whether a tolerance (not the iteration limit) stopped it.
        message: which criterion stopped it, per stage.
        stages: (model, method, iterations) per stage.
    """

    vehicle: Vehicle
    parameters: PyTree[Array]
    loss_history: np.ndarray
    loss: float
    residual: np.ndarray
    speed_residual: np.ndarray
    angle_residual: np.ndarray
    iterations: int
    converged: bool
    message: str
    stages: tuple


class _Args(eqx.Module):
    planet: Planet
    vehicle: Vehicle
    entry: EntryState
    target: FitTarget


def _model_trajectory(args: _Args, vehicle: Vehicle, model: str, forward: bool, kw: dict):
    tgt = args.target
    if model == "exact":
        return solve_exact(
            args.planet,
            vehicle,
            args.entry,
            altitudes=tgt.altitudes,
            times=tgt.times,
            adjoint=diffrax.ForwardMode() if forward else None,
            **kw,
        )
    from ..solvers import _series  # noqa: PLC0415  (written by another module; imported lazily)

    return _series.solve_series(args.planet, vehicle, args.entry, altitudes=tgt.altitudes, **kw)


def _residual_fn(where, unravel, model, forward, kw):
    def residual(x, args: _Args):
        vehicle = eqx.tree_at(lambda v: where(v.aero), args.vehicle, unravel(x))
        tr = _model_trajectory(args, vehicle, model, forward, kw)
        tgt = args.target
        rv = (tr.speed - tgt.speed) / tgt.speed_scale
        rg = (tr.flight_path_angle - tgt.flight_path_angle) / tgt.angle_scale
        r = jnp.concatenate([rv, rg])
        ok = jnp.concatenate([tr.reached, tr.reached]) & jnp.isfinite(r)
        return jnp.where(ok, r, _BIG), ok

    return residual


def fit_lift_program(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    target: FitTarget,
    *,
    parameters: Callable[[Any], PyTree[Array]] | None = None,
    model: str = "exact",
    method: str = "lm",
    max_iterations: int = 100,
    loss_tol: float = 1e-24,
    ftol: float = 1e-14,
    xtol: float = 1e-12,
    gtol: float = 1e-10,
    learning_rate: float = 1e-2,
    series_iterations: int | None = None,
    solver_options: dict | None = None,
    series_options: dict | None = None,
) -> FitResult:
    """Fit the lift program of ``vehicle`` to ``target``.

    Arguments:
        planet, vehicle, entry: the problem (user's units); ``vehicle.aero`` holds the
            starting program.
        target: a :class:`FitTarget` (speeds and angles at altitudes or times).
        parameters: ``where``-function from ``vehicle.aero`` to the leaves to fit (as for
            :func:`equinox.tree_at`); default :func:`jaxentry.programs.default_parameters`.
        model: ``"exact"``, ``"series"`` (altitude targets only) or ``"series+exact"``.
        method: ``"lm"`` (Levenberg-Marquardt, forward-mode Jacobian), ``"lbfgs"`` or
            ``"adam"`` (optax, reverse-mode gradient).
        max_iterations: per stage.
        loss_tol: stop when the loss 0.5 |r|^2 falls below it.
        ftol: stop when an accepted step reduces the loss by less than ``ftol`` relative.
        xtol: stop when the scaled step is below ``xtol`` relative to the scaled parameters.
        gtol: stop when the gradient is orthogonal to the residual to within ``gtol``:
            max_j |J_j . r| / (|J_j| |r|) <= gtol ("lm"; MINPACK's criterion), or the scaled
            gradient's largest component is below it (optax methods).
        learning_rate: for ``"adam"`` (in scaled parameters; the L-BFGS line search needs none).
        series_iterations: iterations of the series stage of ``"series+exact"``
            (default ``max_iterations``).
        solver_options: keyword arguments for :func:`jaxentry.solve_exact` (e.g. rtol).
        series_options: keyword arguments for ``jaxentry.solve_series`` (e.g. order).

    Returns:
        A :class:`FitResult`.
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}; got {model!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not isinstance(max_iterations, int) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an int >= 1; got {max_iterations!r}")
    if model != "exact" and target.times is not None:
        raise ValueError("model='series' needs a target at altitudes (the series has no time axis)")
    where = default_parameters if parameters is None else parameters
    p0 = where(vehicle.aero)
    x0, unravel = ravel_pytree(p0)
    if x0.size == 0:
        raise ValueError("parameters selects no array leaves")
    args = _Args(planet, vehicle, entry, target)
    stages = ["series", "exact"] if model == "series+exact" else [model]
    x = x0
    history: list[float] = []
    messages, stage_info, converged, total = [], [], False, 0
    for k, stage in enumerate(stages):
        kw = dict(series_options or {}) if stage == "series" else dict(solver_options or {})
        n_it = max_iterations
        if stage == "series" and model == "series+exact" and series_iterations is not None:
            n_it = series_iterations
        run = _lm if method == "lm" else _optax
        x, hist, conv, msg = run(
            x, args, where, unravel, stage, kw, n_it, loss_tol, ftol, xtol, gtol, method,
            learning_rate,
        )  # fmt: skip
        history += hist if k == 0 else hist[1:]
        stage_info.append((stage, method, len(hist) - 1))
        messages.append(f"{stage}: {msg}")
        total += len(hist) - 1
        converged = conv
    # final residual with the last stage's model
    _, (r, ok) = _cached_jacobian(where, unravel, stages[-1], kw)(jnp.asarray(x), args)
    r = np.asarray(r)
    n = target.speed.shape[0]
    fitted = eqx.tree_at(lambda v: where(v.aero), vehicle, unravel(x))
    r_out = np.where(np.asarray(ok), r, np.nan)
    return FitResult(
        vehicle=fitted,
        parameters=unravel(x),
        loss_history=np.asarray(history),
        loss=float(0.5 * np.sum(r**2)),
        residual=r_out,
        speed_residual=r_out[:n] * float(target.speed_scale),
        angle_residual=r_out[n:] * float(target.angle_scale),
        iterations=total,
        converged=bool(converged),
        message="; ".join(messages),
        stages=tuple(stage_info),
    )


_JAC_CACHE: dict = {}


def _cached_jacobian(where, unravel, model, kw):
    """The jitted (J, (r, ok)) function, reused between calls with the same structure."""
    try:
        key = (where, unravel, model, tuple(sorted(kw.items())))
        hash(key)
    except TypeError:
        key = None
    if key is not None and key in _JAC_CACHE:
        return _JAC_CACHE[key]
    res = _residual_fn(where, unravel, model, True, kw)

    def with_aux(x, a):
        r, ok = res(x, a)
        return r, (r, ok)

    jac = eqx.filter_jit(jax.jacfwd(with_aux, has_aux=True))
    if key is not None:
        if len(_JAC_CACHE) > 32:
            _JAC_CACHE.clear()
        _JAC_CACHE[key] = jac
    return jac


def _lm(x, args, where, unravel, model, kw, max_it, loss_tol, ftol, xtol, gtol, method, lr):
    """Levenberg-Marquardt (Nielsen's damping update, Marquardt column scaling)."""
    jac = _cached_jacobian(where, unravel, model, kw)
    J, (r, _) = jac(x, args)
    J, r, x = np.asarray(J), np.asarray(r), np.asarray(x)
    f = 0.5 * float(r @ r)
    hist = [f]
    d = np.linalg.norm(J, axis=0)
    d = np.where(d > 0, d, 1.0)
    lam, nu = 1e-3, 2.0
    for _ in range(max_it):
        if f <= loss_tol:
            return x, hist, True, f"loss {f:.3g} <= loss_tol"
        d = np.maximum(d, np.linalg.norm(J, axis=0))
        Js = J / d
        g = Js.T @ r
        cos = np.max(np.abs(g)) / max(np.sqrt(2.0 * f), 1e-300)
        if cos <= gtol:
            return x, hist, True, f"gradient cosine {cos:.3g} <= gtol"
        m = Js.shape[1]
        A = np.vstack([Js, np.sqrt(lam) * np.eye(m)])
        b = np.concatenate([-r, np.zeros(m)])
        z = np.linalg.lstsq(A, b, rcond=None)[0]
        pred = f - 0.5 * float(np.sum((Js @ z + r) ** 2))
        x_new = x + z / d
        J_new, (r_new, _) = jac(jnp.asarray(x_new), args)
        r_new = np.asarray(r_new)
        f_new = 0.5 * float(r_new @ r_new)
        rho = (f - f_new) / pred if pred > 0 else -1.0
        if np.isfinite(f_new) and rho > 0:
            small_step = np.linalg.norm(z) <= xtol * (np.linalg.norm(d * x) + xtol)
            small_gain = (f - f_new) <= ftol * f
            x, J, r, f = x_new, np.asarray(J_new), r_new, f_new
            hist.append(f)
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if small_step:
                return x, hist, True, "scaled step <= xtol"
            if small_gain:
                return x, hist, True, "relative loss reduction <= ftol"
        else:
            hist.append(f)
            if 0 <= pred <= ftol * f:
                return x, hist, True, "predicted loss reduction <= ftol"
            lam *= nu
            nu *= 2.0
            if lam > 1e16:
                return x, hist, False, "damping grew without a reduction (no progress)"
    return x, hist, False, "max_iterations reached"


def _optax(x, args, where, unravel, model, kw, max_it, loss_tol, ftol, xtol, gtol, method, lr):
    """optax L-BFGS or Adam on parameters scaled by the initial Jacobian's column norms."""
    res_fwd = _residual_fn(where, unravel, model, True, kw)
    J = jax.jit(jax.jacfwd(lambda x, a: res_fwd(x, a)[0]))(x, args)
    d = np.linalg.norm(np.asarray(J), axis=0)
    scale = jnp.asarray(1.0 / np.where(d > 0, d, 1.0))
    res = _residual_fn(where, unravel, model, False, kw)
    x0 = jnp.asarray(x)
    opt = optax.lbfgs() if method == "lbfgs" else optax.adam(lr)

    def loss_of(z, a):
        r, _ = res(x0 + scale * z, a)
        return 0.5 * jnp.sum(r**2)

    @eqx.filter_jit
    def step(z, state, a):
        def value_fn(zz):
            return loss_of(zz, a)

        if method == "lbfgs":
            value, grad = optax.value_and_grad_from_state(value_fn)(z, state=state)
            updates, state = opt.update(grad, state, z, value=value, grad=grad, value_fn=value_fn)
        else:
            value, grad = jax.value_and_grad(value_fn)(z)
            updates, state = opt.update(grad, state, z)
        return optax.apply_updates(z, updates), state, value, grad

    loss_jit = eqx.filter_jit(loss_of)
    z = jnp.zeros_like(x0)
    state = opt.init(z)
    hist = [float(loss_jit(z, args))]

    def out(z):
        return np.asarray(x0 + scale * z)

    for _ in range(max_it):
        if hist[-1] <= loss_tol:
            return out(z), hist, True, f"loss {hist[-1]:.3g} <= loss_tol"
        z_new, state, _, grad = step(z, state, args)
        if float(jnp.max(jnp.abs(grad))) <= gtol:
            return out(z), hist, True, "scaled gradient <= gtol"
        step_norm = float(jnp.linalg.norm(z_new - z))
        z = z_new
        hist.append(float(loss_jit(z, args)))
        if step_norm <= xtol * (float(jnp.linalg.norm(z + x0 / scale)) + xtol):
            return out(z), hist, True, "scaled step <= xtol"
        if method == "lbfgs" and abs(hist[-2] - hist[-1]) <= ftol * hist[-2]:
            return out(z), hist, True, "relative loss reduction <= ftol"
    return out(z), hist, False, "max_iterations reached"
