"""Closed-loop guidance laws as pytrees: what the flight software sees and commands.

A guided flight (:func:`jaxentry.fly_guided`) runs a guidance cycle of fixed length, as
flight software does. At the start of each cycle the vehicle's :class:`Navigation`
(dimensional, the user's units) goes to three components, all ``eqx.Module`` pytrees so
their floats (gains, tables, limits) are leaves that ``jax.grad`` and ``jax.vmap`` reach:

* a longitudinal law, an :class:`AbstractGuidance`, commands the bank *magnitude*
  ``|sigma|`` [rad]: :class:`OpenLoop` (a schedule of the flight condition, the
  reference program) or :class:`ReferenceTracking` (Apollo-style tracking of a reference
  trajectory, with gains on drag, altitude rate and range);
* a lateral law, :class:`CrossrangeDeadband`, chooses the bank's *sign*: a bank reversal
  when the crossrange to the target leaves a deadband that narrows with speed;
* a bank actuator, :class:`BankLimits`, moves the bank toward the command within a rate
  and an acceleration limit (none: sample-and-hold, the bank jumps to each command).

Units: lengths and speeds in the planet's units (SI or ft-slug-s), time in its time unit,
angles in rad.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..core._validate import Rule, as_float
from ._aero import FlightCondition
from ._programs import AbstractSchedule, ConstantSchedule

__all__ = [
    "Navigation",
    "AbstractGuidance",
    "OpenLoop",
    "ReferenceTracking",
    "CrossrangeDeadband",
    "BankLimits",
]


def bank_of_lift_fraction(u: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch"]:
    """``arccos(clip(u, -1, 1))`` [rad], with a zero derivative where ``u`` is clipped
    (``arccos``'s own is infinite at the ends, which would make gradients NaN)."""
    u = jnp.asarray(u)
    inside = jnp.abs(u) < 1.0
    return jnp.where(inside, jnp.arccos(jnp.where(inside, u, 0.0)), jnp.where(u > 0, 0.0, jnp.pi))


class Navigation(eqx.Module):
    """The navigated state a guidance law sees at the start of a guidance cycle.

    Attributes:
        time: time since entry [time].
        altitude: altitude above the spherical surface [length].
        speed: planet-relative speed [length/time].
        flight_path_angle: planet-relative flight-path angle [rad].
        longitude, latitude: planet-fixed position [rad] (geocentric latitude).
        heading: planet-relative heading, clockwise from north [rad].
        altitude_rate: ``speed * sin(flight_path_angle)`` [length/time].
        drag: the drag acceleration ``rho v^2 C_D (A/m) / 2`` [length/time^2].
        lift: the lift acceleration ``rho v^2 C_L (A/m) / 2`` [length/time^2] (what
            accelerometers sense, with the drag).
        energy: the specific energy in the rotating frame, ``v^2 / 2 - U - (omega r
            cos(lat))^2 / 2`` [length^2/time^2], with ``U`` the gravity potential (J2
            included) and ``v`` the planet-relative speed: only drag changes it
            (``dE/dt = -D v``), so it falls monotonically and indexes reference tables.
        range_to_go: great-circle distance to the target on the surface [length].
        crossrange: crossrange to the target [length], ``R asin(sin d sin(beta - psi))``
            (``d`` the central angle to the target, ``beta`` its bearing): positive when
            the target is right of the heading.
        condition: the aero model's :class:`~jaxentry.aero.FlightCondition`, for laws
            written as schedules.
    """

    time: Float[Array, ""]
    altitude: Float[Array, ""]
    speed: Float[Array, ""]
    flight_path_angle: Float[Array, ""]
    longitude: Float[Array, ""]
    latitude: Float[Array, ""]
    heading: Float[Array, ""]
    altitude_rate: Float[Array, ""]
    drag: Float[Array, ""]
    lift: Float[Array, ""]
    energy: Float[Array, ""]
    range_to_go: Float[Array, ""]
    crossrange: Float[Array, ""]
    condition: FlightCondition


class AbstractGuidance(eqx.Module):
    """Base class of longitudinal laws: ``law(navigation) -> |sigma|`` [rad], in [0, pi].

    The lateral law (:class:`CrossrangeDeadband`) gives the sign.
    """

    @abc.abstractmethod
    def __call__(self, nav: Navigation) -> Float[Array, ""]:
        """The commanded bank magnitude [rad] at the navigated state ``nav``."""

    def validity(self) -> list:
        """The law's ``(Rule, value)`` pairs, checked by :func:`jaxentry.fly_guided`
        (none by default)."""
        return []

    def initial_memory(self, nav: Navigation) -> PyTree:
        """What the law remembers between cycles (a filter's state), before the first
        cycle: a pytree of arrays of fixed shapes, or ``None`` (the default: the law is a
        function of the navigated state alone)."""
        return None

    def command(self, nav: Navigation, memory: PyTree) -> tuple[Float[Array, ""], PyTree]:
        """The bank magnitude [rad] at ``nav`` and the memory after this cycle; by
        default ``(self(nav), memory)``. :func:`jaxentry.fly_guided` calls this once per
        guidance cycle."""
        return self(nav), memory


class OpenLoop(AbstractGuidance):
    """The reference program flown open loop: ``|sigma| = magnitude(condition)``.

    Arguments:
        magnitude: the bank magnitude [rad], a number or any schedule of the flight
            condition (:mod:`jaxentry.programs`, e.g. ``PiecewiseLinear`` in speed).
        offset: added to ``cos|sigma|`` (the vertical lift fraction) before the command is
            taken back to an angle, clipped to [-1, 1]. Zero flies the program; the
            reference's range sensitivity to a lift change is the derivative in it.
    """

    magnitude: AbstractSchedule
    offset: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)

    def __init__(self, magnitude: float | AbstractSchedule, offset: ArrayLike = 0.0):
        if not isinstance(magnitude, AbstractSchedule):
            magnitude = ConstantSchedule(magnitude)
        self.magnitude = magnitude
        self.offset = as_float(offset)

    def __call__(self, nav):
        sigma = self.magnitude(nav.condition)
        return bank_of_lift_fraction(jnp.cos(sigma) + self.offset)


