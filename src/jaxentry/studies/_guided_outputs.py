"""The outputs of one guided flight, for a guided Monte Carlo campaign.

``monte_carlo(..., guidance=law, flight={...})`` flies every dispersed sample with
:func:`jaxentry.fly_guided` and keeps the named outputs: the :class:`~jaxentry.GuidedFlight`
end values (:data:`GUIDED_OUTPUTS`) and, for an aerocapture with a ``capture_orbit``, the
burns to that orbit from :func:`jaxentry.capture_burns` (:data:`CAPTURE_OUTPUTS`).
:class:`GuidedOutputs` is the per-sample function; it has the ``evaluate`` form of the
metrics outputs (``(values, ok, over budget)``), so the campaign's machinery (streams,
rounds, devices, resumption) is the same.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import ArrayLike

from ..core._validate import as_float
from ..equations._capture_burns import capture_burns
from ..models._guidance import AbstractGuidance
from ..solvers._guided import fly_guided, guided_arguments

__all__ = ["GUIDED_OUTPUTS", "CAPTURE_OUTPUTS", "FLIGHT_KEYS", "GuidedOutputs", "guided_outputs"]

#: end values of a guided flight (fields of :class:`~jaxentry.GuidedFlight`)
GUIDED_OUTPUTS = (
    "final_time",
    "final_altitude",
    "final_speed",
    "final_flight_path_angle",
    "final_longitude",
    "final_latitude",
    "final_heading",
    "range_error",
    "crossrange_error",
    "miss_distance",
    "heat_load",
    "reversals",
    "exit_periapsis_altitude",
    "exit_apoapsis_altitude",
)
#: the burns from the exit orbit to ``capture_orbit`` [length/time]: the total
#: (``delta_v``) and its two parts (:class:`~jaxentry.CaptureBurns`)
CAPTURE_OUTPUTS = ("delta_v", "periapsis_raise", "apoapsis_correction")
_BURNS = {"delta_v": "total", "periapsis_raise": "periapsis_raise",
          "apoapsis_correction": "apoapsis_correction"}  # fmt: skip
#: the keywords of :func:`jaxentry.fly_guided` that ``flight=`` may give
FLIGHT_KEYS = (
    "final_speed",
    "target",
    "lateral",
    "bank_limits",
    "cycle",
    "substeps",
    "max_time",
    "floor_altitude",
)
_DEFAULTS = dict(target=None, lateral=None, bank_limits=None, cycle=1.0, substeps=2,
                 max_time=1000.0, floor_altitude=0.0)  # fmt: skip


class GuidedOutputs(eqx.Module):
    """``evaluate(planet, vehicle, entry) -> (outputs (m,), ok, False)`` of one guided
    flight: ok where it reached its end (``Status.REACHED``), and, with burns among the
    outputs, its exit orbit is bound."""

    names: tuple[str, ...] = eqx.field(static=True)
    guidance: AbstractGuidance
    final_speed: Any
    target: Any
    lateral: Any
    bank_limits: Any
    floor_altitude: Any
    capture_orbit: Any
    cycle: float = eqx.field(static=True)
    substeps: int = eqx.field(static=True)
    max_time: float = eqx.field(static=True)

    def flight_keywords(self) -> dict:
        """The keywords of :func:`jaxentry.fly_guided` that this campaign flies with."""
        return dict(
            final_speed=self.final_speed,
            target=self.target,
            lateral=self.lateral,
            bank_limits=self.bank_limits,
            cycle=self.cycle,
            substeps=self.substeps,
            max_time=self.max_time,
            floor_altitude=self.floor_altitude,
        )

    def __call__(self, planet, vehicle, entry, bank=None):
        return self.evaluate(planet, vehicle, entry, bank)[0]

    def evaluate(self, planet, vehicle, entry, bank=None):
        """(outputs (m,), ok, over budget): the flight has no step budget (its cycles are
        fixed), so never over it."""
        del bank  # the guidance commands the bank
        f = fly_guided(planet, vehicle, entry, self.guidance, **self.flight_keywords())
        out = {n: getattr(f, n) for n in self.names if n in GUIDED_OUTPUTS}
        ok = f.ok
        if any(n in CAPTURE_OUTPUTS for n in self.names):
            burns = capture_burns(
                planet,
                f.exit_periapsis_altitude,
                f.exit_apoapsis_altitude,
                target_periapsis_altitude=self.capture_orbit[0],
                target_apoapsis_altitude=self.capture_orbit[1],
            )
            for n in CAPTURE_OUTPUTS:
                out[n] = getattr(burns, _BURNS[n])
            ok = ok & burns.captured
        values = jnp.stack([jnp.asarray(out[n], float) for n in self.names])
        return values, ok, jnp.asarray(False)


def guided_outputs(
    names: Sequence[str],
    guidance: AbstractGuidance,
    flight: Mapping[str, Any] | None,
    capture_orbit: tuple[ArrayLike, ArrayLike] | None,
    nominal: tuple,
) -> GuidedOutputs:
    """The per-sample function of a guided campaign, its arguments checked on the nominal
    ``(planet, vehicle, entry)`` before anything compiles (``ValueError`` naming the
    argument: ``flight[...]`` for the flight's keywords)."""
    names = tuple(names)
    if not names:
        raise ValueError("outputs must name at least one output")
    known = GUIDED_OUTPUTS + CAPTURE_OUTPUTS
    for n in names:
        if n not in known:
            raise ValueError(f"output {n!r} of a guided campaign must be one of {known}")
    flight = dict(flight or {})
    unknown = sorted(set(flight) - set(FLIGHT_KEYS))
    if unknown:
        raise ValueError(f"flight: unknown keys {unknown}; the keys are {FLIGHT_KEYS}")
    if "final_speed" not in flight:
        raise ValueError(
            "flight must give 'final_speed' (the speed that ends the flight [length/time], "
            "or None for an aerocapture, which ends at the exit)"
        )
    settings = _DEFAULTS | flight
    planet, vehicle, entry = nominal
    try:
        guided_arguments(planet, vehicle, entry, guidance, **settings)
    except ValueError as exc:
        message = str(exc)
        for key in FLIGHT_KEYS:
            if message.startswith(key + " "):
                message = f"flight[{key!r}]" + message[len(key) :]
        raise ValueError(message) from None
    burns = [n for n in names if n in CAPTURE_OUTPUTS]
    if burns and capture_orbit is None:
        raise ValueError(
            f"outputs {burns} need capture_orbit=(periapsis altitude, apoapsis altitude) "
            "[length], the orbit the burns reach from the exit orbit"
        )
    if burns and settings["final_speed"] is not None:
        raise ValueError(
            f"outputs {burns} are an aerocapture's: give flight['final_speed'] = None (the "
            "flight then ends at the exit)"
        )
    if capture_orbit is not None:
        if len(capture_orbit) != 2:
            raise ValueError(
                "capture_orbit must be (periapsis altitude, apoapsis altitude) [length]; "
                f"got {capture_orbit!r}"
            )
        capture_orbit = tuple(as_float(x) for x in capture_orbit)
        lo, hi = (float(x) for x in capture_orbit)
        if not 0.0 < lo <= hi:
            raise ValueError(
                "capture_orbit must be (periapsis altitude, apoapsis altitude) with "
                f"0 < periapsis <= apoapsis [length]; got {(lo, hi)}"
            )
    if "heat_load" in names and not vehicle.has_heating:
        raise ValueError(
            "output 'heat_load' needs the vehicle's nose_radius (the Sutton-Graves heat "
            "rate) or a vehicle.heating model"
        )
    return GuidedOutputs(
        names=names,
        guidance=guidance,
        final_speed=None if settings["final_speed"] is None else as_float(settings["final_speed"]),
        target=None if settings["target"] is None else tuple(map(as_float, settings["target"])),
        lateral=settings["lateral"],
        bank_limits=settings["bank_limits"],
        floor_altitude=as_float(settings["floor_altitude"]),
        capture_orbit=capture_orbit,
        cycle=float(settings["cycle"]),
        substeps=settings["substeps"],
        max_time=float(settings["max_time"]),
    )
