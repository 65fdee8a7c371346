"""Lift programs as parameter pytrees.

A *lift program* is an aero model (:class:`jaxentry.aero.AbstractAero`) whose parameters
are array leaves, so that :func:`jaxentry.fit_lift_program`, :func:`jaxentry.optimise_program`
and ``jax.grad`` can shape them. Two layers:

* **Schedules** (:class:`AbstractSchedule`) map a :class:`~jaxentry.aero.FlightCondition`
  to one number: :class:`PolynomialSchedule`, :class:`PiecewiseLinear` and
  :class:`Spline` in a flight variable (speed, energy, density, altitude, time, their
  offsets from entry, or the Mach number, see :data:`VARIABLES`), :class:`Sum` (so a
  program can depend on time *and* speed), :class:`Reversals` (a bank program whose sign
  flips at switch points, for the 3-DOF model), and the bounds :class:`Bounded` (sigmoid)
  and :class:`Positive` (softplus), which keep a value inside its limits for every
  parameter value.
* **Programs** (aero models) built from schedules: :class:`LiftProgram` (C_L is the
  schedule), :class:`BankModulated` (C_L = C_L,max cos(sigma), sigma a schedule, C_D fixed),
  :class:`AngleOfAttack` (a schedule u with user functions C_L(u), C_D(u), as in the
  classical optimal re-entry problems); :class:`jaxentry.aero.MachAlphaTable` (in
  ``_aero_tables.py``) flies a (Mach, alpha) table on a schedule of this module. The
  paper's polynomials in (rho - rho_e) and (v - v_e) are
  :class:`jaxentry.aero.Polynomial`; C_D through a drag polar is
  :class:`jaxentry.aero.ParabolicPolar` around any of these.

:func:`default_parameters` says which leaves of a model are "the program" (what a fit
changes by default): polynomial lift coefficients, knot values, bank or angle-of-attack
schedules -- never scales, knots, polar constants or user constants.

Units: schedule variables are in the user's units (speed [length/time], energy
[length^2/time^2], density [mass/length^3], altitude [length], time [time]; Mach [-]);
angles in rad.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..core._validate import as_float, check_increasing, concrete_array
from ._aero import (
    AbstractAero,
    FlightCondition,
)
from ._interpolation import hermite

__all__ = [
    "VARIABLES",
    "flight_variable",
    "AbstractSchedule",
    "ConstantSchedule",
    "PolynomialSchedule",
    "PiecewiseLinear",
    "Spline",
    "Sum",
    "Reversals",
    "Bounded",
    "Positive",
    "LiftProgram",
    "BankModulated",
    "AngleOfAttack",
    "newtonian_plate",
    "default_parameters",
    "logit",
    "inverse_softplus",
]

#: Flight variables a schedule may depend on.
VARIABLES = (
    "speed",
    "energy",
    "density",
    "altitude",
    "time",
    "speed_offset",
    "density_offset",
    "energy_offset",
    "mach",
)


def flight_variable(condition: FlightCondition, name: str) -> Float[Array, ""]:
    """The flight variable ``name`` (one of :data:`VARIABLES`) at ``condition``.

    ``energy`` is the specific mechanical energy v^2/2 - mu/(R + h) [length^2/time^2]
    (mu = v_c^2 R); ``speed_offset`` and ``density_offset`` are v - v_e and rho - rho_e;
    ``energy_offset`` is the kinetic part of the energy change, (v^2 - v_e^2) / 2;
    ``mach`` is the Mach number [-] (``condition.mach``: NaN where the atmosphere has no
    temperature, and the solvers refuse a schedule in Mach on such an atmosphere).
    """
    c = condition
    if name == "speed":
        return c.speed
    if name == "speed_offset":
        return c.speed - c.entry_speed
    if name == "density":
        return c.density
    if name == "density_offset":
        return c.density - c.entry_density
    if name == "altitude":
        return c.altitude
    if name == "time":
        return c.time
    if name == "energy":
        mu = c.circular_speed**2 * c.radius
        return 0.5 * c.speed**2 - mu / (c.radius + c.altitude)
    if name == "energy_offset":
        return 0.5 * (c.speed**2 - c.entry_speed**2)
    if name == "mach":
        return c.mach
    raise ValueError(f"variable must be one of {VARIABLES}; got {name!r}")


def _check_variable(name: str) -> str:
    if name not in VARIABLES:
        raise ValueError(f"variable must be one of {VARIABLES}; got {name!r}")
    return name


# --------------------------------------------------------------------------------------
# schedules
# --------------------------------------------------------------------------------------
class AbstractSchedule(eqx.Module):
    """A scalar function of the flight condition with array-leaf parameters."""

    @property
    def needs_temperature(self) -> bool:
        """True for a schedule in the Mach number (``variable="mach"``): the solvers then
        need an atmosphere with temperature (see :class:`jaxentry.aero.AbstractAero`)."""
        return getattr(self, "variable", None) == "mach"

    @abc.abstractmethod
    def __call__(self, condition: FlightCondition) -> Float[Array, ""]:
        """The schedule's value at ``condition``."""

    def program_parameters(self) -> PyTree[Array]:
        """The leaves a fit or optimisation changes by default (``where`` for
        :func:`equinox.tree_at`: a node or a tuple of nodes of this model).

        Override in a model that has a natural program; the default raises.
        """
        raise ValueError(
            f"no default parameters for {type(self).__name__}; pass parameters=<function "
            "selecting the leaves to fit>"
        )