class ReferenceTracking(AbstractGuidance):
    """Apollo / MSL-style entry terminal guidance: track a reference by predicting range.

    The reference is tabulated against specific energy ``E`` (increasing): its vertical
    lift fraction ``u_ref = cos(sigma_ref)``, drag, altitude rate and range to go, and the
    range's sensitivities ``F1 = dR/dD``, ``F2 = dR/dhdot`` (at fixed energy) and
    ``F3 = dR/du`` (a constant change of ``u`` from here on). At the navigated state::

        R_pred = R_ref + F1 (D - D_ref) + F2 (hdot - hdot_ref)
        u_cmd  = u_ref + gain (R_togo - R_pred) / F3     (speed above cutoff_speed)
        |sigma| = arccos(clip(u_cmd, -1, 1))

    Tables are linear in energy, constant beyond their ends. Build one with
    :func:`jaxentry.tracking_reference`, which flies the reference and takes the
    sensitivities by automatic differentiation of the flight from each node.

    Attributes:
        energy: table nodes [length^2/time^2], increasing.
        u_ref: ``cos(sigma_ref)`` [-].
        drag_ref: drag acceleration [length/time^2].
        altitude_rate_ref: [length/time].
        range_ref: range to go [length].
        f1: ``dR/dD`` [time^2]; f2: ``dR/dhdot`` [time]; f3: ``dR/du`` [length].
        gain: the over-control gain on the predicted range error [-] (Apollo's K3 is
            about 4 to 5; 1 corrects the predicted error exactly once).
        cutoff_speed: below this speed [length/time] the law stops correcting and flies
            the reference's bank, as Apollo's final phase stops steering near the end:
            there the range sensitivity ``F3`` vanishes, so the corrections
            ``gain * miss / F3`` grow without bound and make the end of the flight rough
            in its inputs. 0: correct to the end.
    """

    energy: Float[Array, " n"]
    u_ref: Float[Array, " n"]
    drag_ref: Float[Array, " n"]
    altitude_rate_ref: Float[Array, " n"]
    range_ref: Float[Array, " n"]
    f1: Float[Array, " n"]
    f2: Float[Array, " n"]
    f3: Float[Array, " n"]
    gain: Float[Array, ""] = eqx.field(default=4.0, converter=as_float)
    cutoff_speed: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)

    def _reader(self, energy):
        """Linear interpolation in the energy table, the bracket found once for every
        table (constant beyond the ends, as ``numpy.interp``)."""
        e = self.energy
        i = jnp.clip(jnp.searchsorted(e, energy), 1, e.shape[0] - 1)
        w = jnp.clip((energy - e[i - 1]) / (e[i] - e[i - 1]), 0.0, 1.0)
        return lambda table: table[i - 1] + w * (table[i] - table[i - 1])

    def predicted_range(self, nav: Navigation) -> Float[Array, ""]:
        """The range [length] the reference predicts from ``nav``'s drag and altitude
        rate at its energy."""
        return self._predict(nav, self._reader(nav.energy))

    def _predict(self, nav, at):
        return (
            at(self.range_ref)
            + at(self.f1) * (nav.drag - at(self.drag_ref))
            + at(self.f2) * (nav.altitude_rate - at(self.altitude_rate_ref))
        )

    def __call__(self, nav):
        at = self._reader(nav.energy)
        correction = self.gain * (nav.range_to_go - self._predict(nav, at)) / at(self.f3)
        u = at(self.u_ref) + jnp.where(nav.speed > self.cutoff_speed, correction, 0.0)
        return bank_of_lift_fraction(u)


