"""What the exact solver needs to know about a state vector: the planar or the 3-DOF one.

A state model gives the initial state, the vector field, the benign stand-in for an
invalid input, and the assembly of the result in the user's units. ``solve_exact``'s
altitude, time and dense outputs, its events and statuses are written once
(``_exact.py``) on top of either. Both keep the altitude in ``y[0]`` and the speed in
``y[1]``, which the shared events (floor, exit, minimum speed) read.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..core._validate import concrete_array
from ..core._validity import check_temperature
from ..equations._dynamics import three_dof_vector_field, time_vector_field
from ..equations._problem import EntryProblem
from ..models._programs import AbstractSchedule, ConstantSchedule
from ..models._state_3d import EntryState3D, local_basis
from ._options import SolverOptions
from ._trajectory import Trajectory
from ._trajectory_3d import Trajectory3D

__all__ = ["AbstractStateModel", "Planar", "ThreeDOF", "state_model"]

#: The 3-DOF flight ends at |gamma| = 89.5 deg (``Status.VERTICAL``).
_COS_VERTICAL = float(np.cos(np.deg2rad(89.5)))


class AbstractStateModel(eqx.Module):
    """The state vector a time-domain solve integrates."""

    #: whether this is the planar model (its vector field needs no model object on the
    #: fast kernel, and it has no bank program to check)
    fast_kernel: eqx.AbstractClassVar[bool]
    #: the index of the heating integral in the state
    heat_index: eqx.AbstractClassVar[int]

    @abc.abstractmethod
    def initial_state(self, problem: EntryProblem):
        """The dimensionless state at entry."""

    @abc.abstractmethod
    def vector_field(self, t, y, problem: EntryProblem, equations: str):
        """d/dt of the state, dimensionless."""

    @abc.abstractmethod
    def trajectory(self, problem: EntryProblem, y, t, reached, status, y_end, t_end):
        """The result in the user's units from dimensionless outputs ``y`` at ``t``."""

    def vertical_margin(self, y):
        """The event condition of vertical flight (ends ``Status.VERTICAL`` crossing 0
        downwards); none by default: a constant 1."""
        return jnp.ones_like(y[0])

    @abc.abstractmethod
    def end_lateral(self, problem: EntryProblem, y_end) -> dict:
        """The flight's end for ``Metrics``: ``downrange`` [length] and the lateral
        fields (none for the planar model)."""

    @abc.abstractmethod
    def inertial_speed_angle(self, problem: EntryProblem, y):
        """Dimensionless inertial speed and flight-path angle of state ``y`` (the exit
        orbit's)."""

    def sanitise(self, problem: EntryProblem, ok) -> EntryProblem:
        """Replace an invalid entry by a benign one (it is never integrated)."""
        e = problem.entry
        safe = (
            jnp.where(ok, e.altitude, 1.0),
            jnp.where(ok, e.speed, 1.0),
            jnp.where(ok, e.flight_path_angle, -0.1),
        )
        problem = eqx.tree_at(
            lambda p: (p.entry.altitude, p.entry.speed, p.entry.flight_path_angle), problem, safe
        )
        am = jnp.where(ok, problem.vehicle.area_over_mass, 1.0)
        return eqx.tree_at(lambda p: p.vehicle.area_over_mass, problem, am)


def _heat_scale(problem: EntryProblem):
    return problem.heat_integrand_unit * problem.time_scale


class Planar(AbstractStateModel):
    """The paper's planar state (r, v, gamma, phi, w) over a non-rotating sphere."""

    fast_kernel: ClassVar[bool] = True
    heat_index: ClassVar[int] = 4

    def end_lateral(self, problem, y_end):
        return {"downrange": y_end[3] * problem.length_scale}

    def inertial_speed_angle(self, problem, y):
        return y[1], y[2]

    def initial_state(self, problem):
        z = jnp.zeros_like(problem.r_entry)
        return jnp.stack([problem.r_entry, problem.v_entry, problem.entry.flight_path_angle, z, z])

    def vector_field(self, t, y, problem, equations):
        return time_vector_field(t, y, problem, equations)

    def trajectory(self, problem, y, t, reached, status, y_end, t_end) -> Trajectory:
        R, T, vc = problem.length_scale, problem.time_scale, problem.speed_scale
        return Trajectory(
            altitude=y[..., 0] * R,
            speed=y[..., 1] * vc,
            flight_path_angle=y[..., 2],
            time=t * T,
            downrange=y[..., 3] * R,
            heat_integral=y[..., 4] * _heat_scale(problem),
            reached=reached,
            status=jnp.asarray(status, dtype=jnp.int32),
            final_altitude=y_end[0] * R,
            final_speed=y_end[1] * vc,
            final_flight_path_angle=y_end[2],
            final_time=t_end * T,
            final_downrange=y_end[3] * R,
        )


