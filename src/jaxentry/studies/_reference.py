"""``tracking_reference``: a reference trajectory and its tracking law, built by jaxentry.

Apollo's entry terminal guidance (Morth 1966; the MSL entry terminal point controller,
Mendeck & Craig 2011) flies a reference and corrects the bank with the reference's range
sensitivities, which Apollo took from adjoint equations integrated by hand-derived
formulas. Here the reference is a guided flight of the open-loop program, and the
sensitivities are derivatives of the remaining range taken by automatic differentiation
of the flight itself from each node (forward mode through the compiled flight):

* ``dR/dh`` and ``dR/dgamma`` at fixed energy (the speed moves with the altitude so the
  energy, the table's index, stays put), turned into ``F1 = dR/dD`` and
  ``F2 = dR/dhdot`` through the Jacobian of (drag, altitude rate) in (h, gamma);
* ``F3 = dR/du``: a constant change of the vertical lift fraction ``u = cos(sigma)``
  from the node to the end.

So the tables are exact derivatives of this model (rotating, oblate planet, the
vehicle's aero) rather than of a simplified one.
"""

from __future__ import annotations

from types import SimpleNamespace

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._status import Status
from ..models._guidance import (
    AbstractGuidance,
    BankLimits,
    CrossrangeDeadband,
    OpenLoop,
    ReferenceTracking,
)
from ..models._planet import Planet
from ..models._programs import AbstractSchedule
from ..models._state_3d import EntryState3D, local_basis
from ..models._vehicle import Vehicle
from ..solvers._guided import GuidedFlight, fly_guided

__all__ = ["tracking_reference", "TrackingReference"]


class TrackingReference(eqx.Module):
    """A reference flight, its tracking law and the settings it was flown with.

    Attributes:
        guidance: the :class:`~jaxentry.guidance.ReferenceTracking` law.
        open_loop: the reference program as an open-loop law (the same bank magnitude).
        target: ``(longitude, latitude)`` [rad] of the target.
        flight: the reference's :class:`~jaxentry.GuidedFlight`.
        final_speed: the end speed [length/time].
        lateral, bank_limits, cycle, substeps, max_time: as given.
    """

    guidance: ReferenceTracking
    open_loop: OpenLoop
    target: tuple[Float[Array, ""], Float[Array, ""]]
    flight: GuidedFlight
    final_speed: Float[Array, ""]
    lateral: CrossrangeDeadband | None
    bank_limits: BankLimits | None
    cycle: float = eqx.field(static=True)
    substeps: int = eqx.field(static=True)
    max_time: float = eqx.field(static=True)

    def fly(
        self,
        planet: Planet,
        vehicle: Vehicle,
        entry: EntryState3D,
        guidance: AbstractGuidance | None = None,
    ) -> GuidedFlight:
        """:func:`~jaxentry.fly_guided` with this reference's target and settings, the
        tracking law by default (``guidance=ref.open_loop`` flies the program open loop).
        Batch it with ``jax.vmap``."""
        guidance = self.guidance if guidance is None else guidance
        return fly_guided(planet, vehicle, entry, guidance, **self.flight_keywords())

    def flight_keywords(self) -> dict:
        """This reference's keywords of :func:`~jaxentry.fly_guided` (target, final speed
        [length/time], lateral logic, bank limits, cycle, substeps, max_time [time]): the
        ``flight=`` of a guided :func:`~jaxentry.monte_carlo` campaign."""
        return dict(
            target=self.target,
            final_speed=self.final_speed,
            lateral=self.lateral,
            bank_limits=self.bank_limits,
            cycle=self.cycle,
            substeps=self.substeps,
            max_time=self.max_time,
        )


def _check_reached(flight: GuidedFlight) -> None:
    if int(flight.status) != Status.REACHED:
        raise ValueError(
            f"the reference flight did not reach final_speed: {Status(int(flight.status)).message}"
        )


def _entry_track(entry: EntryState3D):
    up, east, north = local_basis(entry.longitude, entry.latitude)
    return up, jnp.sin(entry.heading) * east + jnp.cos(entry.heading) * north


