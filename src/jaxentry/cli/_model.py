"""``--model planar|3dof`` of ``jaxentry sweep`` and ``jaxentry corridor``: the flags of the
3-DOF model (rotation, J2, the entry point and heading, the bank angle), checked by name."""

from __future__ import annotations

import argparse
import dataclasses

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from . import _checks as check

# the 3-DOF flags and their defaults (None on the parser: "not given", so that the planar
# model can refuse them by name)
_DEFAULTS_3DOF = {"latitude": 0.0, "longitude": 0.0, "heading": 90.0, "bank": 0.0}


def add_model_flags(p: argparse.ArgumentParser, *, bank: bool = True) -> None:
    """``--model``, ``--rotation/--no-rotation``, ``--j2/--no-j2``, ``--latitude``,
    ``--longitude``, ``--heading`` and (``bank=True``) ``--bank``."""
    p.add_argument("--model", choices=("planar", "3dof"), default="planar",
                   help="planar: the paper's model (spherical, non-rotating planet); 3dof: "
                   "point-mass flight over the rotating, oblate planet")  # fmt: skip
    p.add_argument("--rotation", action=argparse.BooleanOptionalAction, default=None,
                   help="3dof: the planet rotates at its preset's rate (default: on)")  # fmt: skip
    p.add_argument("--j2", action=argparse.BooleanOptionalAction, default=None,
                   help="3dof: J2 gravity of the planet's preset (default: on)")  # fmt: skip
    p.add_argument("--latitude", type=float, default=None,
                   help="3dof: entry latitude [deg], in (-90, 90) (default 0)")  # fmt: skip
    p.add_argument("--longitude", type=float, default=None,
                   help="3dof: entry longitude [deg] (default 0)")  # fmt: skip
    p.add_argument("--heading", type=float, default=None,
                   help="3dof: entry heading [deg], clockwise from north (default 90: "
                   "east)")  # fmt: skip
    if bank:
        p.add_argument("--bank", type=float, default=None,
                       help="3dof: constant bank angle [deg], 0 lift up, 180 lift down, "
                       "> 0 turns right (default 0)")  # fmt: skip


@dataclasses.dataclass(frozen=True)
class ModelSetup:
    """What the chosen model needs: the planet (rotation, J2 as asked) and, for 3dof, the
    entry point and heading [deg] and the bank angle [rad] (None for planar)."""

    planet: object
    three_dof: bool
    latitude: float = 0.0
    longitude: float = 0.0
    heading: float = 90.0
    bank: float | None = None

    def entry(self, altitude, speed, angle_deg):
        """The entry states (planar or 3-DOF) at ``altitude``, speeds and angles [deg]."""
        if not self.three_dof:
            return EntryState.from_degrees(altitude, speed, angle_deg)
        shape = np.shape(speed)
        return EntryState3D.from_degrees(
            altitude, speed, angle_deg, np.full(shape, self.longitude),
            np.full(shape, self.latitude), np.full(shape, self.heading),
        )  # fmt: skip

    def describe(self) -> str:
        """One line for the output: the model and its settings."""
        if not self.three_dof:
            return "model planar"
        pl = self.planet
        return (
            f"model 3dof: rotation {float(pl.rotation_rate):.6g} rad/s, J2 {float(pl.j2):.6g}, "
            f"entry latitude {self.latitude:g} deg, longitude {self.longitude:g} deg, "
            f"heading {self.heading:g} deg"
            + ("" if self.bank is None else f", bank {np.rad2deg(self.bank):g} deg")
        )


def model_setup(args: argparse.Namespace, planet) -> ModelSetup:
    """Check the model flags by name and build the :class:`ModelSetup`.

    Raises:
        ValueError: a 3dof flag given with ``--model planar``, or a value out of range.
    """
    given = [k for k in ("rotation", "j2", *_DEFAULTS_3DOF) if getattr(args, k, None) is not None]
    if args.model == "planar":
        if given:
            flag = "--" + given[0].replace("_", "-")
            raise ValueError(f"{flag} is for --model 3dof (the planar model has no {given[0]})")
        return ModelSetup(planet, False)
    vals = {k: d if getattr(args, k, None) is None else getattr(args, k)
            for k, d in _DEFAULTS_3DOF.items()}  # fmt: skip
    lat = check.within("--latitude", vals["latitude"], -89.9, 89.9, "deg")
    lon = check.within("--longitude", vals["longitude"], -360.0, 360.0, "deg")
    head = check.within("--heading", vals["heading"], -360.0, 360.0, "deg")
    bank = check.within("--bank", vals["bank"], -180.0, 180.0, "deg")
    pl = planet
    if args.rotation is False:
        pl = eqx.tree_at(lambda p: p.rotation_rate, pl, jnp.asarray(0.0))
    if args.j2 is False:
        pl = eqx.tree_at(lambda p: p.j2, pl, jnp.asarray(0.0))
    return ModelSetup(
        pl, True, lat, lon, head, float(np.deg2rad(bank)) if hasattr(args, "bank") else None
    )
