"""Path constraints at sample times: ``quantity(t_i) <= limit`` at every node ``t_i``.

A limit on a flight's *peak* (:func:`jaxentry.max_heat_rate`) is one smooth
constraint while one peak is the maximum. When the optimum rides the limit along an arc
(Betts' heat-limited Shuttle entry holds the heat rate at 70 BTU/ft^2/s for minutes), many
local maxima tie and the peak is no longer differentiable: an optimiser on it stalls. A
:class:`PathConstraint` imposes the limit at fixed sample times instead, one smooth
constraint per node, as a collocation method imposes its path constraints at its nodes.
The states at the nodes come from :func:`jaxentry.solve_exact` (``times=``), and the
quantity is evaluated there with the vehicle's own models.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from ..equations._formulas import load_factor
from ..equations._problem import EntryProblem

__all__ = ["PathConstraint", "PATH_QUANTITIES", "path_quantity", "heat_rate_path"]

#: the quantities a path constraint can limit, and their units
PATH_QUANTITIES = {
    "heat_rate": "power/area (the vehicle's heating model, or Sutton-Graves)",
    "load_factor": "Earth g (aerodynamic acceleration over standard gravity)",
    "dynamic_pressure": "pressure (0.5 rho V^2, planet-relative speed)",
}


@dataclasses.dataclass(frozen=True)
class PathConstraint:
    """``quantity <= limit`` (``upper=True``, else ``>=``) at each of ``times``.

    Attributes:
        name: a label for the result table.
        quantity: one of :data:`PATH_QUANTITIES` (``"heat_rate"`` [power/area],
            ``"load_factor"`` [g], ``"dynamic_pressure"`` [pressure]).
        limit: the bound, in the quantity's units.
        times: the nodes [time since entry], strictly increasing, >= 0. A node after
            the flight ended counts as satisfied.
        upper: an upper (True) or lower bound.
        scale: normalises the violation (default ``|limit|``).
    """

    name: str
    quantity: str
    limit: float
    times: tuple[float, ...]
    upper: bool = True
    scale: float | None = None

    def __post_init__(self):
        if self.quantity not in PATH_QUANTITIES:
            raise ValueError(
                f"quantity must be one of {tuple(PATH_QUANTITIES)}; got {self.quantity!r}"
            )
        if not np.isfinite(self.limit):
            raise ValueError(f"limit of {self.name} must be finite; got {self.limit}")
        t = np.asarray(self.times, dtype=float)
        if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or t[0] < 0:
            raise ValueError(f"times of {self.name} must be finite and >= 0; got {self.times}")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"times of {self.name} must be strictly increasing")
        object.__setattr__(self, "times", tuple(float(x) for x in t))
        if self.scale is not None and not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale of {self.name} must be > 0; got {self.scale}")

    def _scale(self) -> float:
        if self.scale is not None:
            return float(self.scale)
        return abs(float(self.limit)) if self.limit != 0 else 1.0

    def g(self, value, reached):
        """Normalised constraint values at the nodes (<= 0 where it holds; -1 at a node
        the flight did not reach)."""
        d = (value - self.limit) if self.upper else (self.limit - value)
        return jnp.where(reached, d / self._scale(), -1.0)


def heat_rate_path(limit: float, times: Sequence[float]) -> PathConstraint:
    """heat rate <= ``limit`` [power/area] at every one of ``times`` [time]."""
    return PathConstraint("heat_rate <= limit (path)", "heat_rate", float(limit), tuple(times))


def path_quantity(problem: EntryProblem, trajectory, quantity: str):
    """``quantity`` (see :data:`PATH_QUANTITIES`, user's units) at the trajectory's points.

    Points that were not reached give finite placeholder values (the entry state's),
    so that their gradients stay finite; mask them with ``trajectory.reached``.
    """
    reached = trajectory.reached
    entry = problem.entry

    def point(altitude, speed, gamma, time):
        r = altitude / problem.planet.radius
        v = speed / problem.speed_scale
        density = problem.planet.atmosphere.density(altitude)
        rho = density / problem.density_scale
        t = time / problem.time_scale
        if quantity == "heat_rate":
            return problem.heat_rate_scale * problem.heating_integrand(v, rho, r, t, gamma)
        if quantity == "dynamic_pressure":
            return 0.5 * density * speed**2
        cl, cd = problem.coefficients(v, rho, r, t, gamma)
        return load_factor(problem.planet, problem.vehicle, density, speed, cl, cd)

    # the unreached points (NaN states) are replaced by the entry state before the
    # models see them: a NaN inside would poison the gradient even when masked after
    def safe(x, fallback):
        return jnp.where(reached, x, fallback)

    alt = safe(trajectory.altitude, entry.altitude)
    spd = safe(trajectory.speed, entry.speed)
    fpa = safe(trajectory.flight_path_angle, entry.flight_path_angle)
    tim = safe(trajectory.time, 0.0)
    return jax.vmap(point)(alt, spd, fpa, tim)