def _on_track(entry: EntryState3D, angle):
    """(longitude, latitude) [rad] of the point ``angle`` [rad] down the entry's great
    circle."""
    up, forward = _entry_track(entry)
    p = jnp.cos(angle) * up + jnp.sin(angle) * forward
    return jnp.arctan2(p[1], p[0]), jnp.arcsin(jnp.clip(p[2], -1.0, 1.0))


def _along_track(entry: EntryState3D, lon, lat):
    """The angle [rad] of (lon, lat) along the entry's great circle."""
    up, forward = _entry_track(entry)
    p, _, _ = local_basis(lon, lat)
    return jnp.arctan2(p @ forward, p @ up)


def tracking_reference(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState3D,
    bank: float | AbstractSchedule,
    *,
    final_speed: ArrayLike,
    lateral: CrossrangeDeadband | None = None,
    bank_limits: BankLimits | None = None,
    target: tuple[ArrayLike, ArrayLike] | None = None,
    gain: ArrayLike = 4.0,
    cutoff_speed: ArrayLike | None = None,
    nodes: int = 40,
    cycle: float = 1.0,
    substeps: int = 2,
    max_time: float = 1000.0,
    iterations: int = 3,
) -> TrackingReference:
    """Fly a reference bank program and build its Apollo-style tracking law.

    Arguments:
        planet, vehicle, entry: the nominal case (one entry, concrete values).
        bank: the reference bank magnitude [rad]: a number or a schedule of the flight
            condition (not of time: the sensitivity flights start at each node).
        final_speed: the reference ends at this speed [length/time]; its end point is the
            target.
        lateral, bank_limits, cycle, substeps, max_time: as for
            :func:`~jaxentry.fly_guided`; the reference flies with them, so with no
            dispersions the guided flight is the reference.
        target: ``(longitude, latitude)`` [rad] the reversals steer to; by default the
            point on the entry's great circle at the reference's own range (refined
            ``iterations`` times, as reversals change the range).
        gain: the tracking law's over-control gain (Apollo's K3) [-].
        cutoff_speed: the law flies the reference's bank below this speed
            [length/time] (:class:`~jaxentry.guidance.ReferenceTracking`); by default
            2.5 times ``final_speed``. On the guidance guide's case (600 m/s end speed)
            a 1,500 m/s cutoff more than halved the dispersed median range error and
            made the flights smooth in the gain (``benchmarks/montecarlo.py``); 0
            corrects to the end.
        nodes: where the range sensitivities are taken (each a differentiated flight
            from there), evenly spaced in cycles along the reference, >= 4; the tables
            hold every cycle, the sensitivities interpolated between nodes.
        iterations: refinements of the default target, >= 1.

    Returns:
        A :class:`TrackingReference`; ``ref.fly(planet, vehicle, entry)`` flies the
        tracking law, ``ref.fly(..., guidance=ref.open_loop)`` the same program open
        loop. Raises ``ValueError`` if the reference flight does not reach
        ``final_speed``.
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int) or nodes < 4:
        raise ValueError(f"nodes must be an int >= 4; got {nodes!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise ValueError(f"iterations must be an int >= 1; got {iterations!r}")
    program = OpenLoop(bank)
    settings = dict(
        final_speed=final_speed,
        bank_limits=bank_limits,
        cycle=cycle,
        substeps=substeps,
        max_time=max_time,
    )
    if target is None:
        # the first guess flies without reversals: an endless deadband, the same program
        # as the flights below (one compile)
        endless = None
        if lateral is not None:
            endless = eqx.tree_at(
                lambda lat: (lat.intercept, lat.slope),
                lateral,
                (jnp.asarray(1e300), jnp.asarray(0.0)),
            )
        free = fly_guided(
            planet,
            vehicle,
            entry,
            program,
            target=_on_track(entry, 0.0),
            lateral=endless,
            **settings,
        )
        _check_reached(free)
        angle = _along_track(entry, free.final_longitude, free.final_latitude)
        for _ in range(iterations if lateral is not None else 0):
            flight = fly_guided(
                planet,
                vehicle,
                entry,
                program,
                target=_on_track(entry, angle),
                lateral=lateral,
                **settings,
            )
            _check_reached(flight)
            angle = angle - flight.range_error / planet.radius
        target = _on_track(entry, angle)
    target = (jnp.asarray(target[0], dtype=float), jnp.asarray(target[1], dtype=float))
    flight = fly_guided(planet, vehicle, entry, program, target=target, lateral=lateral, **settings)
    _check_reached(flight)
    if int(flight.status) != Status.REACHED:
        raise ValueError(
            f"the reference flight did not reach final_speed: {Status(int(flight.status)).message}"
        )
    # the tables hold every cycle of the reference, so a flight on it reads back its
    # own values; the sensitivities are taken at ``nodes`` of them and interpolated
    active = np.flatnonzero(np.asarray(flight.active))
    order = active[np.argsort(np.asarray(flight.energy)[active])]
    at = lambda name, index=order: jnp.asarray(getattr(flight, name))[index]  # noqa: E731
    energy, drag = at("energy"), at("drag")
    index = np.unique(np.linspace(0, active[-1], nodes).round().astype(int))
    node = SimpleNamespace(**{k: at(k, index) for k in _HISTORY})
    f1, f2, f3 = _sensitivities(planet, vehicle, program, node, settings)
    # dR/d(log D) = F1 D is smooth where D grows exponentially; F2 and F3 are smooth
    spread = lambda table: jnp.interp(energy, node.energy[::-1], table[::-1])  # noqa: E731
    guidance = ReferenceTracking(
        energy=energy,
        u_ref=jnp.cos(at("bank_command")),
        drag_ref=drag,
        altitude_rate_ref=at("speed") * jnp.sin(at("flight_path_angle")),
        range_ref=at("range_to_go"),
        f1=spread(f1 * node.drag) / drag,
        f2=spread(f2),
        f3=spread(f3),
        gain=gain,
        cutoff_speed=2.5 * jnp.asarray(final_speed) if cutoff_speed is None else cutoff_speed,
    )
    return TrackingReference(
        guidance=guidance,
        open_loop=program,
        target=target,
        flight=flight,
        final_speed=jnp.asarray(final_speed, dtype=float),
        lateral=lateral,
        bank_limits=bank_limits,
        cycle=float(cycle),
        substeps=substeps,
        max_time=float(max_time),
    )


_HISTORY = (
    "altitude",
    "speed",
    "flight_path_angle",
    "longitude",
    "latitude",
    "heading",
    "drag",
    "energy",
)


def _sensitivities(planet, vehicle, program, node, settings):
    """``(F1, F2, F3)`` at each node: derivatives of the range flown from the node to
    the end, by forward-mode differentiation of the flight from the node."""
    mu = planet.mu

    def flown(x, alt, speed, gamma, lon, lat, psi):
        a, b, c = x
        radius = planet.radius + alt
        # the speed that keeps the energy (the table's index) with the altitude moved
        speed = jnp.sqrt(speed**2 + 2.0 * mu * (1.0 / (radius + a) - 1.0 / radius))
        entry = EntryState3D(alt + a, speed, gamma + b, lon, lat, psi)
        shifted = eqx.tree_at(lambda p: p.offset, program, program.offset + c)
        flight = fly_guided(planet, vehicle, entry, shifted, target=(lon, lat), **settings)
        hdot = flight.speed[0] * jnp.sin(flight.flight_path_angle[0])
        return jnp.stack([flight.miss_distance, flight.drag[0], hdot])

    def one(*state):
        jac = jax.jacfwd(flown)(jnp.zeros(3), *state)
        measured = jac[1:, :2]  # d(drag, hdot) / d(altitude, gamma)
        f12 = jnp.linalg.solve(measured.T, jac[0, :2])
        return f12[0], f12[1], jac[0, 2]

    return jax.jit(jax.vmap(one))(
        node.altitude,
        node.speed,
        node.flight_path_angle,
        node.longitude,
        node.latitude,
        node.heading,
    )
