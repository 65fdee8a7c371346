"""The result type of :func:`jaxentry.metrics`: :class:`Metrics`."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ..core._display import result_repr, table_columns, to_pandas
from ..core._status import NORMAL_END, Outcome, Status, outcome_message, status_message

__all__ = [
    "Metrics",
    "Metrics3D",
    "PRESSURE_FIELDS",
    "check_pressure_outputs",
    "require_fast_kernel",
]

#: The fields only the fast kernel computes (NaN on the diffrax path, ``pressure_peaks``).
PRESSURE_FIELDS = (
    "peak_dynamic_pressure",
    "peak_dynamic_pressure_altitude",
    "peak_dynamic_pressure_speed",
    "peak_dynamic_pressure_time",
    "peak_stagnation_pressure",
)


def require_fast_kernel(what: str, use_fast_kernel: bool) -> None:
    """Raise ``ValueError`` (naming ``what``) if a flight that needs the pressure outputs
    runs on the diffrax path, which has none (before compiling)."""
    if not use_fast_kernel:
        raise ValueError(
            f"{what} needs the fast kernel (options=SolverOptions(kernel='fast') "
            "or kernel='auto'): the diffrax path finds no pressure peaks"
        )


def check_pressure_outputs(names, use_fast_kernel: bool, argument: str) -> None:
    """:func:`require_fast_kernel` if ``names`` ask for a pressure output."""
    asked = [n for n in names if n in PRESSURE_FIELDS]
    if asked:
        require_fast_kernel(f"{argument} {asked}", use_fast_kernel)


class Metrics(eqx.Module):
    """Metrics of one flight (or a batch: every field gains the batch shape).

    Units are the user's (length, time, mass of the planet and vehicle); load factors are
    in standard Earth g (``planet.standard_gravity``); angles in radians.

    Attributes:
        status: :class:`~jaxentry.Status` that ended the solve: ``HIT_FLOOR``,
            ``SKIPPED_OUT`` (climbed through the exit altitude), ``MIN_SPEED`` or
            ``TIME_LIMIT`` are normal ends; anything else is a failure, and every float
            field is then NaN.
        outcome: :class:`~jaxentry.Outcome`: ``CAPTURED`` (floor or minimum speed without
            a skip), ``SKIP_REENTRY`` (climbed above the interface on a bound orbit),
            ``ESCAPED`` (left through the exit altitude unbound), ``IN_FLIGHT`` (time
            limit on a bound orbit: undecided), ``FLYBY`` (time limit on an unbound
            orbit), ``FAILED`` (a failed solve).
        complete: (diffrax path) False if the trajectory had more extrema than
            ``max_events`` allows (the fast kernel follows them all: True), so
            that peaks after the last detected one may be missed.
        peak_load_factor: largest aerodynamic load factor |a_aero| / g0 [g], and the
            ``peak_load_altitude`` [length], ``peak_load_speed`` [length/time] and
            ``peak_load_time`` [time] where it occurred.
        peak_heat_rate: largest Sutton-Graves stagnation heat rate
            ``k sqrt(rho / r_n) V^3`` [power/area in the user's units, W/m^2 in SI], or of
            the vehicle's ``heating`` model (:mod:`jaxentry.heating`), with its altitude,
            speed and time. NaN if the vehicle has neither ``nose_radius`` nor ``heating``.
        heat_load: time integral of the heat rate over the flight [energy/area, J/m^2 in
            SI]. NaN without heating, as above.
        peak_dynamic_pressure: largest free-stream dynamic pressure rho V^2 / 2
            [pressure: Pa in SI, lbf/ft^2 in ft-slug-s], with its altitude, speed and time
            (a root-found extremum, as the other peaks).
        peak_stagnation_pressure: the stagnation-point pressure there, C_p,max times the
            peak dynamic pressure with C_p,max = 1.8394 (the hypersonic-limit Rayleigh
            pitot pressure for gamma = 1.4, :func:`jaxentry.stagnation_pressure`'s
            default) [pressure]; for another gamma, scale ``peak_dynamic_pressure``.
            Both found by the fast kernel only (``SolverOptions(kernel="fast")`` or
            ``"auto"``): the diffrax path, whose extrema are segment-ending events, has no
            pressure event, and gives NaN with ``pressure_peaks`` False.
        min_altitude: lowest altitude of the flight [length], and ``min_altitude_speed``.
        downrange: surface arc length flown [length]; ``time_of_flight`` [time].
        final_altitude, final_speed, final_flight_path_angle: the state at the end.
        n_skips: number of climbs after a periapsis (altitude maxima inside the solve plus
            one for an exit after a periapsis).
        capture_margin: highest altitude reached after the first periapsis (the Keplerian
            apoapsis of the exit orbit if the vehicle left through the exit altitude,
            ``+inf`` if that orbit is unbound) minus the interface altitude [length]; the
            final altitude minus the interface altitude if there was no periapsis.
            Negative means captured; it varies continuously with the entry state across
            the capture boundary, which is what the corridor's root finder uses.
        exit_apoapsis_altitude, exit_periapsis_altitude: apsides of the Keplerian orbit of
            the final state [length] (``inf`` apoapsis for an unbound orbit); meaningful
            for an exit (aerocapture), NaN for a failed solve.
        exit_energy: specific orbital energy of the final state [length^2/time^2].
        heating: True where the heat outputs are defined (the vehicle has a nose radius
            or a heating model, and the solve ended normally). Without either the five
            heat outputs are NaN and ``heating`` is False: flagged, never a bare NaN.
        exit_bound: True where the final state's Keplerian orbit is bound (energy < 0).
            Where it is False and the status is normal, ``exit_apoapsis_altitude`` and
            ``capture_margin`` are ``+inf`` (no apoapsis): non-finite values a normal
            status carries, flagged by this field.
        pressure_peaks: True where the five pressure outputs are defined (the fast
            kernel, a normal end). On the diffrax path they are NaN and this is False:
            flagged, never a bare NaN.

    A normal status (``ok``) means every other float output is finite.
    """

    status: Int[Array, "*batch"]
    outcome: Int[Array, "*batch"]
    complete: Bool[Array, "*batch"]
    peak_load_factor: Float[Array, "*batch"]
    peak_load_altitude: Float[Array, "*batch"]
    peak_load_speed: Float[Array, "*batch"]
    peak_load_time: Float[Array, "*batch"]
    peak_heat_rate: Float[Array, "*batch"]
    peak_heat_rate_altitude: Float[Array, "*batch"]
    peak_heat_rate_speed: Float[Array, "*batch"]
    peak_heat_rate_time: Float[Array, "*batch"]
    heat_load: Float[Array, "*batch"]
    peak_dynamic_pressure: Float[Array, "*batch"]
    peak_dynamic_pressure_altitude: Float[Array, "*batch"]
    peak_dynamic_pressure_speed: Float[Array, "*batch"]
    peak_dynamic_pressure_time: Float[Array, "*batch"]
    peak_stagnation_pressure: Float[Array, "*batch"]
    min_altitude: Float[Array, "*batch"]
    min_altitude_speed: Float[Array, "*batch"]
    downrange: Float[Array, "*batch"]
    time_of_flight: Float[Array, "*batch"]
    final_altitude: Float[Array, "*batch"]
    final_speed: Float[Array, "*batch"]
    final_flight_path_angle: Float[Array, "*batch"]
    n_skips: Int[Array, "*batch"]
    capture_margin: Float[Array, "*batch"]
    exit_apoapsis_altitude: Float[Array, "*batch"]
    exit_periapsis_altitude: Float[Array, "*batch"]
    exit_energy: Float[Array, "*batch"]
    heating: Bool[Array, "*batch"]
    exit_bound: Bool[Array, "*batch"]
    pressure_peaks: Bool[Array, "*batch"]

    @property
    def ok(self) -> Bool[Array, "*batch"]:
        """True where the solve ended normally (floor, exit, minimum speed, time limit)."""
        return jnp.isin(jnp.asarray(self.status), jnp.asarray(NORMAL_END))

    @property
    def captured(self) -> Bool[Array, "*batch"]:
        """True where the vehicle stayed in the atmosphere (outcome ``CAPTURED``)."""
        return jnp.asarray(self.outcome) == Outcome.CAPTURED

    def peak_load_factor_in(self, planet) -> Float[Array, "*batch"]:
        """The peak load factor in the planet's own surface gravity [g of ``planet``].

        ``peak_load_factor`` is in standard Earth g (``planet.standard_gravity``); this is
        ``|a_aero| / (mu / R^2)``: on Mars about 2.6 times the number in Earth g.
        """
        return self.peak_load_factor * planet.standard_gravity / planet.surface_gravity

    def status_message(self) -> str | list:
        """Readable message(s) for ``status``."""
        return status_message(self.status)

    def outcome_message(self) -> str | list:
        """Readable message(s) for ``outcome``."""
        return outcome_message(self.outcome)

    def __repr__(self) -> str:
        """Values for a small batch (statuses by name), a summary for a large one."""
        return result_repr(self, vocabularies=_VOCABULARIES, batch_field="status")

    def columns(self) -> dict:
        """Named flat numpy columns, one row per flight (``status_name``, ``outcome_name``)."""
        return table_columns(self, vocabularies=_VOCABULARIES, batch_field="status")

    def to_pandas(self):
        """A ``pandas.DataFrame``, one row per flight (needs the ``tables`` extra)."""
        return to_pandas(self.columns())


_VOCABULARIES = {"status": Status, "outcome": Outcome}


class Metrics3D(Metrics):
    """Metrics of a 3-DOF flight (an :class:`~jaxentry.EntryState3D` entry): every field
    of :class:`Metrics`, with the same meaning, plus the lateral ones.

    For the 3-DOF model ``downrange`` is the along-track distance on the great circle
    through the entry point in the entry heading, speeds and the flight-path angle are
    planet-relative, and the exit orbit (apsides, energy, capture margin) is that of the
    inertial velocity (planet-relative velocity plus omega x r).

    Attributes:
        crossrange: distance of the end point from the entry great circle [length],
            positive to the right of the entry heading.
        final_longitude, final_latitude, final_heading: the end state's planet-fixed
            longitude, latitude and heading (clockwise from north) [rad].
    """

    crossrange: Float[Array, "*batch"]
    final_longitude: Float[Array, "*batch"]
    final_latitude: Float[Array, "*batch"]
    final_heading: Float[Array, "*batch"]