class ConstantSchedule(AbstractSchedule):
    """A constant ``value``."""

    value: Float[Array, ""] = eqx.field(converter=as_float)

    def program_parameters(self):
        return self.value

    def __call__(self, condition):
        return self.value + jnp.zeros_like(condition.speed)


class PolynomialSchedule(AbstractSchedule):
    """``sum_i coefficients[i] * ((variable - offset) / scale)**i``.

    Arguments:
        coefficients: shape (m,), lowest power first.
        variable: one of :data:`VARIABLES`.
        scale: divides the variable (pick it so the coefficients are of similar size).
        offset: subtracted from the variable first (same units).
    """

    coefficients: Float[Array, " m"] = eqx.field(converter=as_float)
    variable: str = eqx.field(static=True, converter=_check_variable, default="speed")
    scale: Float[Array, ""] = eqx.field(converter=as_float, default=1.0)
    offset: Float[Array, ""] = eqx.field(converter=as_float, default=0.0)

    def __check_init__(self):
        if self.coefficients.ndim != 1 or self.coefficients.size == 0:
            raise ValueError(
                f"coefficients must be a non-empty 1-D array; got {self.coefficients.shape}"
            )

    def program_parameters(self):
        return self.coefficients

    def __call__(self, condition):
        x = (flight_variable(condition, self.variable) - self.offset) / self.scale
        out = jnp.zeros_like(x)
        for c in self.coefficients[::-1]:
            out = out * x + c
        return out


def _check_knots(knots, values, minimum: int):
    if knots.ndim != 1 or values.shape != knots.shape or knots.shape[0] < minimum:
        raise ValueError(
            f"knots and values must be 1-D arrays of one length >= {minimum}; got "
            f"{knots.shape} and {values.shape}"
        )
    check_increasing("knots", knots)


class PiecewiseLinear(AbstractSchedule):
    """Linear interpolation of ``values`` at ``knots`` of a flight variable.

    Outside the knots the end values are held. Continuous, with kinks at the knots
    (a trajectory's gradient is still defined almost everywhere).

    Arguments:
        knots: strictly increasing values of ``variable`` (>= 2).
        values: the schedule at the knots.
        variable: one of :data:`VARIABLES` (default ``"speed"``).
    """

    knots: Float[Array, " n"] = eqx.field(converter=as_float)
    values: Float[Array, " n"] = eqx.field(converter=as_float)
    variable: str = eqx.field(static=True, converter=_check_variable, default="speed")

    def __check_init__(self):
        _check_knots(self.knots, self.values, 2)

    def program_parameters(self):
        return self.values

    def __call__(self, condition):
        x = flight_variable(condition, self.variable)
        return jnp.interp(x, self.knots, self.values)


class Spline(AbstractSchedule):
    """C1 cubic Hermite (Catmull-Rom) spline through ``values`` at ``knots``.

    Smooth first derivative, so trajectories and their gradients vary smoothly with the
    flight variable; end values held outside the knots.

    Arguments: as :class:`PiecewiseLinear` (>= 2 knots).
    """

    knots: Float[Array, " n"] = eqx.field(converter=as_float)
    values: Float[Array, " n"] = eqx.field(converter=as_float)
    variable: str = eqx.field(static=True, converter=_check_variable, default="speed")

    def __check_init__(self):
        _check_knots(self.knots, self.values, 2)

    def program_parameters(self):
        return self.values

    def __call__(self, condition):
        x = jnp.clip(flight_variable(condition, self.variable), self.knots[0], self.knots[-1])
        return hermite(self.knots, self.values, x)


