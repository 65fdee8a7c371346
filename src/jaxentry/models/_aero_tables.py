"""Aerodynamic tables against the Mach number and the angle of attack.

:class:`MachTable` (C_L, C_D against Mach) and :class:`MachAlphaTable` (on a (Mach, alpha)
grid, flown on an angle-of-attack schedule or a trim line), interpolated by the C1
Catmull-Rom Hermite of ``_interpolation.py`` (the tensor product of two in 2-D). Both read
``condition.mach``, so they declare ``needs_temperature``: the solvers refuse them before
compiling over an atmosphere without temperature.
"""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float, check_increasing, concrete_array
from ..core._validity import check, finite_leaves
from ._aero import AbstractAero, FlightCondition
from ._interpolation import hermite
from ._programs import AbstractSchedule

__all__ = ["MachTable", "MachAlphaTable"]


def _grid(name: str, x) -> Array:
    """A table axis: a 1-D array of >= 2 strictly increasing, finite values."""
    x = as_float(x)
    if x.ndim != 1 or x.shape[0] < 2:
        raise ValueError(f"{name} must be a 1-D array of at least 2 points; got shape {x.shape}")
    xc = concrete_array(x)
    if xc is not None:
        if not np.isfinite(xc).all():
            raise ValueError(f"{name} must be finite; got {xc.tolist()}")
    check_increasing(name, x)
    return x


def _table(name: str, values, shape: tuple[int, ...], axes: str) -> Array:
    """Table values of the given shape (``axes`` names the dimensions for the message)."""
    v = as_float(values)
    if v.shape != shape:
        raise ValueError(f"{name} must have shape {axes} = {shape}; got {v.shape}")
    return v


class MachTable(AbstractAero):
    """Coefficients tabulated against the Mach number, interpolated by the same C1 cubic
    Hermite (Catmull-Rom) spline as :class:`Tabulated`; end values held outside.

    The Mach number is ``condition.mach`` (planet-relative speed over the local speed of
    sound), so the planet's atmosphere must have a temperature (e.g.
    ``jaxentry.planets.EARTH_US76``, or ``Exponential(..., temperature=...)``); the
    solvers raise ``ValueError`` before compiling otherwise. On an isothermal atmosphere
    (constant speed of sound a) it is exactly :class:`Tabulated` at speeds ``mach * a``.

    Arguments:
        mach: strictly increasing Mach numbers [-], at least 2.
        lift: C_L at those Mach numbers.
        drag: C_D at those Mach numbers.

    Every table is a leaf: ``jax.grad`` reaches ``lift`` and ``drag`` (and ``mach``).
    ``validity()``: every value finite.
    """

    needs_temperature: ClassVar[bool] = True

    mach: Float[Array, " n"]
    lift: Float[Array, " n"]
    drag: Float[Array, " n"]

    def __init__(
        self,
        mach: Float[ArrayLike, " n"],
        lift: Float[ArrayLike, " n"],
        drag: Float[ArrayLike, " n"],
    ):
        self.mach = _grid("mach", mach)
        n = self.mach.shape
        self.lift = _table("lift", lift, n, "(n_mach,)")
        self.drag = _table("drag", drag, n, "(n_mach,)")
        check(self.validity())

    def validity(self) -> list:
        return [(Rule(k), getattr(self, k)) for k in ("mach", "lift", "drag")]

    def program_parameters(self):
        return self.lift

    def __call__(self, condition):
        m = jnp.clip(condition.mach, self.mach[0], self.mach[-1])
        cl, cd = hermite(self.mach, jnp.stack([self.lift, self.drag]), m)
        return cl, cd

    def reference_drag(self):
        return jnp.mean(self.drag)


