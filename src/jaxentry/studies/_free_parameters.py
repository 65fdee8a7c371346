"""Which leaves of a vehicle's aerodynamics and of a bank program a fit or an optimisation moves.

One static module shared by :func:`~jaxentry.fit_lift_program` and
:func:`~jaxentry.optimise_program`: equal selections compare equal, so they share a compilation.
"""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx
import jax

from ..models._programs import AbstractSchedule
from ..models._vehicle import Vehicle


class FreeParameters(eqx.Module):
    """The leaves moved: ``aero(vehicle.aero)`` and, for the 3-DOF model,
    ``bank(bank_program)``. The values are ``(aero leaves, bank leaves)`` where ``pair``, the
    aero leaves alone otherwise (``fit_core``'s ``where``/``unravel``)."""

    aero: Callable = eqx.field(static=True)
    bank: Callable | None = eqx.field(static=True, default=None)
    pair: bool = eqx.field(static=True, default=False)

    def rebuilt(
        self, vehicle: Vehicle, bank: AbstractSchedule | None, values
    ) -> tuple[Vehicle, AbstractSchedule | None]:
        """``vehicle`` and ``bank`` with the moved leaves set to ``values``."""
        aero_x, bank_x = values if self.pair else (values, ())
        if jax.tree_util.tree_leaves(aero_x):
            vehicle = eqx.tree_at(lambda v: self.aero(v.aero), vehicle, aero_x)
        if self.bank is not None and jax.tree_util.tree_leaves(bank_x):
            bank = eqx.tree_at(self.bank, bank, bank_x)
        return vehicle, bank