class ThreeDOF(AbstractStateModel):
    """The 3-DOF state (r, v, gamma, lon, lat, psi, w) over a rotating, oblate planet,
    steered by the bank-angle schedule ``bank`` [rad]."""

    bank: AbstractSchedule
    fast_kernel: ClassVar[bool] = False
    heat_index: ClassVar[int] = 6

    def vertical_margin(self, y):
        """cos(gamma) - cos(89.5 deg): the heading equation divides by cos(gamma), so the
        flight ends (``Status.VERTICAL``, a normal end) before it becomes vertical."""
        return jnp.cos(y[2]) - _COS_VERTICAL

    def end_lateral(self, problem, y_end):
        along, cross = self._ranges(problem, y_end[3], y_end[4])
        R = problem.length_scale
        return {
            "downrange": along * R,
            "crossrange": cross * R,
            "final_longitude": y_end[3],
            "final_latitude": y_end[4],
            "final_heading": y_end[5],
        }

    def inertial_speed_angle(self, problem, y):
        r, v, gamma, _, lat, psi = y[0], y[1], y[2], y[3], y[4], y[5]
        up = v * jnp.sin(gamma)
        east = v * jnp.cos(gamma) * jnp.sin(psi) + problem.rotation_rate * (1 + r) * jnp.cos(lat)
        north = v * jnp.cos(gamma) * jnp.cos(psi)
        horizontal = jnp.hypot(east, north)
        return jnp.hypot(up, horizontal), jnp.arctan2(up, horizontal)

    def initial_state(self, problem):
        e = problem.entry
        z = jnp.zeros_like(problem.r_entry)
        return jnp.stack(
            [
                problem.r_entry,
                problem.v_entry,
                e.flight_path_angle,
                e.longitude + z,
                e.latitude + z,
                e.heading + z,
                z,
            ]
        )

    def vector_field(self, t, y, problem, equations):
        return three_dof_vector_field(t, y, problem, self.bank)

    def _ranges(self, problem, lon, lat):
        """Along- and cross-track angles [rad] of (lon, lat) from the entry great circle."""
        e = problem.entry
        up0, east0, north0 = local_basis(e.longitude, e.latitude)
        d0 = jnp.sin(e.heading) * east0 + jnp.cos(e.heading) * north0
        right = jnp.cross(d0, up0)  # unit normal of the entry great circle, to the right
        p, _, _ = local_basis(lon, lat)
        along = jnp.arctan2(p @ d0, p @ up0)
        cross = jnp.arcsin(jnp.clip(p @ right, -1.0, 1.0))
        return along, cross

    def trajectory(self, problem, y, t, reached, status, y_end, t_end) -> Trajectory3D:
        R, T, vc = problem.length_scale, problem.time_scale, problem.speed_scale
        along, cross = self._ranges(problem, y[..., 3], y[..., 4])
        along_end, cross_end = self._ranges(problem, y_end[3], y_end[4])
        alt = y[..., 0] * R
        speed = y[..., 1] * vc
        atmosphere = problem.planet.atmosphere
        safe_alt = jnp.where(reached, alt, 0.0)
        q = 0.5 * atmosphere.density(safe_alt) * speed**2
        mach = None
        if atmosphere.has_temperature:  # static: the model's structure
            mach = jnp.where(reached, atmosphere.mach(safe_alt, speed), jnp.nan)
        return Trajectory3D(
            altitude=alt,
            speed=speed,
            flight_path_angle=y[..., 2],
            time=t * T,
            downrange=along * R,
            heat_integral=y[..., 6] * _heat_scale(problem),
            longitude=y[..., 3],
            latitude=y[..., 4],
            heading=y[..., 5],
            crossrange=cross * R,
            dynamic_pressure=jnp.where(reached, q, jnp.nan),
            reached=reached,
            status=jnp.asarray(status, dtype=jnp.int32),
            final_altitude=y_end[0] * R,
            final_speed=y_end[1] * vc,
            final_flight_path_angle=y_end[2],
            final_time=t_end * T,
            final_downrange=along_end * R,
            final_longitude=y_end[3],
            final_latitude=y_end[4],
            final_heading=y_end[5],
            final_crossrange=cross_end * R,
            mach=mach,
        )


def state_model(
    entry, bank, opts: SolverOptions, atmosphere=None, *, fast_3dof: bool = False
) -> AbstractStateModel:
    """The state model of ``entry``: planar for an ``EntryState``, 3-DOF (with ``bank``)
    for an ``EntryState3D``; checks the options each allows, and (given the planet's
    ``atmosphere``) that a bank program in Mach has an atmosphere with temperature.
    ``fast_3dof`` is accepted for the callers of earlier releases and not read: both the
    exact solve and the metrics flight run the 3-DOF model on the fast kernel."""
    if not isinstance(entry, EntryState3D):
        if bank is not None:
            raise ValueError(
                "bank applies to the 3-DOF model (entry=EntryState3D(...)); the planar "
                "model steers with its aero model (e.g. programs.BankModulated)"
            )
        return Planar()
    if opts.equations != "full":
        raise ValueError(
            f"equations={opts.equations!r} is a planar simplification; the 3-DOF model "
            "(EntryState3D) has only the full equations"
        )
    bank = 0.0 if bank is None else bank
    if not isinstance(bank, AbstractSchedule):
        value = concrete_array(bank)
        if value is not None and (value.ndim != 0 or not np.isfinite(value)):
            raise ValueError(f"bank must be a finite number [rad] or a schedule; got {bank!r}")
        bank = ConstantSchedule(bank)
    if atmosphere is not None:
        check_temperature(atmosphere, ("bank", bank))
    return ThreeDOF(bank)
