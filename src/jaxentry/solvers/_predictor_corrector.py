"""Numerical predictor-corrector guidance (FNPAG-style): fly ahead, then root-find the bank.

At each guidance cycle the law takes the navigated state and, with its **onboard model**
(its own planet and vehicle, which a dispersed truth does not share):

1. **predicts**: flies the 3-DOF equations from that state to the end of the phase at a
   constant bank magnitude ``|sigma|``, fixed-step RK4 steps (the
   steps after the end are frozen, so a batch of predictions runs in lock step);
2. **corrects**: finds the lift fraction ``u = cos|sigma|`` that zeroes the predicted
   miss by a bracketed secant (Illinois regula falsi) on ``[cos(max_bank),
   cos(min_bank)]``, a fixed number of iterations, so the cost is the same in every cycle
   and for every flight of a batch. A miss of one sign over the whole bracket saturates
   the command at that end.

This is the structure of Lu's fully numerical predictor-corrector aerocapture guidance
(FNPAG: P. Lu, C. J. Cerimele, M. A. Tigges, D. A. Matz, "Optimal aerocapture guidance",
*J. Guidance, Control, and Dynamics* 38(4), 2015) in its constant-bank form. The
corrector is written here rather than taken from optimistix: optimistix's bracketed
solver is bisection, which needs more than twice the predictions of the secant for the
same accuracy (``benchmarks/corrector_root_find.py``: 8 predictions leave a 52 m miss
with the secant, 225 km with bisection, which needs 18 for 17 m), and each prediction is
the cost of the law.

The command is differentiable: the iterations run on ``stop_gradient`` copies, and one
last secant step on the live inputs carries the implicit-function derivative
``du/dp = -(df/dp) / (df/du)``, so gradients reach the onboard model's parameters and the
navigated state.

* :class:`ApoapsisTargeting`: aerocapture; the miss is the predicted exit orbit's
  apoapsis altitude minus the target.
* :class:`RangeTargeting`: entry; the miss is the predicted range flown to the final
  speed minus the navigated range to go.
"""

from __future__ import annotations

import abc
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, PyTree

from ..core._validate import Rule, as_float
from ..equations._formulas import keplerian_apsides
from ..equations._problem import EntryProblem
from ..models._aero import AbstractAero
from ..models._atmosphere_perturbed import Perturbed
from ..models._guidance import AbstractGuidance, Navigation, bank_of_lift_fraction
from ..models._planet import Planet
from ..models._programs import ConstantSchedule
from ..models._state_3d import EntryState3D, local_basis
from ..models._vehicle import Vehicle
from ._guided import _rk4
from ._state_model import ThreeDOF

__all__ = [
    "AbstractPredictorCorrector",
    "ApoapsisTargeting",
    "RangeTargeting",
    "Prediction",
    "DensityMemory",
]

_MODEL = ThreeDOF(ConstantSchedule(0.0))


class _Scaled(AbstractAero):
    """The onboard aero model with its coefficients scaled by the estimated factors."""

    base: AbstractAero
    lift_factor: Float[Array, ""]
    drag_factor: Float[Array, ""]

    def __call__(self, condition):
        cl, cd = self.base(condition)
        return cl * self.lift_factor, cd * self.drag_factor


def _factor(measured, modelled):
    """``measured / modelled``, 1 where the model's value is not positive (no estimate)."""
    ok = modelled > 0
    return jnp.where(ok, measured / jnp.where(ok, modelled, 1.0), 1.0)


class Prediction(eqx.Module):
    """The onboard model's prediction from a navigated state at a constant bank.

    Attributes:
        state: the dimensionless 3-DOF state ``(r, v, gamma, lon, lat, psi, w)`` at the
            predicted end (or at the horizon).
        ended: whether the phase ended (the exit, or the final speed) within the horizon.
        miss: the law's predicted terminal error [length].
    """

    state: Float[Array, "7"]
    ended: Bool[Array, ""]
    miss: Float[Array, ""]


