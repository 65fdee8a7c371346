"""The flags the study subcommands share (``sweep``, ``corridor``, ``montecarlo``), with
their checks: the config file, the planet and the entry altitude, the vehicle, the
solver tolerance. Each command adds its own flags beside these."""

from __future__ import annotations

import argparse

from . import _checks as check
from ._common import PLANETS


def add_planet_flags(p: argparse.ArgumentParser, *, altitude: str = "entry altitude") -> None:
    """``--config``, ``--planet`` and ``--altitude`` (its help says ``altitude``)."""
    p.add_argument("--config", help="TOML file with any of these options (flags win)")
    p.add_argument("--planet", default="earth", choices=sorted(PLANETS),
                   help="planet preset (SI units; earth_1963 is ft-slug-s)")  # fmt: skip
    p.add_argument("--altitude", type=float, default=120e3,
                   help=f"{altitude} (m; ft for earth_1963)")  # fmt: skip


def add_vehicle_flags(p: argparse.ArgumentParser) -> None:
    """``--ballistic-coefficient``, ``--drag-coefficient``, ``--nose-radius`` (the L/D
    flag is each command's own: one signed value, or several magnitudes)."""
    p.add_argument("--ballistic-coefficient", type=float, default=100.0,
                   help="m / (C_D A) (kg/m^2; slug/ft^2 for earth_1963)")  # fmt: skip
    p.add_argument("--drag-coefficient", type=float, default=1.0, help="C_D, > 0")
    p.add_argument("--nose-radius", type=float, default=0.5,
                   help="for the heat rate (m; ft for earth_1963)")  # fmt: skip


def add_rtol_flag(p: argparse.ArgumentParser, default: float) -> None:
    p.add_argument("--rtol", type=float, default=default, help="solver relative tolerance")


def check_shared(args: argparse.Namespace, units: dict[str, str]) -> None:
    """The checks of the shared flags, by flag name (before anything compiles)."""
    check.positive("--altitude", args.altitude, units["length"])
    check.positive("--ballistic-coefficient", args.ballistic_coefficient,
                   f"{units['mass']}/{units['length']}^2")  # fmt: skip
    check.positive("--drag-coefficient", args.drag_coefficient)
    check.positive("--nose-radius", args.nose_radius, units["length"])
    check.within("--rtol", args.rtol, 0.0, 1e-2, open_lo=True)