class MachAlphaTable(AbstractAero):
    """C_L and C_D tabulated on a (Mach, angle of attack) grid, flown on an angle-of-attack
    schedule or on a trim line.

    Interpolation is the tensor product of two C1 cubic Hermite (Catmull-Rom) splines,
    the one of :class:`jaxentry.aero.Tabulated` and :class:`jaxentry.aero.MachTable`:
    each row of the table (fixed Mach) is interpolated in alpha, then the column that
    gives is interpolated in Mach. So it is C1 in (Mach, alpha) jointly inside the grid,
    reproduces the table at the nodes, is exact for a bilinear function
    ``a + b M + c alpha + d M alpha`` everywhere and for a biquadratic one (powers of M
    and alpha up to 2 each) in the cells that touch no edge of the grid, and holds the
    end values outside it (each variable is clipped to its axis, so the slope drops to
    zero there). A value depends on the 4 x 4 nodes around the point, linearly.

    The angle of attack is ``alpha_schedule(condition)``, any schedule of
    this module (``ConstantSchedule(np.deg2rad(40))``, or
    ``PiecewiseLinear(mach_knots, alphas, variable="mach")``); or, with
    ``alpha_schedule=None``, the trim angle ``trim_alpha`` tabulated on the same Mach
    grid (interpolated by the same 1-D spline).

    The Mach number is ``condition.mach``: the planet's atmosphere must have a
    temperature (e.g. ``jaxentry.planets.EARTH_US76``); the solvers raise ``ValueError``
    before compiling otherwise.

    Arguments:
        mach: strictly increasing Mach numbers [-], at least 2 (n_mach).
        alpha: strictly increasing angles of attack [rad], at least 2 (n_alpha).
        lift: C_L, shape (n_mach, n_alpha): ``lift[i, j]`` at ``mach[i]``, ``alpha[j]``.
        drag: C_D, same shape.
        alpha_schedule: the angle of attack [rad], a
            :class:`AbstractSchedule`; ``None`` to fly ``trim_alpha``.
        trim_alpha: the trim angle of attack [rad] at each of ``mach``, shape (n_mach,);
            only with ``alpha_schedule=None``.

    ``program_parameters()`` is the schedule's (its knot values, say), or ``trim_alpha``,
    so that :func:`jaxentry.fit_lift_program` and :func:`jaxentry.optimise_program` shape
    the angle-of-attack program. ``validity()``: every table value finite. Every float is
    a leaf, so ``jax.grad`` reaches ``lift``, ``drag`` and the schedule.
    """

    needs_temperature: ClassVar[bool] = True

    mach: Float[Array, " n"]
    alpha: Float[Array, " m"]
    lift: Float[Array, "n m"]
    drag: Float[Array, "n m"]
    alpha_schedule: AbstractSchedule | None
    trim_alpha: Float[Array, " n"] | None

    def __init__(
        self,
        mach: Float[ArrayLike, " n"],
        alpha: Float[ArrayLike, " m"],
        lift: Float[ArrayLike, "n m"],
        drag: Float[ArrayLike, "n m"],
        alpha_schedule: AbstractSchedule | None = None,
        *,
        trim_alpha: Float[ArrayLike, " n"] | None = None,
    ):
        self.mach = _grid("mach", mach)
        self.alpha = _grid("alpha", alpha)
        shape = (self.mach.shape[0], self.alpha.shape[0])
        self.lift = _table("lift", lift, shape, "(n_mach, n_alpha)")
        self.drag = _table("drag", drag, shape, "(n_mach, n_alpha)")
        if (alpha_schedule is None) == (trim_alpha is None):
            raise ValueError(
                "give exactly one of alpha_schedule (a schedule of the angle of attack "
                "[rad]) and trim_alpha (the trim angle at each Mach number [rad])"
            )
        if alpha_schedule is not None and not isinstance(alpha_schedule, AbstractSchedule):
            raise ValueError(
                "alpha_schedule must be a jaxentry.programs schedule (e.g. "
                f"ConstantSchedule(np.deg2rad(40.0))); got {type(alpha_schedule).__name__}"
            )
        self.alpha_schedule = alpha_schedule
        self.trim_alpha = (
            None if trim_alpha is None else _table("trim_alpha", trim_alpha, shape[:1], "(n_mach,)")
        )
        check(self.validity())

    def validity(self) -> list:
        items = [(Rule(k), getattr(self, k)) for k in ("mach", "alpha", "lift", "drag")]
        if self.trim_alpha is not None:
            items.append((Rule("trim_alpha"), self.trim_alpha))
        else:
            items += finite_leaves("alpha_schedule", self.alpha_schedule)
        return items

    def program_parameters(self):
        if self.alpha_schedule is None:
            return self.trim_alpha
        return self.alpha_schedule.program_parameters()

    def angle_of_attack(self, condition: FlightCondition) -> Float[Array, ""]:
        """The angle of attack [rad] flown at ``condition`` (before clipping to the grid)."""
        if self.alpha_schedule is not None:
            return self.alpha_schedule(condition)
        m = jnp.clip(condition.mach, self.mach[0], self.mach[-1])
        return hermite(self.mach, self.trim_alpha, m)

    def __call__(self, condition):
        a = jnp.clip(self.angle_of_attack(condition), self.alpha[0], self.alpha[-1])
        m = jnp.clip(condition.mach, self.mach[0], self.mach[-1])
        rows = hermite(self.alpha, jnp.stack([self.lift, self.drag]), a)  # (2, n_mach)
        cl, cd = hermite(self.mach, rows, m)
        return cl, cd

    def reference_drag(self):
        return jnp.mean(self.drag)