class DensityMemory(eqx.Module):
    """What a predictor-corrector remembers: the sensed drag ratio's profile in altitude.

    Attributes:
        altitudes: the profile's nodes [length], from the surface to the entry altitude.
        log_drag: ``log(sensed drag / onboard model's drag)`` at the nodes the flight has
            crossed (the density's error times the drag coefficient's).
        filled: which nodes have been crossed.
        last_altitude: the last cycle's altitude [length]; last_log_drag: its ratio.
    """

    altitudes: Float[Array, " n"]
    log_drag: Float[Array, " n"]
    filled: Bool[Array, " n"]
    last_altitude: Float[Array, ""]
    last_log_drag: Float[Array, ""]


class AbstractPredictorCorrector(AbstractGuidance):
    """Base of the numerical predictor-corrector laws (see the module's description).

    Attributes:
        planet, vehicle: the onboard model the predictions fly (a dispersed truth may
            differ from it).
        step: the predictor's RK4 step [time] (static).
        horizon: the longest prediction [time] (static; ``ceil(horizon / step)`` steps).
        iterations: secant iterations per cycle (static); each costs one prediction,
            and each cycle costs ``iterations + 3``.
        min_bank, max_bank: the bank magnitudes the corrector may command [rad],
            ``0 <= min_bank < max_bank <= pi`` (a margin from 0 and pi keeps lateral
            authority for reversals).
        estimate: scale the onboard model's lift and drag by the ratios of the sensed
            lift and drag accelerations (``Navigation.lift``, ``Navigation.drag``) to its
            own at the navigated state (static; default True), as flight predictor-
            correctors estimate a density factor from the accelerometers. False: the
            onboard model as given.
        profile_nodes: with ``estimate``, the drag ratio is remembered as a profile in
            altitude on this many nodes (static, default 64; a :class:`DensityMemory`,
            the law's memory between cycles): an aerocapture's exit leg climbs back
            through the altitudes its descent measured. 0: no memory, the present
            ratio held for the whole prediction.
    """

    planet: eqx.AbstractVar[Planet]
    vehicle: eqx.AbstractVar[Vehicle]
    step: eqx.AbstractVar[float]
    horizon: eqx.AbstractVar[float]
    iterations: eqx.AbstractVar[int]
    min_bank: eqx.AbstractVar[Float[Array, ""]]
    max_bank: eqx.AbstractVar[Float[Array, ""]]
    estimate: eqx.AbstractVar[bool]
    profile_nodes: eqx.AbstractVar[int]

    @abc.abstractmethod
    def _ended(self, problem: EntryProblem, y) -> Array:
        """Whether the dimensionless state ``y`` is past the phase's end."""

    @abc.abstractmethod
    def _miss(self, problem: EntryProblem, nav: Navigation, y, ended) -> Array:
        """The predicted terminal error [length] from the end state ``y``; increasing in
        the lift fraction ``cos|sigma|``."""

    def validity(self) -> list:
        """The bank bounds' rules (checked by :func:`jaxentry.fly_guided`)."""
        return [
            (Rule("guidance.min_bank", 0.0, np.pi, unit="rad"), self.min_bank),
            (Rule("guidance.max_bank", 0.0, np.pi, unit="rad"), self.max_bank),
        ]

    def predict(
        self,
        nav: Navigation,
        bank: ArrayLike,
        *,
        memory: DensityMemory | None = None,
        differentiable: bool = True,
    ) -> Prediction:
        """Fly the onboard model from ``nav`` at the constant bank magnitude ``bank``
        [rad] to the phase's end (or the horizon), with the density profile in
        ``memory`` where it has been measured (see ``estimate``).

        The steps run in a loop that stops at the end (under ``vmap``, when every
        prediction of the batch has ended). ``differentiable=False`` uses
        ``lax.while_loop`` (forward-mode derivatives only); the default a bounded loop
        that reverse mode also differentiates."""
        entry = EntryState3D(
            nav.altitude,
            nav.speed,
            nav.flight_path_angle,
            nav.longitude,
            nav.latitude,
            nav.heading,
        )
        problem = self._onboard(entry, nav, memory)
        y0 = _MODEL.initial_state(problem)
        h = self.step / problem.time_scale
        sigma = as_float(bank)
        n = int(math.ceil(self.horizon / self.step))

        def schedule(condition):
            return sigma + jnp.zeros_like(condition.speed)

        def running(carry):
            k, _, _, _, stop, _ = carry
            return ~stop & (k < n)

        def body(carry):
            k, t, y, y_before, _, _ = carry
            y1 = _rk4(problem, t, y, h, schedule)
            # a non-finite step stops the prediction where it was, the surface stops it
            bad = ~jnp.all(jnp.isfinite(y1))
            ended = ~bad & self._ended(problem, y1)
            stop = bad | ended | (y1[0] < 0)
            y_next = jnp.where(bad, y, y1)
            return (k + 1, t + h, y_next, jnp.where(bad, y_before, y), stop, ended)

        t0 = problem.t_of_time(nav.time)
        false = jnp.asarray(False)
        init = (jnp.asarray(0), t0, y0, y0, false, false)
        if differentiable:
            out = eqx.internal.while_loop(running, body, init, max_steps=n, kind="bounded")
        else:
            out = jax.lax.while_loop(running, body, init)
        _, _, y, y_before, _, ended = out
        y = jnp.where(ended, self._end_state(problem, y_before, y), y)
        return Prediction(y, ended, self._miss(problem, nav, y, ended))

    def _log_ratios(self, nav: Navigation):
        """``log`` of the sensed drag and lift accelerations over the onboard model's at
        ``nav`` (0 where the model's is not positive)."""
        rho = self.planet.atmosphere.density(nav.altitude)
        cl, cd = self.vehicle.aero(eqx.tree_at(lambda c: c.density, nav.condition, rho))
        q_am = 0.5 * rho * nav.speed**2 * self.vehicle.area_over_mass
        return jnp.log(_factor(nav.drag, q_am * cd)), jnp.log(_factor(nav.lift, q_am * cl))

    def _onboard(self, entry: EntryState3D, nav: Navigation, memory) -> EntryProblem:
        """The onboard model from ``nav``, corrected by the sensed accelerations (with
        ``estimate=True``): its lift and drag scaled by the sensed-to-modelled ratios at
        ``nav``; with a ``memory``, the drag ratio is a profile in altitude, measured
        where the flight has been and held at the present value elsewhere."""
        planet, vehicle = self.planet, self.vehicle
        if self.estimate:
            log_drag, log_lift = self._log_ratios(nav)
            if memory is None:
                aero = _Scaled(vehicle.aero, jnp.exp(log_lift), jnp.exp(log_drag))
            else:
                table = jnp.where(memory.filled, memory.log_drag, log_drag)
                atmosphere = Perturbed(planet.atmosphere, memory.altitudes, table)
                planet = eqx.tree_at(lambda p: p.atmosphere, planet, atmosphere)
                aero = _Scaled(vehicle.aero, jnp.exp(log_lift - log_drag), jnp.asarray(1.0))
            vehicle = eqx.tree_at(lambda v: v.aero, vehicle, aero)
        return EntryProblem(planet, vehicle, entry)

    def initial_memory(self, nav: Navigation) -> DensityMemory | None:
        """A :class:`DensityMemory` of ``profile_nodes`` nodes from the surface to the
        entry altitude (``None`` without ``estimate`` or with ``profile_nodes=0``)."""
        if not self.estimate or self.profile_nodes == 0:
            return None
        log_drag, _ = self._log_ratios(nav)
        n = self.profile_nodes
        return DensityMemory(
            altitudes=jnp.linspace(0.0, 1.0, n) * nav.altitude,
            log_drag=jnp.zeros(n) + 0.0 * log_drag,
            filled=jnp.zeros(n, dtype=bool),
            last_altitude=nav.altitude,
            last_log_drag=log_drag,
        )

    def remember(self, memory: DensityMemory, nav: Navigation) -> DensityMemory:
        """The memory after the cycle at ``nav``: the nodes between the last cycle's
        altitude and this one's take the drag ratio interpolated between the two."""
        log_drag, _ = self._log_ratios(nav)
        h0, h1 = memory.last_altitude, nav.altitude
        x = memory.altitudes
        swept = (x >= jnp.minimum(h0, h1)) & (x <= jnp.maximum(h0, h1))
        dh = h1 - h0
        w = jnp.clip((x - h0) / jnp.where(dh != 0, dh, 1.0), 0.0, 1.0)
        value = memory.last_log_drag + w * (log_drag - memory.last_log_drag)
        return DensityMemory(
            altitudes=x,
            log_drag=jnp.where(swept, value, memory.log_drag),
            filled=memory.filled | swept,
            last_altitude=h1,
            last_log_drag=log_drag,
        )

    def command(self, nav: Navigation, memory) -> tuple[Float[Array, ""], PyTree]:
        if memory is not None:
            memory = self.remember(memory, nav)
        return self._correct(nav, memory), memory

    def _end_state(self, problem: EntryProblem, y_before, y):
        """The end state from the last step ``y_before -> y`` that crossed the end."""
        return y

    def miss(
        self,
        nav: Navigation,
        lift_fraction: ArrayLike,
        *,
        memory: DensityMemory | None = None,
        differentiable: bool = True,
    ) -> Float[Array, ""]:
        """The predicted miss [length] at the vertical lift fraction ``cos|sigma|``."""
        bank = jnp.arccos(jnp.clip(lift_fraction, -1.0, 1.0))
        return self.predict(nav, bank, memory=memory, differentiable=differentiable).miss

    def __call__(self, nav: Navigation) -> Float[Array, ""]:
        """The command from ``nav`` alone (no memory: constant estimated factors)."""
        return self._correct(nav, None)

    def _correct(self, nav: Navigation, memory) -> Float[Array, ""]:
        return bank_of_lift_fraction(_lift_fraction(self, nav, memory))

    def _secant(self, nav: Navigation, memory) -> Float[Array, ""]:
        """The corrector's lift fraction (values only): Illinois regula falsi."""
        lo, hi = jnp.cos(self.max_bank), jnp.cos(self.min_bank)

        def f(u):
            return self.miss(nav, u, memory=memory, differentiable=False)

        f_lo, f_hi = f(lo), f(hi)
        bracketed = (f_lo < 0) & (f_hi > 0)

        def iterate(carry, _):
            # a: the negative end, b: the positive one; fa, fb: their (Illinois-scaled)
            # values; side: which end moved last (-1: a, +1: b)
            a, fa, b, fb, side, ta, tb = carry
            width = fb - fa
            c = jnp.where(width > 0, (a * fb - b * fa) / jnp.where(width > 0, width, 1.0), a)
            c = jnp.clip(c, a, b)
            fc = f(c)
            below = fc < 0
            # Illinois: the end kept twice running has its value halved
            fa_new = jnp.where(below, fc, jnp.where(side > 0, 0.5 * fa, fa))
            fb_new = jnp.where(below, jnp.where(side < 0, 0.5 * fb, fb), fc)
            a, ta = jnp.where(below, c, a), jnp.where(below, fc, ta)
            b, tb = jnp.where(below, b, c), jnp.where(below, tb, fc)
            side = jnp.where(below, -1.0, 1.0)
            return (a, fa_new, b, fb_new, side, ta, tb), None

        init = (lo, f_lo, hi, f_hi, jnp.asarray(0.0), f_lo, f_hi)
        (a, _, b, _, _, ta, tb), _ = jax.lax.scan(iterate, init, None, length=self.iterations)
        # the last secant point between the final bracket's true values
        width = tb - ta
        good = width > 0
        u = jnp.where(good, (a * tb - b * ta) / jnp.where(good, width, 1.0), a)
        return jnp.where(bracketed, jnp.clip(u, a, b), jnp.where(f_lo >= 0, lo, hi))


