"""Classical optimal-entry problems, posed for :func:`jaxentry.optimise_program`.

:func:`shuttle_max_crossrange` is Betts' Space Shuttle maximum-crossrange re-entry
(J. T. Betts, *Practical Methods for Optimal Control and Estimation Using Nonlinear
Programming*, 2nd ed., SIAM 2010, sec. 6.1; also a dymos example): the orbiter glides from
260,000 ft at 25,600 ft/s and -1 deg, heading east from the equator, over a spherical,
non-rotating Earth with an exponential atmosphere, to 80,000 ft, 2,500 ft/s and -5 deg,
and the angle of attack and bank angle are chosen to end as far north as possible.
Betts' optimum (collocation): final latitude 34.1412 deg at 2,008.59 s; with the wing
leading-edge heat rate limited to 70 BTU/ft^2/s, 30.6255 deg at 2,198.67 s.

Here both controls are piecewise-linear schedules (``knots`` values each) in speed (the
flight is monotone in speed) or in time (Betts' own independent variable), the final time
is free (the flight ends at the 80,000 ft floor) and the terminal speed and flight-path
angle are equality constraints (each as a pair of inequalities). Units: ft, slug, s
(Betts' own).

Speed or time: without the heat limit both reach Betts' optimum. With it, the optimum
spends its first few hundred seconds high and fast, riding the limit, while the speed
falls by only a few thousand ft/s: knots even in speed leave that arc a handful of them
(60 knots: 1.4e-3 below Betts), knots even in time resolve it (60 knots: 3e-4 below).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..models._atmosphere import Exponential
from ..models._heating import AngleOfAttackHeating
from ..models._planet import Planet
from ..models._programs import AngleOfAttack, PiecewiseLinear
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ._optimise import (
    Constraint,
    OptimiseResult,
    final_speed_window,
    optimise_program,
)
from ._path_constraints import PathConstraint, heat_rate_path

__all__ = [
    "OptimalEntryProblem",
    "shuttle_max_crossrange",
    "shuttle_aero",
    "shuttle_heat_rate",
]

# Betts' data (ft, slug, s, lb): Earth, atmosphere, vehicle
_RADIUS = 20_902_900.0  # ft
_MU = 0.14076539e17  # ft^3/s^2
_RHO0 = 0.002378  # slug/ft^3
_SCALE_HEIGHT = 23_800.0  # ft
_WEIGHT = 203_000.0  # lb
_G0 = 32.174  # ft/s^2
_AREA = 2_690.0  # ft^2
_CL = (-0.20704, 0.029244)  # C_L = a0 + a1 alpha [deg]
_CD = (0.07854, -0.61592e-2, 0.621408e-3)  # C_D = b0 + b1 alpha + b2 alpha^2 [deg]
_QA = (1.0672181, -0.19213774e-1, 0.21286289e-3, -0.10117249e-5)


def shuttle_aero(alpha: Any, params: Any = None) -> tuple[Any, Any]:
    """Betts' orbiter aerodynamics: (C_L, C_D) of the angle of attack ``alpha`` [rad]
    (his fits are in degrees: C_L = -0.20704 + 0.029244 a, C_D = 0.07854 - 0.0061592 a
    + 0.000621408 a^2)."""
    a = jnp.rad2deg(alpha)
    return _CL[0] + _CL[1] * a, _CD[0] + _CD[1] * a + _CD[2] * a**2


def shuttle_heat_rate(density: Any, speed: Any, alpha: Any) -> Any:
    """Betts' wing leading-edge heat rate [BTU/ft^2/s] of density [slug/ft^3], speed
    [ft/s] and angle of attack [rad]: ``q_a(alpha) * 17700 sqrt(rho) (1e-4 v)^3.07``.
    The problem's vehicle carries it as its heating model
    (:class:`jaxentry.heating.AngleOfAttackHeating`), so the metrics' peak heat rate is
    this rate, in BTU/ft^2/s as printed (not ft-lbf/ft^2/s, the ft-slug-s power per
    area): label figures of it with ``units=jaxentry.plot.FT_SLUG_S_BTU``."""
    a = jnp.rad2deg(alpha)
    q_a = _QA[0] + _QA[1] * a + _QA[2] * a**2 + _QA[3] * a**3
    return q_a * 17_700.0 * jnp.sqrt(density) * (1e-4 * speed) ** 3.07


def _alpha_values(aero: AngleOfAttack):
    return aero.angle.values


class OptimalEntryProblem(NamedTuple):
    """An optimal-entry problem in :func:`jaxentry.optimise_program`'s terms.

    ``solve(**kwargs)`` runs it (keywords go to ``optimise_program``); ``published`` is
    the reference optimum of the objective (in the objective's units) and
    ``published_time`` its final time [time], both from ``source``. ``exit_altitude``
    [length]: where a climbing flight counts as skipped out (``None``: the entry
    altitude), set above the entry where the optimum may climb back above it.
    """

    planet: Planet
    vehicle: Vehicle
    entry: EntryState3D
    bank: PiecewiseLinear
    objective: str
    maximise: bool
    constraints: Sequence[Constraint | PathConstraint]
    parameters: Callable[[Any], Any]
    floor_altitude: float
    published: float
    published_time: float
    source: str
    exit_altitude: float | None = None

    def continued_from(self, result: OptimiseResult) -> OptimalEntryProblem:
        """This problem with the controls of an earlier ``result`` (e.g. of the problem
        without its path constraint, or with fewer knots) as the initial guess: a
        continuation. Both controls must be :class:`~jaxentry.programs.PiecewiseLinear`
        (as :func:`shuttle_max_crossrange`'s are). In the same variable, the earlier
        values are interpolated linearly onto this problem's knots; from speed to time
        (or back), the earlier optimum is flown once and its controls read at the time
        (speed) of each knot along that flight (a knot past its end takes the final
        value)."""
        angle, bank = self.vehicle.aero.angle, self.bank
        old_angle, old_bank = result.vehicle.aero.angle, result.bank
        for s in (angle, bank, old_angle, old_bank):
            if not isinstance(s, PiecewiseLinear):
                raise TypeError(
                    f"continued_from needs PiecewiseLinear controls; got {type(s).__name__}"
                )
        flight = None
        variables = {s.variable for s in (angle, bank, old_angle, old_bank)}
        if len(variables) > 1 and not variables <= {"speed", "time"}:
            raise ValueError(
                f"continued_from maps between speed and time schedules only; got {variables}"
            )
        if len(variables) > 1:
            traj = solve_exact(
                self.planet, result.vehicle, self.entry, bank=result.bank, dense=4_001,
                floor_altitude=self.floor_altitude, skip_altitude=self.exit_altitude,
            )  # fmt: skip
            flight = {"time": np.asarray(traj.time), "speed": np.asarray(traj.speed)}

        def onto(new, old):
            knots, values = np.asarray(old.knots), np.asarray(old.values)
            if flight is None or new.variable == old.variable:
                return jnp.asarray(np.interp(np.asarray(new.knots), knots, values))
            along = np.interp(flight[old.variable], knots, values)  # the control in flight
            x = flight[new.variable]
            order = np.argsort(x)
            return jnp.asarray(np.interp(np.asarray(new.knots), x[order], along[order]))

        vehicle = eqx.tree_at(lambda v: v.aero.angle.values, self.vehicle, onto(angle, old_angle))
        return self._replace(
            vehicle=vehicle, bank=eqx.tree_at(lambda b: b.values, bank, onto(bank, old_bank))
        )

    def solve(self, **kwargs) -> OptimiseResult:
        """:func:`jaxentry.optimise_program` on this problem."""
        kwargs.setdefault("exit_altitude", self.exit_altitude)
        return optimise_program(
            self.planet,
            self.vehicle,
            self.entry,
            bank=self.bank,
            objective=self.objective,
            maximise=self.maximise,
            constraints=self.constraints,
            parameters=self.parameters,
            floor_altitude=self.floor_altitude,
            **kwargs,
        )


def shuttle_max_crossrange(
    knots: int = 20,
    *,
    alpha_deg: float = 17.4,
    bank_deg: tuple[float, float] = (-75.0, 0.0),
    heat_limit: float | None = None,
    heat_node_spacing: float = 20.0,
    variable: str = "speed",
    time_span: float = 2_300.0,
) -> OptimalEntryProblem:
    """Betts' Space Shuttle maximum-crossrange re-entry (see the module docstring).

    Arguments:
        knots: the knots of each control schedule, evenly spaced in ``variable``.
        alpha_deg: the initial guess of the angle of attack [deg], at every knot (Betts'
            and dymos' 17.4 deg).
        bank_deg: the initial bank angle [deg] at entry and at the last knot (the final
            speed, or ``time_span``), linear between (dymos' guess, -75 to 0 deg;
            negative turns north).
        heat_limit: an upper limit on Betts' wing leading-edge heat rate
            (:func:`shuttle_heat_rate`) [BTU/ft^2/s], a path constraint
            (:class:`~jaxentry.PathConstraint`) at nodes every ``heat_node_spacing``
            seconds from entry to 2,600 s; Betts' heat-limited problem is
            ``heat_limit=70.0``, best solved with ``solve(method="slsqp")``. Its exit
            altitude is 400,000 ft (the flight may climb back above its entry). ``None``:
            no limit (the heat rate is still reported by the metrics).
        heat_node_spacing: the path constraint's node spacing [s].
        variable: the controls' independent variable: ``"speed"`` (knots over 2,400-25,700
            ft/s) or ``"time"`` (knots over 0 to ``time_span`` seconds, Betts' own; the
            better choice with ``heat_limit``, see the module docstring).
        time_span: the last time knot [s] with ``variable="time"``; past the end of the
            flight a knot has no effect, before it the last value is held.

    Returns:
        An :class:`OptimalEntryProblem` in ft, slug, s: maximise ``final_latitude`` [rad]
        subject to final speed = 2,500 ft/s and final flight-path angle = -5 deg at the
        80,000 ft floor. ``published`` = 34.1412 deg (in rad), ``published_time`` =
        2,008.59 s; with ``heat_limit=70.0``, Betts' heat-limited optimum, 30.6255 deg
        at 2,198.67 s.
    """
    if not isinstance(knots, int) or isinstance(knots, bool) or knots < 2:
        raise ValueError(f"knots must be an int >= 2; got {knots!r}")
    if heat_limit is not None and not (np.isfinite(heat_limit) and heat_limit > 0):
        raise ValueError(f"heat_limit must be > 0 (BTU/ft^2/s) or None; got {heat_limit!r}")
    if not (np.isfinite(heat_node_spacing) and 0 < heat_node_spacing <= 1_000):
        raise ValueError(f"heat_node_spacing must be in (0, 1000] s; got {heat_node_spacing!r}")
    if variable not in ("speed", "time"):
        raise ValueError(f"variable must be 'speed' or 'time'; got {variable!r}")
    if not (np.isfinite(time_span) and 500 <= time_span <= 10_000):
        raise ValueError(f"time_span must be in [500, 10000] s; got {time_span!r}")
    planet = Planet(
        _RADIUS, _MU, Exponential(_RHO0, _SCALE_HEIGHT), standard_gravity=_G0
    )  # no rotation, no J2: Betts' model
    start, end = bank_deg
    if variable == "speed":
        where = np.linspace(2_400.0, 25_700.0, knots)
        banks = np.linspace(end, start, knots)  # values at increasing speed: the final first
    else:
        where = np.linspace(0.0, float(time_span), knots)
        banks = np.linspace(start, end, knots)
    alpha = PiecewiseLinear(where, np.full(knots, np.deg2rad(alpha_deg)), variable=variable)
    bank = PiecewiseLinear(where, np.deg2rad(banks), variable=variable)
    vehicle = Vehicle(
        aero=AngleOfAttack(alpha, shuttle_aero),
        area_over_mass=_AREA * _G0 / _WEIGHT,
        heating=AngleOfAttackHeating(shuttle_heat_rate),
    )
    entry = EntryState3D.from_degrees(260_000.0, 25_600.0, -1.0, 0.0, 0.0, 90.0)
    gamma_f = float(np.deg2rad(-5.0))
    constraints = [
        *final_speed_window(2_500.0, 2_500.0),
        Constraint("final_flight_path_angle >= -5 deg", "final_flight_path_angle", gamma_f,
                   upper=False),
        Constraint("final_flight_path_angle <= -5 deg", "final_flight_path_angle", gamma_f),
    ]  # fmt: skip
    if heat_limit is not None:
        nodes = np.arange(0.0, 2_600.0, float(heat_node_spacing))
        constraints.append(heat_rate_path(float(heat_limit), nodes))
    limited = heat_limit is not None
    return OptimalEntryProblem(
        planet=planet,
        vehicle=vehicle,
        entry=entry,
        bank=bank,
        objective="final_latitude",
        maximise=True,
        constraints=constraints,
        parameters=_alpha_values,
        floor_altitude=80_000.0,
        published=float(np.deg2rad(30.6255 if limited else 34.1412)),
        published_time=2_198.67 if limited else 2_008.59,
        exit_altitude=400_000.0 if limited else None,
        source="Betts, Practical Methods for Optimal Control and Estimation Using "
        "Nonlinear Programming, 2nd ed. (SIAM 2010), sec. 6.1",
    )