class Sum(AbstractSchedule):
    """The sum of several schedules (e.g. a speed schedule plus a time schedule)."""

    terms: tuple[AbstractSchedule, ...]

    def __init__(self, *terms: AbstractSchedule):
        if not terms:
            raise ValueError("Sum needs at least one schedule")
        self.terms = tuple(terms)

    def program_parameters(self):
        out = []
        for t in self.terms:
            p = t.program_parameters()
            out.extend(p if isinstance(p, tuple) else (p,))
        return tuple(out)

    def __call__(self, condition):
        return sum(t(condition) for t in self.terms)


#: Flight variables that grow along a flight (the others fall during an entry).
_INCREASING = ("time", "density", "density_offset")


class Reversals(AbstractSchedule):
    """A bank-angle program with reversals: ``magnitude`` with its sign flipped at each
    switch point of a flight variable (the 3-DOF model's lateral guidance).

    sigma = initial_sign * magnitude * prod_k tanh((x - x_k) / width) * d, with d = +1 for
    a variable that falls along a flight (speed, energy, altitude) and -1 for one that
    grows (time, density), so the sign is ``initial_sign`` at entry and flips smoothly
    (over about ``width``) at each switch: the program is differentiable in the switch
    points, which an optimiser can move.

    Arguments:
        magnitude: the bank magnitude [rad], a schedule (e.g.
            :class:`ConstantSchedule`, or :class:`PiecewiseLinear` in energy).
        switches: the switch points, values of ``variable`` in its units.
        variable: one of :data:`VARIABLES` (default ``"time"``).
        width: the smoothing width, in the variable's units, > 0 (default 1.0: one second
            for a time program in SI; set it for your variable).
        initial_sign: the sign at entry, +1 (a right bank first) or -1.
    """

    magnitude: AbstractSchedule
    switches: Float[Array, " k"] = eqx.field(converter=as_float)
    variable: str = eqx.field(static=True, converter=_check_variable, default="time")
    width: Float[Array, ""] = eqx.field(converter=as_float, default=1.0)
    initial_sign: float = eqx.field(static=True, default=1.0)

    def __check_init__(self):
        if self.switches.ndim != 1:
            raise ValueError(f"switches must be a 1-D array; got shape {self.switches.shape}")
        w = concrete_array(self.width)
        if w is not None and not (np.isfinite(w).all() and (w > 0).all()):
            raise ValueError(f"width must be finite and > 0; got {w}")
        if self.initial_sign not in (1.0, -1.0, 1, -1):
            raise ValueError(f"initial_sign must be +1 or -1; got {self.initial_sign!r}")

    def program_parameters(self):
        p = self.magnitude.program_parameters()
        return (*(p if isinstance(p, tuple) else (p,)), self.switches)

    def __call__(self, condition):
        x = flight_variable(condition, self.variable)
        d = -1.0 if self.variable in _INCREASING else 1.0
        factors = jnp.tanh((x - self.switches) / self.width) * d
        return self.initial_sign * self.magnitude(condition) * jnp.prod(factors)


