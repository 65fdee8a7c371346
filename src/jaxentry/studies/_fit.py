"""Fitting a lift program to a target trajectory: :func:`fit_lift_program`.

The loss is the least-squares misfit of speeds and flight-path angles (and, for the 3-DOF
model, headings) at the target's altitudes (or times), each normalised by a scale
(``FitTarget.speed_scale``, ``FitTarget.angle_scale``, ``FitTarget.heading_scale``). With
an :class:`~jaxentry.EntryState3D` entry the fitted program may be the bank program
(``bank=``, ``bank_parameters=``: constant, knots, reversal times) as well as the
aerodynamics. Methods:

* ``"lm"`` (default): ``optimistix.least_squares`` with ``optimistix.LevenbergMarquardt``
  on parameters rescaled by the initial Jacobian's column norms (Marquardt's scaling), so
  the result does not depend on the parameters' units (the paper's C_L coefficients differ
  by six orders of magnitude). The Jacobian comes from ``jax.jacfwd`` through the solver
  (``diffrax.ForwardMode`` for the exact solve), cheapest for few parameters. The whole
  stage is one jitted pure function, :func:`fit_core`, which ``jax.vmap`` batches over
  vehicles and targets.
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
from typing import Any, NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
import optimistix as optx
from jax.flatten_util import ravel_pytree
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..core._validate import as_float, check_positive
from ..models._planet import Planet
from ..models._programs import AbstractSchedule, ConstantSchedule, default_parameters
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._limits import Limits, resolve_limits
from ..solvers._options import SolverOptions, resolve_options
from ..solvers._trajectory import Trajectory
from ._free_parameters import FreeParameters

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
        heading: target planet-relative headings [rad], clockwise from north, or None
            (3-DOF fits only: the lateral motion, which speeds and flight-path angles do
            not see, e.g. the side of the bank and the time of a reversal).
        heading_scale: residual divisor for headings [rad] (default 1e-3 rad).
    """

    altitudes: Float[Array, " n"] | None
    times: Float[Array, " n"] | None
    speed: Float[Array, " n"]
    flight_path_angle: Float[Array, " n"]
    speed_scale: Float[Array, ""]
    angle_scale: Float[Array, ""]
    heading: Float[Array, " n"] | None
    heading_scale: Float[Array, ""]

    def __init__(
        self,
        speed: Float[ArrayLike, " n"],
        flight_path_angle: Float[ArrayLike, " n"],
        *,
        altitudes: Float[ArrayLike, " n"] | None = None,
        times: Float[ArrayLike, " n"] | None = None,
        speed_scale: Float[ArrayLike, ""] | None = None,
        angle_scale: Float[ArrayLike, ""] = 1e-3,
        heading: Float[ArrayLike, " n"] | None = None,
        heading_scale: Float[ArrayLike, ""] = 1e-3,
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
        self.heading = None if heading is None else as_float(heading)
        if self.heading is not None and self.heading.shape != n:
            raise ValueError(f"heading must have the shape of speed, {n}; got {self.heading.shape}")
        self.speed_scale = as_float(1e-3 * self.speed[0] if speed_scale is None else speed_scale)
        self.angle_scale = as_float(angle_scale)
        self.heading_scale = as_float(heading_scale)
        check_positive("speed_scale", self.speed_scale, unit="(length/time)")
        check_positive("angle_scale", self.angle_scale, unit="(rad)")
        check_positive("heading_scale", self.heading_scale, unit="(rad)")

    @classmethod
    def from_trajectory(
        cls, trajectory: Trajectory, *, at: str = "altitude", heading: bool | None = None, **kw
    ) -> FitTarget:
        """A target from a (single, unbatched) trajectory's outputs, at its altitudes or times.

        ``heading``: include the headings (default: where the trajectory has them, a 3-DOF
        :class:`~jaxentry.Trajectory3D`).
        """
        has_heading = hasattr(trajectory, "heading")
        if heading is None:
            heading = has_heading
        if heading and not has_heading:
            raise ValueError("heading=True needs a 3-DOF trajectory (Trajectory3D)")
        if heading:
            kw = {"heading": trajectory.heading, **kw}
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
        residual: final normalised residuals (speeds first, then angles, then headings
            where the target has them).
        speed_residual: model - target speeds [length/time].
        angle_residual: model - target angles [rad].
        bank: the fitted bank program (3-DOF), or None.
        heading_residual: model - target headings [rad], or None.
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
    bank: AbstractSchedule | None = None
    heading_residual: np.ndarray | None = None


class _Args(eqx.Module):
    planet: Planet
    vehicle: Vehicle
    entry: EntryState | EntryState3D
    target: FitTarget
    bank: AbstractSchedule | None = None


def _no_parameters(tree) -> tuple:
    return ()


def _model_trajectory(args: _Args, vehicle: Vehicle, bank, model: str, forward: bool, kw: dict):
    tgt = args.target
    if model == "exact":
        extra = {} if bank is None else {"bank": bank}
        return solve_exact(
            args.planet,
            vehicle,
            args.entry,
            altitudes=tgt.altitudes,
            times=tgt.times,
            **extra,
            **_forward(kw, forward),
        )
    from ..solvers import _series  # noqa: PLC0415  (written by another module; imported lazily)

    return _series.solve_series(args.planet, vehicle, args.entry, altitudes=tgt.altitudes, **kw)


def _forward(kw: dict, forward: bool) -> dict:
    """solve_exact's keywords with the adjoint set to ForwardMode (for ``jax.jacfwd``)."""
    if not forward:
        return kw
    if "options" in kw:
        return {**kw, "options": kw["options"].replace(adjoint=diffrax.ForwardMode())}
    return {**kw, "adjoint": diffrax.ForwardMode()}


def _residual_fn(where: FreeParameters, unravel, model, forward, kw):
    def residual(x, args: _Args):
        vehicle, bank = where.rebuilt(args.vehicle, args.bank, unravel(x))
        tr = _model_trajectory(args, vehicle, bank, model, forward, kw)
        tgt = args.target
        parts = [(tr.speed - tgt.speed) / tgt.speed_scale]
        parts.append((tr.flight_path_angle - tgt.flight_path_angle) / tgt.angle_scale)
        if tgt.heading is not None:
            parts.append((tr.heading - tgt.heading) / tgt.heading_scale)
        r = jnp.concatenate(parts)
        ok = jnp.concatenate([tr.reached] * len(parts)) & jnp.isfinite(r)
        return jnp.where(ok, r, _BIG), ok

    return residual


def fit_lift_program(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    target: FitTarget,
    *,
    parameters: Callable[[Any], PyTree[Array]] | None = None,
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    bank_parameters: Callable[[Any], PyTree[Array]] | None = None,
    model: str = "exact",
    method: str = "lm",
    max_iterations: int = 100,
    loss_tol: float = 1e-24,
    ftol: float = 1e-14,
    xtol: float = 1e-12,
    gtol: float = 1e-10,
    learning_rate: float = 1e-2,
    series_iterations: int | None = None,
    options: SolverOptions | None = None,
    limits: Limits | None = None,
    solver_options: dict | None = None,
    series_options: dict | None = None,
) -> FitResult:
    """Fit the lift program of ``vehicle`` to ``target``.

    Arguments:
        planet, vehicle, entry: the problem (user's units); ``vehicle.aero`` holds the
            starting program.
        target: a :class:`FitTarget` (speeds and angles at altitudes or times).
        parameters: ``where``-function from ``vehicle.aero`` to the leaves to fit (as for
            :func:`equinox.tree_at`); default :func:`jaxentry.programs.default_parameters`
            (with a ``bank`` program the default keeps the aerodynamics fixed).
        bank: for a 3-DOF entry (:class:`~jaxentry.EntryState3D`), the starting bank
            program (a schedule of :mod:`jaxentry.programs`, or a constant angle [rad]),
            whose leaves are fitted; the target may then hold headings
            (``FitTarget(heading=...)``), which the side of the bank and the time of a
            reversal need.
        bank_parameters: ``where``-function from the bank program to the leaves to fit
            (default: its :func:`~jaxentry.programs.default_parameters`); ``lambda b: ()``
            keeps it fixed.
        model: ``"exact"``, ``"series"`` (altitude targets only) or ``"series+exact"``;
            the 3-DOF model has the exact one only.
        method: ``"lm"`` (Levenberg-Marquardt, forward-mode Jacobian), ``"lbfgs"`` or
            ``"adam"`` (optax, reverse-mode gradient).
        max_iterations: per stage (trial steps, accepted or rejected); for ``"lm"`` the
            limit on optimistix's steps less one (its first step only evaluates the
            start), and reaching it is its ``nonlinear_max_steps_reached``.
        loss_tol: stop when the loss 0.5 |r|^2 falls below it.
        ftol: stop when an accepted step reduces the loss by less than ``ftol`` relative
            (``"lm"``: or a rejected step's predicted reduction is below ``ftol`` times the
            loss).
        xtol: stop when the scaled step is below ``xtol`` relative to the scaled parameters
            (``"lm"``: any trial step, accepted or not, as MINPACK's test on the trust
            region; also optimistix's own Cauchy test with ``rtol = atol = xtol``: every
            scaled parameter and every normalised residual changed by less than
            ``xtol * (1 + |value|)`` on an accepted step).
        gtol: stop when the gradient is orthogonal to the residual to within ``gtol``:
            max_j |J_j . r| / (|J_j| |r|) <= gtol ("lm"; MINPACK's criterion), or the scaled
            gradient's largest component is below it (optax methods).

            optimistix's LM has only its Cauchy test (step *and* residual change small),
            which a zero-residual fit at the solver's noise floor never meets, so for
            ``"lm"`` the loss, gradient, step and loss-reduction tests are evaluated on
            the optimistix state after every step (:class:`_TestedLM`); ``message`` names
            the one that stopped it (or ``max_iterations reached``, or optimistix's
            failure message), and ``converged`` is true only for a tolerance (not the
            iteration limit, not a damping that grew past 1/eps without a reduction).
        learning_rate: for ``"adam"`` (in scaled parameters; the L-BFGS line search needs none).
        series_iterations: iterations of the series stage of ``"series+exact"``
            (default ``max_iterations``).
        options, limits: a :class:`jaxentry.SolverOptions` and a :class:`jaxentry.Limits`
            for the exact solves (the adjoint is replaced by ``ForwardMode`` for the
            Jacobian); or, the older form, ``solver_options``: keyword arguments for
            :func:`jaxentry.solve_exact` (e.g. ``rtol``), not both.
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
    three_dof = isinstance(entry, EntryState3D)
    if not three_dof:
        if bank is not None or bank_parameters is not None:
            raise ValueError("bank and bank_parameters are for a 3-DOF entry (EntryState3D)")
        if target.heading is not None:
            raise ValueError("a target with headings needs a 3-DOF entry (EntryState3D)")
    elif model != "exact":
        raise ValueError(f"the 3-DOF model has the exact solve only: model='exact'; got {model!r}")
    if three_dof:
        if bank is None:
            bank = ConstantSchedule(0.0)  # lift up; fitted unless bank_parameters says not
        elif not isinstance(bank, AbstractSchedule):
            bank = ConstantSchedule(bank)  # a constant angle: its value is a parameter
        aero_where = parameters if parameters is not None else _no_parameters
        where = FreeParameters(aero_where, bank_parameters or default_parameters, pair=True)
        x0, unravel = ravel_pytree((where.aero(vehicle.aero), where.bank(bank)))
        if x0.size == 0:
            raise ValueError("nothing to fit: parameters and bank_parameters select no leaves")
    else:
        where = FreeParameters(default_parameters if parameters is None else parameters)
        x0, unravel = ravel_pytree(where.aero(vehicle.aero))
        if x0.size == 0:
            raise ValueError("parameters selects no array leaves")
    args = _Args(planet, vehicle, entry, target, bank if three_dof else None)
    exact_kw = dict(solver_options or {})
    if options is not None or limits is not None:
        if solver_options:
            raise ValueError("fit_lift_program: give options/limits or solver_options, not both")
        exact_kw = {"options": resolve_options(options, {}, "fit_lift_program")}
        if limits is not None:
            exact_kw["limits"] = resolve_limits(limits, {}, "fit_lift_program")
    stages = ["series", "exact"] if model == "series+exact" else [model]
    x = x0
    history: list[float] = []
    messages, stage_info, converged, total = [], [], False, 0
    for k, stage in enumerate(stages):
        kw = dict(series_options or {}) if stage == "series" else exact_kw
        n_it = max_iterations
        if stage == "series" and model == "series+exact" and series_iterations is not None:
            n_it = series_iterations
        run = _lm if method == "lm" else _optax
        x, hist, conv, msg, final = run(
            x, args, where, unravel, stage, kw, n_it, loss_tol, ftol, xtol, gtol, method,
            learning_rate,
        )  # fmt: skip
        history += hist if k == 0 else hist[1:]
        stage_info.append((stage, method, len(hist) - 1))
        messages.append(f"{stage}: {msg}")
        total += len(hist) - 1
        converged = conv
    # final residual with the last stage's model
    if final is None:
        final = _residual_and_ok(jnp.asarray(x), args, where, unravel, stages[-1], kw)
    r, ok = (np.asarray(v) for v in final)
    n = target.speed.shape[0]
    fitted, fitted_bank = where.rebuilt(args.vehicle, args.bank, unravel(jnp.asarray(x)))
    r_out = np.where(np.asarray(ok), r, np.nan)
    heading_residual = None
    if target.heading is not None:
        heading_residual = r_out[2 * n :] * float(target.heading_scale)
    return FitResult(
        vehicle=fitted,
        bank=fitted_bank,
        heading_residual=heading_residual,
        parameters=unravel(x),
        loss_history=np.asarray(history),
        loss=float(0.5 * np.sum(r**2)),
        residual=r_out,
        speed_residual=r_out[:n] * float(target.speed_scale),
        angle_residual=r_out[n : 2 * n] * float(target.angle_scale),
        iterations=total,
        converged=bool(converged),
        message="; ".join(messages),
        stages=tuple(stage_info),
    )


# ------------------------------------------------------------------ Levenberg-Marquardt core
#
# optimistix.LevenbergMarquardt works on z = x * d / _C, with d the column norms of the
# Jacobian at the start (Marquardt's scaling: each column of dr/dz then has norm _C, so the
# result does not depend on the parameters' units). optimistix's damping is
# lambda = 1 / step_size with step_size = 1 at the start, i.e. lambda / _C**2 = 1e-3 relative
# to the unit-norm columns: Nielsen's usual start, the one the NumPy loop this replaces used.

_LM_DAMPING0 = 1e-3
_C = float(np.sqrt(1.0 / _LM_DAMPING0))

# why a Levenberg-Marquardt stage stopped (FitCore.reason); 0: it has not
_RUNNING, _LOSS, _GTOL, _XTOL, _FTOL, _FTOL_PRED, _CAUCHY, _STALLED, _MAXIT = range(9)
_CONVERGED_REASONS = (_LOSS, _GTOL, _XTOL, _FTOL, _FTOL_PRED, _CAUCHY)
# optimistix's max_steps (static) is max_iterations + 1 rounded up to a power of two, at
# least this: the limit itself is a traced test, so that fits differing only in
# max_iterations or the tolerances share one compilation
_MIN_STEPS = 128


def _reason_message(reason: int, loss: float, cosine: float) -> str:
    return {
        _LOSS: f"loss {loss:.3g} <= loss_tol",
        _GTOL: f"gradient cosine {cosine:.3g} <= gtol",
        _XTOL: "scaled step <= xtol",
        _FTOL: "relative loss reduction <= ftol",
        _FTOL_PRED: "predicted loss reduction <= ftol",
        _CAUCHY: "optimistix Cauchy test: scaled step and residual change <= xtol",
        _STALLED: "damping grew without a reduction (no progress)",
        _MAXIT: "max_iterations reached",
    }[reason]


class FitCore(NamedTuple):
    """What :func:`fit_core` returns (arrays; batched under ``jax.vmap``).

    Attributes:
        x: the fitted parameters, flat (``ravel_pytree`` order), user's units.
        loss: 0.5 * sum(residual**2) at ``x``.
        iterations: trial steps taken (optimistix's steps less the first, which only
            evaluates the start); every accepted or rejected step counts.
        result: the optimistix :class:`optimistix.RESULTS` of the solve (``successful``:
            a tolerance stopped it; ``nonlinear_max_steps_reached``: ``max_iterations``;
            ``nonfinite``: the parameters became inf/NaN).
        reason: which test stopped it (the ``_LOSS`` ... ``_MAXIT`` codes of this module;
            0 when none did).
        loss_history: loss after each trial step, index 0 the start, NaN after
            ``iterations`` (its length is optimistix's ``max_steps``, >= max_iterations + 1).
        residual: normalised residuals at ``x`` (speeds first, then angles; 1e3 where a
            point was not reached).
        ok: which residuals are real (the point was reached and is finite).
        gradient_cosine: max_j |J_j . r| / (|J_j| |r|) at ``x``.
    """

    x: Array
    loss: Array
    iterations: Array
    result: optx.RESULTS
    reason: Array
    loss_history: Array
    residual: Array
    ok: Array
    gradient_cosine: Array


def _gradient_cosine(J, r):
    """MINPACK's orthogonality measure max_j |J_j . r| / (|J_j| |r|) (0 where r = 0)."""
    cols = jnp.linalg.norm(J, axis=0)
    g = jnp.abs(J.T @ r) / jnp.where(cols > 0, cols, 1.0)
    rn = jnp.linalg.norm(r)
    return jnp.where(rn > 0, jnp.max(g) / jnp.where(rn > 0, rn, 1.0), 0.0)


class _LMState(eqx.Module):
    inner: Any  # optimistix's Gauss-Newton state
    history: Array
    reason: Array
    cosine: Array


class _TestedLM(optx.AbstractLeastSquaresSolver):
    """``optx.LevenbergMarquardt`` with this module's stopping tests added.

    optimistix's own test (the Cauchy test: every scaled-parameter change and every
    residual change below ``atol + rtol * |value|``) stays; the loss, gradient-cosine,
    step and loss-reduction tests of ``fit_lift_program``'s docstring are evaluated on the
    optimistix state after every step, and the loss after each step is recorded. Steps and
    search are optimistix's, untouched.
    """

    lm: optx.LevenbergMarquardt
    loss_tol: Array
    ftol: Array
    xtol: Array
    gtol: Array
    max_iterations: Array
    n_history: int = eqx.field(static=True)

    @property
    def rtol(self):
        return self.lm.rtol

    @property
    def atol(self):
        return self.lm.atol

    @property
    def norm(self):
        return self.lm.norm

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        inner = self.lm.init(fn, y, args, options, f_struct, aux_struct, tags)
        return _LMState(
            inner=inner,
            history=jnp.full(self.n_history, jnp.nan, dtype=y.dtype),
            reason=jnp.array(_RUNNING),
            cosine=jnp.array(jnp.inf, dtype=y.dtype),
        )

    def step(self, fn, y, args, options, state, tags):
        old = state.inner
        first = old.first_step
        # the trial this step evaluates, and its Gauss-Newton predicted loss reduction
        dz = old.y_eval - y
        r_old = old.f_info.residual
        f_old = 0.5 * jnp.sum(r_old**2)
        pred = f_old - 0.5 * jnp.sum((old.f_info.jac.mv(dz) + r_old) ** 2)
        y_new, new, aux = self.lm.step(fn, y, args, options, old, tags)
        accepted = (new.num_accepted_steps > old.num_accepted_steps) & ~first
        rejected = ~accepted & ~first
        r = new.f_info.residual
        f = 0.5 * jnp.sum(r**2)
        cosine = _gradient_cosine(new.f_info.jac.as_matrix(), r)
        u_norm = _C * jnp.linalg.norm(y)  # |x d|: the unit-column scaled parameters
        # a trial step below xtol stops it whether or not it was accepted (as MINPACK's
        # test on the trust region): at the solver's noise floor the Gauss-Newton step is
        # tiny and its outcome noise, so the search would only shrink it further
        small_step = ~first & (_C * jnp.linalg.norm(dz) <= self.xtol * (u_norm + self.xtol))
        small_gain = accepted & (f_old - f <= self.ftol * f_old)
        small_pred = rejected & (pred >= 0) & (pred <= self.ftol * f_old)
        stalled = rejected & (new.search_state.step_size <= jnp.finfo(y.dtype).eps)
        cauchy = accepted & new.terminate
        out_of_steps = new.num_steps - 1 >= self.max_iterations
        reason = jnp.array(_RUNNING)
        # first true wins, in this order (the accepted-step tests before the ones at the
        # new point, as the loop this replaces checked them)
        for test, code in (
            (stalled, _STALLED),
            (small_step, _XTOL),
            (small_gain, _FTOL),
            (small_pred, _FTOL_PRED),
            (cauchy, _CAUCHY),
            (f <= self.loss_tol, _LOSS),
            (cosine <= self.gtol, _GTOL),
            (out_of_steps, _MAXIT),
        )[::-1]:
            reason = jnp.where(test, code, reason)
        history = state.history.at[old.num_steps].set(f)
        return y_new, _LMState(new, history, reason, cosine), aux

    def terminate(self, fn, y, args, options, state, tags):
        result = optx.RESULTS.where(
            state.reason == _MAXIT, optx.RESULTS.nonlinear_max_steps_reached,
            optx.RESULTS.successful,
        )  # fmt: skip
        return state.reason != _RUNNING, result

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        return y, aux, {}


def fit_core(
    x0: Float[Array, " n"],
    args: _Args,
    *,
    where: Callable[[Any], PyTree[Array]],
    unravel: Callable[[Array], PyTree[Array]],
    model: str = "exact",
    options: dict | None = None,
    max_iterations: int = 100,
    loss_tol: float = 1e-24,
    ftol: float = 1e-14,
    xtol: float = 1e-12,
    gtol: float = 1e-10,
) -> FitCore:
    """One Levenberg-Marquardt stage of :func:`fit_lift_program`, as a pure function.

    Jit-able and vmap-able (no host loop, no cache): ``jax.vmap`` over ``x0`` and
    ``args`` (an ``_Args`` of planet, vehicle, entry and target; any of its leaves may be
    batched) fits many vehicles at once. ``where``/``unravel`` say which leaves of
    ``args.vehicle.aero`` ``x0`` holds (``ravel_pytree(where(aero))``); ``model`` is
    ``"exact"`` or ``"series"``; ``options`` the keyword arguments of that model's solver.
    The tolerances mean what they mean for :func:`fit_lift_program`.

    The parameters handed to optimistix are ``z = x * d / _C`` with ``d`` the column norms
    of the Jacobian at ``x0`` (Marquardt's scaling). The Jacobian of each step is formed once
    by ``jax.jacfwd`` (``diffrax.ForwardMode`` for the exact model) and reused for all of
    optimistix's products with it.

    ``max_iterations`` (a Python int) and the tolerances (floats or arrays, which may be
    batched) enter as traced values, so one compilation serves every value; optimistix's
    static ``max_steps`` is ``max_iterations + 1`` rounded up to a power of two (at least
    128), a backstop behind the traced limit.
    """
    programs = where if isinstance(where, FreeParameters) else FreeParameters(where)
    steps = max(_MIN_STEPS, 1 << int(max_iterations).bit_length())
    tol = {k: jnp.asarray(v, dtype=float) for k, v in
           dict(loss_tol=loss_tol, ftol=ftol, xtol=xtol, gtol=gtol).items()}  # fmt: skip
    return _fit_core(
        x0, args, where=programs, unravel=unravel, model=model, options=options,
        max_iterations=jnp.asarray(max_iterations), max_steps=steps, **tol,
    )  # fmt: skip


@eqx.filter_jit
def _fit_core(
    x0, args, *, where, unravel, model, options, max_iterations, max_steps, loss_tol, ftol,
    xtol, gtol,
) -> FitCore:  # fmt: skip
    # jitted on its own so that its trace (and that of its JVP) is reused by the several
    # traces optimistix makes of the residual
    res = eqx.filter_jit(_residual_fn(where, unravel, model, True, dict(options or {})))

    @eqx.filter_jit
    def jac_and_residual(x, a):
        def with_aux(xx):
            r, ok = res(xx, a)
            return r, (r, ok)

        return jax.jacfwd(with_aux, has_aux=True)(x)

    @eqx.filter_custom_jvp
    def dense(x, a):
        return res(x, a)

    @dense.def_jvp
    def _dense_jvp(primals, tangents):
        x, a = primals
        tx, ta = tangents
        if jax.tree_util.tree_leaves(ta):
            raise NotImplementedError("fit_core differentiates the residual in x only")
        J, (r, ok) = jac_and_residual(x, a)
        return (r, ok), (None if tx is None else J @ tx, None)

    J0, _ = jac_and_residual(x0, args)
    d = jnp.linalg.norm(J0, axis=0)
    d = jnp.where(d > 0, d, 1.0)

    def fn(z, ad):
        a, dd = ad
        return dense(z * _C / dd, a)

    solver = _TestedLM(
        optx.LevenbergMarquardt(rtol=xtol, atol=xtol),
        loss_tol=loss_tol,
        ftol=ftol,
        xtol=xtol,
        gtol=gtol,
        max_iterations=max_iterations,
        n_history=max_steps,
    )
    sol = optx.least_squares(
        fn,
        solver,
        x0 * d / _C,
        (args, d),
        has_aux=True,
        max_steps=max_steps,
        throw=False,
    )
    st = sol.state
    r = st.inner.f_info.residual
    return FitCore(
        x=sol.value * _C / d,
        loss=0.5 * jnp.sum(r**2),
        iterations=sol.stats["num_steps"] - 1,
        result=sol.result,
        reason=st.reason,
        loss_history=st.history,
        residual=r,
        ok=st.inner.aux,
        gradient_cosine=st.cosine,
    )


def _lm(x, args, where, unravel, model, kw, max_it, loss_tol, ftol, xtol, gtol, method, lr):
    """A Levenberg-Marquardt stage: :func:`fit_core`, with its outcome in words."""
    out = fit_core(
        jnp.asarray(x), args, where=where, unravel=unravel, model=model, options=kw,
        max_iterations=max_it, loss_tol=loss_tol, ftol=ftol, xtol=xtol, gtol=gtol,
    )  # fmt: skip
    n = int(out.iterations)
    hist = [float(v) for v in np.asarray(out.loss_history)[: n + 1]]
    reason, loss = int(out.reason), float(out.loss)
    if out.result == optx.RESULTS.nonlinear_max_steps_reached:
        conv, msg = False, "max_iterations reached"
    elif out.result != optx.RESULTS.successful:
        conv, msg = False, f"optimistix: {optx.RESULTS[out.result]}"
    else:
        conv = reason in _CONVERGED_REASONS
        msg = _reason_message(reason, loss, float(out.gradient_cosine))
    return np.asarray(out.x), hist, conv, msg, (out.residual, out.ok)


@eqx.filter_jit
def _residual_and_ok(x, args, where, unravel, model, kw):
    return _residual_fn(where, unravel, model, False, kw)(x, args)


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
            return out(z), hist, True, f"loss {hist[-1]:.3g} <= loss_tol", None
        z_new, state, _, grad = step(z, state, args)
        if float(jnp.max(jnp.abs(grad))) <= gtol:
            return out(z), hist, True, "scaled gradient <= gtol", None
        step_norm = float(jnp.linalg.norm(z_new - z))
        z = z_new
        hist.append(float(loss_jit(z, args)))
        if step_norm <= xtol * (float(jnp.linalg.norm(z + x0 / scale)) + xtol):
            return out(z), hist, True, "scaled step <= xtol", None
        if method == "lbfgs" and abs(hist[-2] - hist[-1]) <= ftol * hist[-2]:
            return out(z), hist, True, "relative loss reduction <= ftol", None
    return out(z), hist, False, "max_iterations reached", None