class CrossrangeDeadband(eqx.Module):
    """Lateral logic: reverse the bank when the crossrange leaves a deadband.

    The threshold is ``intercept + slope * speed`` [length]: with the bank's sign ``+1``
    (lift to the right) a crossrange below ``-threshold`` (the target left of the heading)
    reverses it to ``-1``, and the mirror case back. The first sign turns toward the
    target unless ``initial_sign`` is given.

    Arguments:
        intercept: the threshold at zero speed [length], >= 0.
        slope: its growth with speed [time] (>= 0; the deadband narrows as the vehicle
            slows, so it arrives close to the target).
        initial_sign: +1 or -1, or ``None`` (toward the target).
    """

    intercept: Float[Array, ""] = eqx.field(converter=as_float)
    slope: Float[Array, ""] = eqx.field(default=0.0, converter=as_float)
    initial_sign: int | None = eqx.field(default=None, static=True)

    def __check_init__(self):
        if self.initial_sign not in (None, 1, -1):
            raise ValueError(f"initial_sign must be +1, -1 or None; got {self.initial_sign!r}")

    def validity(self) -> list:
        """The threshold's rules: intercept and slope finite and >= 0."""
        return [
            (Rule("lateral.intercept", 0.0, np.inf, unit="length"), self.intercept),
            (Rule("lateral.slope", 0.0, np.inf, unit="time"), self.slope),
        ]

    def threshold(self, nav: Navigation) -> Float[Array, ""]:
        """The deadband's half-width [length] at ``nav``'s speed."""
        return self.intercept + self.slope * nav.speed

    def first_sign(self, nav: Navigation) -> Float[Array, ""]:
        """The bank's sign before the first cycle's check."""
        if self.initial_sign is not None:
            return jnp.asarray(float(self.initial_sign))
        return jnp.where(nav.crossrange >= 0.0, 1.0, -1.0)

    def __call__(self, nav: Navigation, sign: Float[Array, ""]) -> Float[Array, ""]:
        """The sign after this cycle's check, from the sign before it."""
        limit = self.threshold(nav)
        flip_left = (sign > 0) & (nav.crossrange < -limit)
        flip_right = (sign < 0) & (nav.crossrange > limit)
        return jnp.where(flip_left, -1.0, jnp.where(flip_right, 1.0, sign))


class BankLimits(eqx.Module):
    """The bank actuator's limits. Without a rate limit the bank jumps to each cycle's
    command and holds it (sample-and-hold).

    With them, each cycle the bank moves on a ramp ``sigma_k + w (t - t_k)``: the rate
    ``w`` that would reach the command in one cycle, or stop on it under the acceleration
    limit (``sqrt(2 a |error|)``), changed by at most ``a * cycle`` from the last cycle's
    rate, then clipped to the rate limit.

    Arguments:
        rate: the bank-rate limit [rad/time], > 0, or ``None`` (no actuator: hold).
        acceleration: the bank-acceleration limit [rad/time^2], > 0, or ``None`` (none).
    """

    rate: Float[Array, ""] | None = eqx.field(default=None)
    acceleration: Float[Array, ""] | None = eqx.field(default=None)

    def __init__(self, rate: ArrayLike | None = None, acceleration: ArrayLike | None = None):
        if rate is None and acceleration is not None:
            raise ValueError("BankLimits: an acceleration limit needs a rate limit (rate=)")
        self.rate = None if rate is None else as_float(rate)
        self.acceleration = None if acceleration is None else as_float(acceleration)

    def validity(self) -> list:
        """The limits' rules: each finite and > 0 where given."""
        items = []
        if self.rate is not None:
            items.append((Rule("bank_limits.rate", 0.0, np.inf, True, unit="rad/time"), self.rate))
        if self.acceleration is not None:
            items.append(
                (
                    Rule("bank_limits.acceleration", 0.0, np.inf, True, unit="rad/time^2"),
                    self.acceleration,
                )
            )
        return items

    def step(self, sigma, rate, command, cycle):
        """``(sigma_k, w)``: the bank at the cycle start and its rate over the cycle, from
        the last cycle's end bank ``sigma`` and rate ``rate`` and this cycle's command."""
        if self.rate is None:
            return command, jnp.zeros_like(sigma)
        error = command - sigma
        want = jnp.abs(error) / cycle
        if self.acceleration is not None:
            stop = 2.0 * self.acceleration * jnp.abs(error)
            # sqrt has no derivative at 0 (the first cycle's zero error): keep it finite
            root = jnp.where(stop > 0, jnp.sqrt(jnp.where(stop > 0, stop, 1.0)), 0.0)
            want = jnp.minimum(want, root)
        want = jnp.sign(error) * want
        if self.acceleration is not None:
            dw = self.acceleration * cycle
            want = jnp.clip(want, rate - dw, rate + dw)
        return sigma, jnp.clip(want, -self.rate, self.rate)