def logit(p: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Inverse of the logistic sigmoid: log(p / (1 - p))."""
    p = as_float(p)
    return jnp.log(p) - jnp.log1p(-p)


def inverse_softplus(y: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Inverse of softplus(x) = log(1 + e^x), for y > 0."""
    y = as_float(y)
    return y + jnp.log(-jnp.expm1(-y))


class Bounded(AbstractSchedule):
    """``lower + (upper - lower) * sigmoid(raw(condition))``: always inside (lower, upper).

    The bounds are kept by the smooth transform for *every* parameter value, so an
    unconstrained optimiser can move the raw parameters freely. Use :meth:`around` to
    build one whose value equals given knot values.
    """

    raw: AbstractSchedule
    lower: Float[Array, ""] = eqx.field(converter=as_float)
    upper: Float[Array, ""] = eqx.field(converter=as_float)

    def __check_init__(self):
        lo, hi = concrete_array(self.lower), concrete_array(self.upper)
        if lo is not None and hi is not None and not lo < hi:
            raise ValueError(f"lower must be < upper; got {lo} and {hi}")

    def program_parameters(self):
        return self.raw.program_parameters()

    def __call__(self, condition):
        return self.lower + (self.upper - self.lower) * jax.nn.sigmoid(self.raw(condition))

    @classmethod
    def around(cls, schedule_type, knots, values, lower, upper, variable="speed") -> Bounded:
        """A bounded :class:`PiecewiseLinear` or :class:`Spline` through ``values``.

        ``values`` must lie strictly inside (lower, upper).
        """
        v, lo, hi = as_float(values), as_float(lower), as_float(upper)
        vc = concrete_array(v)
        if vc is not None and not ((vc > float(lo)) & (vc < float(hi))).all():
            raise ValueError(f"values must lie in ({float(lo)}, {float(hi)}); got {vc.tolist()}")
        raw = schedule_type(knots, logit((v - lo) / (hi - lo)), variable)
        return cls(raw, lo, hi)


class Positive(AbstractSchedule):
    """``lower + softplus(raw(condition))``: always above ``lower``."""

    raw: AbstractSchedule
    lower: Float[Array, ""] = eqx.field(converter=as_float, default=0.0)

    def program_parameters(self):
        return self.raw.program_parameters()

    def __call__(self, condition):
        return self.lower + jax.nn.softplus(self.raw(condition))


# --------------------------------------------------------------------------------------
# programs (aero models)
# --------------------------------------------------------------------------------------
class LiftProgram(AbstractAero):
    """``C_L = schedule(condition)``, ``C_D = drag`` (default 0: wrap it in a polar).

    Example: a bounded spline in speed with the paper's polar::

        prog = ParabolicPolar(LiftProgram(Bounded.around(Spline, v_knots, cl, 0.0, 0.8)),
                              cd0=0.4, k=0.6)
    """

    schedule: AbstractSchedule
    drag: Float[Array, ""] = eqx.field(converter=as_float, default=0.0)

    def program_parameters(self):
        return self.schedule.program_parameters()

    def __call__(self, condition):
        cl = self.schedule(condition)
        return cl, self.drag + jnp.zeros_like(cl)

    def reference_drag(self):
        return self.drag


class BankModulated(AbstractAero):
    """Bank-angle modulation: ``C_L = lift_max * cos(sigma)``, ``C_D = drag``.

    The vertical component of a fixed lift vector is steered by the bank angle sigma
    [rad], a schedule (bound it with :class:`Bounded`, e.g. to (0, pi)). In this planar
    model the horizontal component is ignored (no cross-range).
    """

    bank: AbstractSchedule
    lift_max: Float[Array, ""] = eqx.field(converter=as_float)
    drag: Float[Array, ""] = eqx.field(converter=as_float)

    def program_parameters(self):
        return self.bank.program_parameters()

    def __call__(self, condition):
        sigma = self.bank(condition)
        return self.lift_max * jnp.cos(sigma), self.drag + jnp.zeros_like(sigma)

    def reference_drag(self):
        return self.drag


def newtonian_plate(alpha, params):
    """Newtonian flat plate: ``C_L = 2 sin^2(a) cos(a)``, ``C_D = cd0 + 2 sin^3(a)``.

    ``params`` is a dict with ``"cd0"`` (default 0). A ready-made ``(C_L, C_D)(u)`` pair for
    :class:`AngleOfAttack`, as in the classical optimal re-entry problems.
    """
    cd0 = 0.0 if params is None else params.get("cd0", 0.0)
    s, c = jnp.sin(alpha), jnp.cos(alpha)
    return 2.0 * s**2 * c, cd0 + 2.0 * s**3


class AngleOfAttack(AbstractAero):
    """A control program ``u = angle(condition)`` with user aerodynamics ``(C_L, C_D)(u)``.

    Arguments:
        angle: the schedule of the control (angle of attack [rad], say); bound it with
            :class:`Bounded`.
        coefficients: ``fn(u, params) -> (C_L, C_D)``, held static (define it once at
            module level), e.g. :func:`newtonian_plate`.
        params: pytree of array leaves passed to ``coefficients`` (fixed by default fits).
    """

    angle: AbstractSchedule
    coefficients: Callable[[Array, Any], tuple[Array, Array]] = eqx.field(static=True)
    params: PyTree[Array] = None

    def program_parameters(self):
        return self.angle.program_parameters()

    def __call__(self, condition):
        u = self.angle(condition)
        cl, cd = self.coefficients(u, self.params)
        return jnp.asarray(cl) + 0 * u, jnp.asarray(cd) + 0 * u


# --------------------------------------------------------------------------------------
# which leaves are "the program"
# --------------------------------------------------------------------------------------
def default_parameters(model: AbstractAero | AbstractSchedule) -> PyTree[Array]:
    """The leaves of ``model`` that a fit or optimisation changes by default.

    Usable as ``where`` in :func:`equinox.tree_at`: returns a node or a tuple of nodes of
    ``model``; it is the model's own :meth:`~jaxentry.aero.AbstractAero.program_parameters`.
    Polynomial lift coefficients (not drag, scales), knot values (not knots), schedule
    coefficients, constant C_L, bank and angle schedules; a polar passes through to its lift
    model. Raises ``ValueError`` for models without one (pass ``parameters=``).
    """
    method = getattr(model, "program_parameters", None)
    if method is None:
        raise ValueError(
            f"no default parameters for {type(model).__name__}; pass parameters=<function "
            "selecting the leaves to fit>"
        )
    return method()