@eqx.filter_custom_jvp
def _lift_fraction(law, nav, memory):
    """The corrector's lift fraction, differentiated by the implicit-function theorem."""
    return law._secant(nav, memory)


@_lift_fraction.def_jvp
def _lift_fraction_jvp(primals, tangents):
    # du = -(df/dp . dp) / (df/du) at the root; 0 where the command is saturated (the
    # root is outside the bounds)
    law, nav, memory = primals
    u = _lift_fraction(law, nav, memory)

    def miss_of_u(v):
        return law.miss(nav, v, memory=memory, differentiable=False)

    _, dfdu = jax.jvp(miss_of_u, (u,), (jnp.ones_like(u),))

    def miss_of_inputs(args):
        # the reverse-differentiable loop: this tangent is transposed in reverse mode
        return args[0].miss(args[1], u, memory=args[2], differentiable=True)

    _, dfdp = eqx.filter_jvp(miss_of_inputs, (primals,), (tangents,))
    lo, hi = jnp.cos(law.max_bank), jnp.cos(law.min_bank)
    inside = (u > lo) & (u < hi) & (dfdu > 0)
    du = jnp.where(inside, -dfdp / jnp.where(inside, dfdu, 1.0), 0.0)
    return u, du


def _positive(name: str, unit: str) -> Rule:
    return Rule(name, 0.0, np.inf, True, unit=unit)


