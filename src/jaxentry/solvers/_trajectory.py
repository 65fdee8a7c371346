"""The solution type shared by the exact and series solvers."""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from ..core._display import result_repr, table_columns, to_pandas
from ..core._status import Status, status_message

__all__ = ["AbstractTrajectory", "Trajectory", "SeriesDiagnostics"]


class SeriesDiagnostics(eqx.Module):
    """Validity diagnostics of a series solution, per output point.

    Attributes:
        speed_truncation: size of the last series term in speed [length/time], an estimate
            of the truncation error.
        angle_truncation: size of the last term in the flight-path angle [rad].
        eps_rho: eps * rho (dimensionless); the expansion assumes it small.
        sin_theta: sine of the series' flight-path angle below the horizontal; the series
            fails as it approaches 0 (a skip).
        valid: eps_rho below its limit, sin_theta above its limit, |cos(theta)| < 1.
    """

    speed_truncation: Float[Array, "*batch n"]
    angle_truncation: Float[Array, "*batch n"]
    eps_rho: Float[Array, "*batch n"]
    sin_theta: Float[Array, "*batch n"]
    valid: Bool[Array, "*batch n"]


class AbstractTrajectory(eqx.Module):
    """What every trajectory type shares (:class:`Trajectory`,
    :class:`~jaxentry.Trajectory3D`): degrees, status names, the printed form and the
    tables. A subclass has the fields ``altitude``, ``flight_path_angle``, ``reached``
    and ``status`` (and ``final_*``), and names its per-point fields."""

    @abc.abstractmethod
    def _point_fields(self) -> tuple[str, ...]:
        """The per-point fields, in table order."""

    @property
    def flight_path_angle_deg(self) -> Float[Array, "*batch n"]:
        """Flight-path angle in degrees, negative below the horizontal."""
        return jnp.rad2deg(self.flight_path_angle)

    @property
    def ok(self) -> Bool[Array, "*batch"]:
        """True where the status is REACHED."""
        return self.status == Status.REACHED

    def status_message(self) -> str | list:
        """Readable message(s) for ``status``."""
        return status_message(self.status)

    def summary(self) -> str:
        """A short human-readable summary (counts per status for a batch)."""
        st = np.asarray(self.status).ravel()
        parts = [f"{Status(int(code)).name}: {int((st == code).sum())}" for code in np.unique(st)]
        return f"{type(self).__name__}({st.size} trajectories; " + ", ".join(parts) + ")"

    def __repr__(self) -> str:
        """Values for a small batch (statuses by name), a summary for a large one."""
        return result_repr(self, vocabularies={"status": Status}, batch_field="status")

    def to_pandas(self):
        """A long ``pandas.DataFrame``: one row per output point of each trajectory.

        Columns ``trajectory`` (flat index into the batch), ``point`` (output index),
        the per-point state fields, ``flight_path_angle_deg``, ``reached``, and the
        trajectory's ``status`` / ``status_name``. Needs the ``tables`` extra.
        """
        n = np.shape(self.altitude)[-1]
        size = int(np.prod(np.shape(self.status), dtype=int))
        cols = {
            "trajectory": np.repeat(np.arange(size), n),
            "point": np.tile(np.arange(n), size),
        }
        for key in self._point_fields():
            cols[key] = np.asarray(getattr(self, key)).reshape(-1)
        cols["flight_path_angle_deg"] = np.rad2deg(cols["flight_path_angle"])
        cols["reached"] = np.asarray(self.reached).reshape(-1)
        per = table_columns(self, vocabularies={"status": Status}, batch_field="status")
        for key in ("status", "status_name"):
            cols[key] = np.repeat(per[key], n)
        return to_pandas(cols)

    def final_states(self):
        """A ``pandas.DataFrame`` of the end states, one row per trajectory (``tables``)."""
        cols = table_columns(self, vocabularies={"status": Status}, batch_field="status")
        return to_pandas(cols)


class Trajectory(AbstractTrajectory):
    """States at the requested outputs, in the user's units.

    Attributes:
        altitude: [length], shape (*batch, n).
        speed: [length/time].
        flight_path_angle: [rad], negative below the horizontal.
        time: since entry [time].
        downrange: surface arc length from the entry point [length].
        heat_integral: integral of sqrt(rho) v^3 dt from entry, in the user's units; the
            Sutton-Graves heat load is ``k / sqrt(nose_radius)`` times it. For a vehicle
            with a ``heating`` model (:mod:`jaxentry.heating`), ``solve_exact`` gives
            that model's heat load [energy/area] instead (the series always gives the
            sqrt(rho) v^3 integral).
        reached: whether each output point was reached. Points not reached are NaN, and
            ``status`` says why.
        status: :class:`~jaxentry.Status` code per trajectory, shape (*batch,).
        final_*: the state where the solve ended (the last output, or the terminating
            event: skip-out, floor, minimum speed).
        diagnostics: :class:`SeriesDiagnostics` for series solutions, else ``None``.
    """

    altitude: Float[Array, "*batch n"]
    speed: Float[Array, "*batch n"]
    flight_path_angle: Float[Array, "*batch n"]
    time: Float[Array, "*batch n"]
    downrange: Float[Array, "*batch n"]
    heat_integral: Float[Array, "*batch n"]
    reached: Bool[Array, "*batch n"]
    status: Int[Array, "*batch"]
    final_altitude: Float[Array, "*batch"]
    final_speed: Float[Array, "*batch"]
    final_flight_path_angle: Float[Array, "*batch"]
    final_time: Float[Array, "*batch"]
    final_downrange: Float[Array, "*batch"]
    diagnostics: SeriesDiagnostics | None = None

    def _point_fields(self) -> tuple[str, ...]:
        return ("altitude", "speed", "flight_path_angle", "time", "downrange", "heat_integral")

    @property
    def theta_deg(self) -> Float[Array, "*batch n"]:
        """The paper's theta in degrees (below the horizontal, = -flight_path_angle)."""
        return -jnp.rad2deg(self.flight_path_angle)
