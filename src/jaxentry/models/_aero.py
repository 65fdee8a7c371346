"""Aerodynamic models: lift and drag coefficients from the flight condition.

An aero model is an :class:`equinox.Module` called with a :class:`FlightCondition` and
returning ``(C_L, C_D)``. Model parameters are array leaves so that they can be fitted
(``jax.grad``) and batched (``jax.vmap``). Quantities in the flight condition are in the
user's own consistent units (SI or ft-slug-s); the coefficients are dimensionless.

Lift is positive "up" (it turns the flight path upward, away from the planet).

Tables: :class:`Tabulated` against speed here; :class:`jaxentry.aero.MachTable` against
the Mach number and :class:`jaxentry.aero.MachAlphaTable` on a (Mach, angle of attack)
grid (``_aero_tables.py``), the angle from a
schedule of :mod:`jaxentry.programs` or a trim line. The Mach number is ``condition.mach``,
so the two Mach tables need an atmosphere with temperature (``jaxentry.planets.EARTH_US76``,
or ``Exponential(..., temperature=...)``): the solvers raise ``ValueError`` before
compiling otherwise.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import Any, ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float, PyTree

from ..core._validate import as_float, check_increasing
from ..core._validity import finite_leaves
from ._interpolation import hermite

__all__ = [
    "FlightCondition",
    "AbstractAero",
    "Constant",
    "Polynomial",
    "ParabolicPolar",
    "Tabulated",
    "FromCallable",
    "LiftSign",
]


class FlightCondition(eqx.Module):
    """The flight condition an aero model sees (dimensional, user's units).

    Attributes:
        speed: speed relative to the planet [length/time].
        density: atmospheric density [mass/length^3].
        altitude: altitude above the surface [length].
        entry_speed: speed at the entry point [length/time].
        entry_density: density at the entry altitude [mass/length^3].
        time: time since entry [time]. The series solver has no time axis and passes NaN,
            so a time-dependent program gives a non-finite status there, never a silent
            wrong answer.
        flight_path_angle: flight-path angle [rad], negative below the horizontal.
        circular_speed: sqrt(mu / R) of the planet [length/time].
        radius: the planet's radius [length].
        mach: the Mach number [-], planet-relative speed over the local speed of sound
            (:meth:`jaxentry.atmosphere.AbstractAtmosphere.speed_of_sound`). NaN where the
            atmosphere has no temperature (the default, for a condition built without
            it), so a model that reads it gives a non-finite result there, never a silent
            wrong one; the solvers refuse a model that declares ``needs_temperature``
            on such an atmosphere before compiling.
    """

    speed: Float[Array, ""]
    density: Float[Array, ""]
    altitude: Float[Array, ""]
    entry_speed: Float[Array, ""]
    entry_density: Float[Array, ""]
    time: Float[Array, ""]
    flight_path_angle: Float[Array, ""]
    circular_speed: Float[Array, ""]
    radius: Float[Array, ""]
    mach: Float[Array, ""] = eqx.field(default=np.nan, converter=as_float)


class AbstractAero(eqx.Module):
    """Base class: ``model(condition) -> (C_L, C_D)``.

    A model that reads ``condition.mach`` sets the class attribute
    ``needs_temperature = True``: the solvers then raise ``ValueError`` before compiling
    when the planet's atmosphere has no temperature (where the Mach number is NaN). The
    solvers look for it anywhere in the vehicle's aero pytree, so a wrapper
    (:class:`LiftSign`, :class:`ParabolicPolar`) around such a model needs nothing.
    """

    #: True for a model that reads ``condition.mach`` (needs an atmosphere with temperature).
    needs_temperature: ClassVar[bool] = False

    @abc.abstractmethod
    def __call__(self, condition: FlightCondition) -> tuple[Float[Array, ""], Float[Array, ""]]:
        """Lift and drag coefficients (dimensionless) at ``condition``."""

    def program_parameters(self) -> PyTree[Array]:
        """The leaves a fit or optimisation changes by default (``where`` for
        :func:`equinox.tree_at`: a node or a tuple of nodes of this model).

        Override in a model that has a natural program; the default raises.
        """
        raise ValueError(
            f"no default parameters for {type(self).__name__}; pass parameters=<function "
            "selecting the leaves to fit>"
        )

    def reference_drag(self) -> Float[Array, ""] | None:
        """A representative C_D (for ballistic-coefficient conversions), if the model has one."""
        return None

    def validity(self) -> list:
        """``(Rule, value)`` items the parameters must satisfy (default: all finite).

        The solvers check them concretely (``ValueError``) and traced
        (``Status.INVALID_INPUT``); override to add ranges.
        """
        return finite_leaves("parameters", self)


class Constant(AbstractAero):
    """Constant coefficients ``C_L = lift``, ``C_D = drag``."""

    lift: Float[Array, ""] = eqx.field(converter=as_float)
    drag: Float[Array, ""] = eqx.field(converter=as_float)

    def program_parameters(self):
        return self.lift

    def __call__(self, condition):
        z = jnp.zeros_like(condition.speed)
        return self.lift + z, self.drag + z

    def reference_drag(self):
        return self.drag


class Polynomial(AbstractAero):
    """The paper's programs: polynomials in density and speed offsets from entry.

    With ``x = (rho - rho_e) / density_scale`` and ``y = (v - v_e) / speed_scale``,

        C_L = sum_ij lift[i, j] * x**i * y**j,   C_D = sum_ij drag[i, j] * x**i * y**j.

    ``lift`` (and ``drag``) may be given as 1-D arrays, meaning a polynomial in x alone.
    The paper's Table 3 program is ``lift = [0.1, 1.29653e-3, -8.4049e-7]`` with
    ``density_scale = 1 / R`` (see :func:`jaxentry.paper.case`); its Table 4 program adds
    ``(v - v_e) + (v - v_e)**2`` with ``speed_scale`` the circular speed.

    Arguments:
        lift: coefficients of C_L, shape (m,) or (m, n).
        drag: coefficients of C_D, same convention; ``None`` means C_D = 0 (use it under
            :class:`ParabolicPolar`).
        density_scale: divides rho - rho_e [mass/length^3].
        speed_scale: divides v - v_e [length/time].
    """

    lift: Float[Array, "m n"]
    drag: Float[Array, "p q"]
    density_scale: Float[Array, ""] = eqx.field(converter=as_float)
    speed_scale: Float[Array, ""] = eqx.field(converter=as_float)

    def __init__(
        self,
        lift: Float[ArrayLike, "..."],
        drag: Float[ArrayLike, "..."] | None = None,
        density_scale: Float[ArrayLike, ""] = 1.0,
        speed_scale: Float[ArrayLike, ""] = 1.0,
    ):
        self.lift = _as_2d("lift", lift)
        self.drag = _as_2d("drag", jnp.zeros((1,)) if drag is None else drag)
        self.density_scale = density_scale
        self.speed_scale = speed_scale

    def program_parameters(self):
        return self.lift

    def __call__(self, condition):
        x = (condition.density - condition.entry_density) / self.density_scale
        y = (condition.speed - condition.entry_speed) / self.speed_scale
        return _poly2(self.lift, x, y), _poly2(self.drag, x, y)


def _as_2d(name: str, c) -> Array:
    c = as_float(c)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2 or c.size == 0:
        raise ValueError(f"{name} coefficients must be a non-empty 1-D or 2-D array; got {c.shape}")
    return c


def _poly2(c: Array, x: Array, y: Array) -> Array:
    """sum_ij c[i, j] x^i y^j by nested Horner."""
    out = jnp.zeros_like(x)
    for i in range(c.shape[0] - 1, -1, -1):
        row = jnp.zeros_like(y)
        for j in range(c.shape[1] - 1, -1, -1):
            row = row * y + c[i, j]
        out = out * x + row
    return out


class ParabolicPolar(AbstractAero):
    """Parabolic drag polar on top of a lift model: ``C_D = cd0 + k * C_L**2``.

    Arguments:
        lift_model: any aero model; only its C_L is used.
        cd0: zero-lift drag coefficient.
        k: induced-drag factor.
    """

    lift_model: AbstractAero
    cd0: Float[Array, ""] = eqx.field(converter=as_float)
    k: Float[Array, ""] = eqx.field(converter=as_float)

    def program_parameters(self):
        return self.lift_model.program_parameters()

    def __call__(self, condition):
        cl, _ = self.lift_model(condition)
        return cl, self.cd0 + self.k * cl**2

    def reference_drag(self):
        return self.cd0


class Tabulated(AbstractAero):
    """Coefficients tabulated against speed, interpolated by a monotone-free cubic Hermite
    (Catmull-Rom) spline, which is C1 so that gradients are continuous.

    Outside the table the end values are held.

    Arguments:
        speeds: strictly increasing speeds [length/time], at least 2.
        lift: C_L at those speeds.
        drag: C_D at those speeds.
    """

    speeds: Float[Array, " n"]
    lift: Float[Array, " n"]
    drag: Float[Array, " n"]

    def __init__(self, speeds, lift, drag):
        self.speeds = as_float(speeds)
        self.lift = as_float(lift)
        self.drag = as_float(drag)
        n = self.speeds.shape
        if self.speeds.ndim != 1 or self.lift.shape != n or self.drag.shape != n or n[0] < 2:
            raise ValueError(
                "speeds, lift and drag must be 1-D arrays of one length >= 2; got "
                f"{self.speeds.shape}, {self.lift.shape}, {self.drag.shape}"
            )
        check_increasing("speeds", self.speeds)

    def __call__(self, condition):
        v = jnp.clip(condition.speed, self.speeds[0], self.speeds[-1])
        return hermite(self.speeds, self.lift, v), hermite(self.speeds, self.drag, v)

    def reference_drag(self):
        return jnp.mean(self.drag)


class FromCallable(AbstractAero):
    """Any user function ``fn(condition, params) -> (C_L, C_D)``.

    ``params`` is a pytree of arrays (the leaves that ``jax.grad`` and ``jax.vmap`` see);
    ``fn`` itself is held static, so define it once at module level.
    """

    fn: Callable[[FlightCondition, Any], tuple[Array, Array]] = eqx.field(static=True)
    params: PyTree[Array] = None

    def program_parameters(self):
        return self.params

    def __call__(self, condition):
        cl, cd = self.fn(condition, self.params)
        return jnp.asarray(cl) + 0 * condition.speed, jnp.asarray(cd) + 0 * condition.speed


class LiftSign(AbstractAero):
    """An aero model flown with its lift turned up (``sign = +1``) or down (``-1``).

    Full lift down is a 180 deg bank angle of a vehicle that can modulate its lift.
    """

    aero: AbstractAero
    sign: Float[Array, ""] = eqx.field(converter=as_float)

    def program_parameters(self):
        return self.aero.program_parameters()

    def __call__(self, condition):
        cl, cd = self.aero(condition)
        return self.sign * cl, cd

    def reference_drag(self):
        return self.aero.reference_drag()