def _static_float(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"{name} must be a Python number > 0 (it is static); got {value!r}")
    return float(value)


def _static_nodes(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value == 1 or value < 0:
        raise ValueError(f"profile_nodes must be 0 or an int >= 2; got {value!r}")
    return value


def _static_iterations(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"iterations must be an int >= 1; got {value!r}")
    return value


def _bank_bounds(min_bank, max_bank):
    lo, hi = as_float(min_bank), as_float(max_bank)
    try:
        ok = bool(0.0 <= lo < hi <= np.pi)
    except jax.errors.ConcretizationTypeError:
        return lo, hi
    if not ok:
        raise ValueError(
            f"min_bank and max_bank must satisfy 0 <= min_bank < max_bank <= pi [rad]; "
            f"got {float(lo)} and {float(hi)}"
        )
    return lo, hi


def _settings(step, horizon, iterations, min_bank, max_bank, estimate, profile_nodes) -> dict:
    """The checked settings every predictor-corrector shares, by field name."""
    lo, hi = _bank_bounds(min_bank, max_bank)
    return {
        "step": _static_float("step", step),
        "horizon": _static_float("horizon", horizon),
        "iterations": _static_iterations(iterations),
        "min_bank": lo,
        "max_bank": hi,
        "estimate": bool(estimate),
        "profile_nodes": _static_nodes(profile_nodes),
    }


class ApoapsisTargeting(AbstractPredictorCorrector):
    """Aerocapture guidance: command the bank magnitude whose constant-bank prediction
    exits the atmosphere on an orbit of the target apoapsis.

    Fly it with :func:`jaxentry.fly_guided` and ``final_speed=None`` (the flight ends at
    the exit). The prediction ends where the onboard model climbs through
    ``exit_altitude``; the miss is that orbit's energy error in apoapsis-equivalent
    length, ``(E - E*) (r_p + r_a*)^2 / mu`` with ``E*`` the energy of the orbit of the
    target apoapsis ``r_a*`` and the predicted periapsis ``r_p``: the apoapsis error to
    first order, and finite through escape and for a prediction that does not exit
    within the horizon (its energy there), so the secant converges in a few iterations.

    Arguments:
        planet, vehicle: the onboard model.
        target_apoapsis_altitude: [length], > 0.
        exit_altitude: the atmospheric interface [length], > 0 (the guided flight's entry
            altitude, where it ends).
        step: the predictor's step [time], default 4 (seconds in SI).
        horizon: the longest prediction [time], default 600.
        iterations: secant iterations per cycle, default 6.
        min_bank, max_bank: the corrector's bounds [rad], default 15 and 165 deg.
        estimate, profile_nodes: the lift and drag factors from the sensed
            accelerations, the drag's as a profile (default True and 64 nodes).
    """

    planet: Planet
    vehicle: Vehicle
    target_apoapsis_altitude: Float[Array, ""] = eqx.field(converter=as_float)
    exit_altitude: Float[Array, ""] = eqx.field(converter=as_float)
    step: float = eqx.field(static=True)
    horizon: float = eqx.field(static=True)
    iterations: int = eqx.field(static=True)
    min_bank: Float[Array, ""] = eqx.field(converter=as_float)
    max_bank: Float[Array, ""] = eqx.field(converter=as_float)
    estimate: bool = eqx.field(static=True)
    profile_nodes: int = eqx.field(static=True)

    def __init__(
        self,
        planet: Planet,
        vehicle: Vehicle,
        target_apoapsis_altitude: ArrayLike,
        *,
        exit_altitude: ArrayLike,
        step: float = 4.0,
        horizon: float = 600.0,
        iterations: int = 6,
        min_bank: ArrayLike = np.deg2rad(15.0),
        max_bank: ArrayLike = np.deg2rad(165.0),
        estimate: bool = True,
        profile_nodes: int = 64,
    ):
        self.planet = planet
        self.vehicle = vehicle
        self.target_apoapsis_altitude = as_float(target_apoapsis_altitude)
        self.exit_altitude = as_float(exit_altitude)
        settings = _settings(step, horizon, iterations, min_bank, max_bank, estimate, profile_nodes)
        for name, value in settings.items():
            setattr(self, name, value)
        for rule, value in self._rules():
            rule.check(value)

    def _rules(self):
        return [
            (
                _positive("guidance.target_apoapsis_altitude", "length"),
                self.target_apoapsis_altitude,
            ),
            (_positive("guidance.exit_altitude", "length"), self.exit_altitude),
        ]

    def validity(self) -> list:
        return super().validity() + self._rules()

    def _ended(self, problem, y):
        return (y[0] > problem.r_of_altitude(self.exit_altitude)) & (y[2] > 0)

    def _miss(self, problem, nav, y, ended):
        # the energy error of the predicted end orbit, in apoapsis-equivalent length:
        # (E - E*) / (dE/dr_a) with E* = -mu / (r_a* + r_p) the energy of the orbit of
        # the target apoapsis and the predicted periapsis. It is r_a - r_a* to first
        # order, but finite and smooth through escape (E >= 0) and for a prediction that
        # does not exit (its energy at the horizon, far below), so the secant converges
        R = problem.length_scale
        mu = self.planet.mu
        v, g = _MODEL.inertial_speed_angle(problem, y)
        periapsis, _, energy = keplerian_apsides(self.planet, y[0] * R, v * problem.speed_scale, g)
        span = 2.0 * R + periapsis + self.target_apoapsis_altitude  # r_p + r_a*
        return (energy + mu / span) * span**2 / mu


class RangeTargeting(AbstractPredictorCorrector):
    """Entry range guidance: command the bank magnitude whose constant-bank prediction
    flies the navigated range to go before slowing to ``final_speed``.

    The miss is the great-circle distance from the navigated point to the predicted end
    point, linearly interpolated to ``final_speed`` inside its last step, minus the range
    to go; a prediction that never slows that far (a skip, or the horizon) counts the
    distance to its last point. Fly it with :func:`jaxentry.fly_guided` (the same
    ``final_speed``, and a lateral law for the crossrange). Near the end the range's
    sensitivity to the bank vanishes: below ``cutoff_speed`` the law holds the bank
    magnitude ``final_bank``.

    Arguments:
        planet, vehicle: the onboard model.
        final_speed: the end of the phase [length/time], > 0.
        cutoff_speed: below it the law commands ``final_bank`` [length/time], >= 0.
        final_bank: [rad], the bank magnitude below the cutoff (default 60 deg).
        step, horizon, iterations, min_bank, max_bank, estimate, profile_nodes: as for
            :class:`ApoapsisTargeting` (defaults 4, 900, 6, 0 deg, 180 deg, True, 64).
    """

    planet: Planet
    vehicle: Vehicle
    final_speed: Float[Array, ""] = eqx.field(converter=as_float)
    cutoff_speed: Float[Array, ""] = eqx.field(converter=as_float)
    final_bank: Float[Array, ""] = eqx.field(converter=as_float)
    step: float = eqx.field(static=True)
    horizon: float = eqx.field(static=True)
    iterations: int = eqx.field(static=True)
    min_bank: Float[Array, ""] = eqx.field(converter=as_float)
    max_bank: Float[Array, ""] = eqx.field(converter=as_float)
    estimate: bool = eqx.field(static=True)
    profile_nodes: int = eqx.field(static=True)

    def __init__(
        self,
        planet: Planet,
        vehicle: Vehicle,
        final_speed: ArrayLike,
        *,
        cutoff_speed: ArrayLike = 0.0,
        final_bank: ArrayLike = np.deg2rad(60.0),
        step: float = 4.0,
        horizon: float = 900.0,
        iterations: int = 6,
        min_bank: ArrayLike = 0.0,
        max_bank: ArrayLike = np.pi,
        estimate: bool = True,
        profile_nodes: int = 64,
    ):
        self.planet = planet
        self.vehicle = vehicle
        self.final_speed = as_float(final_speed)
        self.cutoff_speed = as_float(cutoff_speed)
        self.final_bank = as_float(final_bank)
        settings = _settings(step, horizon, iterations, min_bank, max_bank, estimate, profile_nodes)
        for name, value in settings.items():
            setattr(self, name, value)
        for rule, value in self._rules():
            rule.check(value)

    def _rules(self):
        return [
            (_positive("guidance.final_speed", "length/time"), self.final_speed),
            (Rule("guidance.cutoff_speed", 0.0, np.inf, unit="length/time"), self.cutoff_speed),
            (Rule("guidance.final_bank", 0.0, np.pi, unit="rad"), self.final_bank),
        ]

    def validity(self) -> list:
        return super().validity() + self._rules()

    def _ended(self, problem, y):
        return y[1] <= problem.v_of_speed(self.final_speed)

    def _end_state(self, problem, y_before, y):
        # linear in the speed inside the last step (the range's error is second order
        # in the step)
        v_end = problem.v_of_speed(self.final_speed)
        drop = y_before[1] - y[1]
        s = jnp.clip((y_before[1] - v_end) / jnp.where(drop > 0, drop, 1.0), 0.0, 1.0)
        return y_before + s * (y - y_before)

    def _miss(self, problem, nav, y, ended):
        p, _, _ = local_basis(nav.longitude, nav.latitude)
        q, _, _ = local_basis(y[3], y[4])
        flown = problem.length_scale * jnp.arctan2(jnp.linalg.norm(jnp.cross(p, q)), p @ q)
        return flown - nav.range_to_go

    def _correct(self, nav: Navigation, memory) -> Float[Array, ""]:
        bank = super()._correct(nav, memory)
        return jnp.where(nav.speed > self.cutoff_speed, bank, self.final_bank)
