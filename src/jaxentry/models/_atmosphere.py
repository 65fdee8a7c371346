"""Atmosphere models: density, and optionally temperature, as functions of altitude.

Every model is an :class:`equinox.Module` whose parameters are array leaves, so that
``jax.grad`` and ``jax.vmap`` see them. Units are the user's own consistent units
(SI or ft-slug-s): altitude in length units, density in mass per length cubed. A model
with a temperature gives it in kelvin whatever the other units, and its gas constant in
length^2 / (time^2 K), so that the speed of sound comes out in length/time.

:func:`jaxentry.atmosphere.us76` (``_us76.py``) is the U.S. Standard Atmosphere 1976 (0 to
1000 km, SI), a :class:`Tabulated` with temperatures read from the table shipped with the
package.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float, check_increasing, check_positive, concrete_array
from ..core._validity import check, finite_leaves
from ._interpolation import interval, monotone_slopes, natural_spline_second_derivatives

__all__ = [
    "AbstractAtmosphere",
    "Exponential",
    "Tabulated",
    "AIR_GAS_CONSTANT",
    "AIR_HEAT_CAPACITY_RATIO",
]

#: Specific gas constant of dry air, 287.05287 J/(kg K) (ISO 2533:1975; the U.S. Standard
#: Atmosphere 1976's R*/M0 to 5e-7). SI: multiply by (1 / 0.3048)^2 for ft^2/(s^2 K).
AIR_GAS_CONSTANT = 287.05287

#: Ratio of specific heats of air, 1.4 (U.S. Standard Atmosphere 1976, Table 2).
AIR_HEAT_CAPACITY_RATIO = 1.4

_GAS_CONSTANT = Rule("gas_constant", 0.0, lo_open=True, unit="(length^2/(time^2 K))")
_HEAT_CAPACITY_RATIO = Rule("heat_capacity_ratio", 1.0, lo_open=True)


class AbstractAtmosphere(eqx.Module):
    """Base class: subclasses implement :meth:`density`, and may implement
    :meth:`temperature` (then :meth:`speed_of_sound` and :meth:`mach` work too)."""

    @abc.abstractmethod
    def density(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Density [mass/length^3] at ``altitude`` [length] above the surface."""

    @property
    def has_temperature(self) -> bool:
        """Whether the model has a temperature (so :meth:`speed_of_sound` and :meth:`mach`
        work), decided from its structure, never from traced values.

        Default: True when the subclass implements :meth:`speed_of_sound`; :class:`Tabulated`
        and :class:`Exponential` say whether they were given a temperature.
        """
        return type(self).speed_of_sound is not AbstractAtmosphere.speed_of_sound

    def temperature(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Temperature [K] at ``altitude`` [length] above the surface.

        Raises ``ValueError`` for a model without a temperature (the default).
        """
        raise ValueError(_no_temperature(self))

    def speed_of_sound(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Speed of sound ``sqrt(gamma R T)`` [length/time] at ``altitude`` [length].

        Raises ``ValueError`` for a model without a temperature (the default).
        """
        raise ValueError(_no_temperature(self))

    def mach(
        self, altitude: Float[ArrayLike, "..."], speed: Float[ArrayLike, "..."]
    ) -> Float[Array, "..."]:
        """Mach number of ``speed`` [length/time] at ``altitude`` [length] (broadcast).

        Raises ``ValueError`` for a model without a temperature.
        """
        return as_float(speed) / self.speed_of_sound(altitude)

    def validity(self) -> list:
        """``(Rule, value)`` items the parameters must satisfy (default: all finite).

        The solvers check them concretely (``ValueError``) and traced
        (``Status.INVALID_INPUT``); override to add ranges.
        """
        return finite_leaves("parameters", self)

    def local_scale_height(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Local density scale height ``-rho / (d rho / d h)`` [length] (by autodiff)."""

        def log_rho(h):
            return jnp.log(self.density(h))

        h = as_float(altitude)
        slope = jnp.vectorize(jax.grad(log_rho))(h)
        return -1.0 / slope


def _no_temperature(model) -> str:
    return (
        f"{type(model).__name__} has no temperature; use "
        "Tabulated(altitudes, densities, temperatures) (e.g. jaxentry.atmosphere.us76()) "
        "or Exponential(rho0, scale_height, temperature=...)"
    )


class Exponential(AbstractAtmosphere):
    """Isothermal exponential atmosphere ``rho = rho0 * exp(-h / scale_height)``.

    Arguments:
        rho0: density at the surface, h = 0 [mass/length^3].
        scale_height: density scale height H = 1/beta [length].
        temperature: the isothermal temperature [K], optional (default ``None``: the
            model has no temperature, and :meth:`temperature` raises ``ValueError``).
            Stored as ``isothermal_temperature``.
        gas_constant: specific gas constant [length^2/(time^2 K)] for the speed of
            sound (default 287.05287 J/(kg K), air, SI); used only with ``temperature``.
        heat_capacity_ratio: ratio of specific heats gamma (default 1.4); used only with
            ``temperature``.

    Without ``temperature`` the model has exactly the two leaves ``rho0`` and
    ``scale_height``; with it, ``isothermal_temperature``, ``gas_constant`` and
    ``heat_capacity_ratio`` are leaves too.
    """

    rho0: Float[Array, ""]
    scale_height: Float[Array, ""]
    isothermal_temperature: Float[Array, ""] | None
    gas_constant: Float[Array, ""] | None
    heat_capacity_ratio: Float[Array, ""] | None

    def __init__(
        self,
        rho0: Float[ArrayLike, ""],
        scale_height: Float[ArrayLike, ""],
        temperature: Float[ArrayLike, ""] | None = None,
        *,
        gas_constant: Float[ArrayLike, ""] = AIR_GAS_CONSTANT,
        heat_capacity_ratio: Float[ArrayLike, ""] = AIR_HEAT_CAPACITY_RATIO,
    ):
        self.rho0 = as_float(rho0)
        self.scale_height = as_float(scale_height)
        if temperature is None:
            self.isothermal_temperature = None
            self.gas_constant = None
            self.heat_capacity_ratio = None
        else:
            self.isothermal_temperature = as_float(temperature)
            self.gas_constant = as_float(gas_constant)
            self.heat_capacity_ratio = as_float(heat_capacity_ratio)

    def validity(self) -> list:
        items = [
            (Rule("rho0", 0.0, lo_open=True, unit="(mass/length^3)"), self.rho0),
            (Rule("scale_height", 0.0, lo_open=True, unit="(length)"), self.scale_height),
        ]
        if self.isothermal_temperature is not None:
            items += [
                (Rule("temperature", 0.0, lo_open=True, unit="(K)"), self.isothermal_temperature),
                (_GAS_CONSTANT, self.gas_constant),
                (_HEAT_CAPACITY_RATIO, self.heat_capacity_ratio),
            ]
        return items

    def __check_init__(self):
        check(self.validity())

    @property
    def has_temperature(self) -> bool:
        return self.isothermal_temperature is not None

    def density(self, altitude):
        return self.rho0 * jnp.exp(-as_float(altitude) / self.scale_height)

    def temperature(self, altitude):
        if self.isothermal_temperature is None:
            raise ValueError(_no_temperature(self))
        return self.isothermal_temperature * jnp.ones_like(as_float(altitude))

    def speed_of_sound(self, altitude):
        t = self.temperature(altitude)
        return jnp.sqrt(self.heat_capacity_ratio * self.gas_constant * t)


class Tabulated(AbstractAtmosphere):
    """Tabulated density, and optionally temperature, interpolated in altitude.

    Density is a natural cubic spline in log-density: C2 (continuous second
    derivative), so trajectories and their gradients through it are smooth. Outside the
    table, log-density is extended linearly with the end slopes (an exponential atmosphere
    with the local scale height).

    Temperature, when given, is a monotone piecewise cubic (Hermite, C1): the node
    slopes are the three-point (parabola) estimates, limited as Fritsch & Carlson (1980)
    and Hyman (1983) so that the curve never leaves the range of its two nodes in any
    interval (no overshoot at the kinks of a layered profile) and is flat at a node
    that is a local extremum or the end of an isothermal layer. Outside the table the
    temperature is held at the end values. It is third-order accurate where the profile
    is smooth; a C1 curve rounds a kink of the profile over the intervals next to it, so
    put nodes close together there (as :func:`jaxentry.atmosphere.us76` does).

    Arguments:
        altitudes: strictly increasing altitudes [length], at least 3.
        densities: positive densities [mass/length^3] at those altitudes.
        temperatures: positive temperatures [K] at those altitudes, optional (default
            ``None``: the model has no temperature, and :meth:`temperature` raises
            ``ValueError``).
        gas_constant: specific gas constant [length^2/(time^2 K)] of the speed of sound
            ``sqrt(gamma R T)`` (default 287.05287 J/(kg K), air, SI; in ft-slug-s units
            pass ``287.05287 / 0.3048**2``); used only with ``temperatures``.
        heat_capacity_ratio: ratio of specific heats gamma (default 1.4); used only with
            ``temperatures``.

    The table values are leaves: ``jax.grad`` of a density or temperature with respect
    to the arrays passed in goes through the spline (build the model inside the
    differentiated function).
    """

    altitudes: Float[Array, " n"]
    log_density: Float[Array, " n"]
    second_derivative: Float[Array, " n"]
    temperatures: Float[Array, " n"] | None
    temperature_slopes: Float[Array, " n"] | None
    gas_constant: Float[Array, ""] | None
    heat_capacity_ratio: Float[Array, ""] | None

    def __init__(
        self,
        altitudes: Float[ArrayLike, " n"],
        densities: Float[ArrayLike, " n"],
        temperatures: Float[ArrayLike, " n"] | None = None,
        *,
        gas_constant: Float[ArrayLike, ""] = AIR_GAS_CONSTANT,
        heat_capacity_ratio: Float[ArrayLike, ""] = AIR_HEAT_CAPACITY_RATIO,
    ):
        h = as_float(altitudes)
        rho = as_float(densities)
        if h.ndim != 1 or h.shape != rho.shape or h.shape[0] < 3:
            raise ValueError(
                "altitudes and densities must be 1-D arrays of the same length >= 3; "
                f"got shapes {h.shape} and {rho.shape}"
            )
        check_increasing("altitudes", h)
        check_positive("densities", rho, unit="(mass/length^3)")
        # numpy for a concrete table: an eager jnp.log compiles a kernel per table length
        # (about 40 ms each, paid at import by the tabulated presets)
        rho_c = concrete_array(rho)
        y = jnp.log(rho) if rho_c is None else jnp.asarray(np.log(rho_c))
        self.altitudes = h
        self.log_density = y
        self.second_derivative = natural_spline_second_derivatives(h, y)
        if temperatures is None:
            self.temperatures = None
            self.temperature_slopes = None
            self.gas_constant = None
            self.heat_capacity_ratio = None
            return
        t = as_float(temperatures)
        if t.shape != h.shape:
            raise ValueError(
                "temperatures must be a 1-D array of the same length as altitudes; "
                f"got shape {t.shape} for {h.shape[0]} altitudes"
            )
        check_positive("temperatures", t, unit="(K)")
        gas = as_float(gas_constant)
        gamma = as_float(heat_capacity_ratio)
        _GAS_CONSTANT.check(gas)
        _HEAT_CAPACITY_RATIO.check(gamma)
        self.temperatures = t
        self.temperature_slopes = monotone_slopes(h, t)
        self.gas_constant = gas
        self.heat_capacity_ratio = gamma

    def validity(self) -> list:
        items = finite_leaves("parameters", self)
        if self.temperatures is not None:
            items += [
                (Rule("temperatures", 0.0, lo_open=True, unit="(K)"), self.temperatures),
                (_GAS_CONSTANT, self.gas_constant),
                (_HEAT_CAPACITY_RATIO, self.heat_capacity_ratio),
            ]
        return items

    @property
    def has_temperature(self) -> bool:
        return self.temperatures is not None

    def density(self, altitude):
        h = as_float(altitude)
        x, y, m = self.altitudes, self.log_density, self.second_derivative
        i = interval(x, h)
        x0, x1 = x[i], x[i + 1]
        y0, y1 = y[i], y[i + 1]
        m0, m1 = m[i], m[i + 1]
        d = x1 - x0
        a = (x1 - h) / d
        b = (h - x0) / d
        inside = a * y0 + b * y1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * d**2 / 6.0
        slope_lo = (y[1] - y[0]) / (x[1] - x[0]) - (x[1] - x[0]) * (2 * m[0] + m[1]) / 6.0
        slope_hi = (y[-1] - y[-2]) / (x[-1] - x[-2]) + (x[-1] - x[-2]) * (m[-2] + 2 * m[-1]) / 6.0
        below = y[0] + slope_lo * (h - x[0])
        above = y[-1] + slope_hi * (h - x[-1])
        logr = jnp.where(h < x[0], below, jnp.where(h > x[-1], above, inside))
        return jnp.exp(logr)

    def temperature(self, altitude):
        if self.temperatures is None:
            raise ValueError(_no_temperature(self))
        x, t, s = self.altitudes, self.temperatures, self.temperature_slopes
        h = jnp.clip(as_float(altitude), x[0], x[-1])  # held at the end values outside
        i = interval(x, h)
        d = x[i + 1] - x[i]
        u = (h - x[i]) / d
        h00 = (1.0 + 2.0 * u) * (1.0 - u) ** 2
        h10 = u * (1.0 - u) ** 2
        h01 = u**2 * (3.0 - 2.0 * u)
        h11 = u**2 * (u - 1.0)
        return h00 * t[i] + h10 * d * s[i] + h01 * t[i + 1] + h11 * d * s[i + 1]

    def speed_of_sound(self, altitude):
        t = self.temperature(altitude)
        return jnp.sqrt(self.heat_capacity_ratio * self.gas_constant * t)
