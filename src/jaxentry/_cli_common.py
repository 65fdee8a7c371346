"""Shared pieces of ``jaxentry sweep`` and ``jaxentry corridor``: config files, presets."""

from __future__ import annotations

import argparse

from . import planets

PLANETS = {
    "earth": planets.EARTH,
    "mars": planets.MARS,
    "venus": planets.VENUS,
    "titan": planets.TITAN,
    "earth_1963": planets.EARTH_1963,
}


def load_config(path: str | None) -> dict:
    """Read a TOML config (flat keys named like the long flags, with underscores)."""
    if path is None:
        return {}
    try:
        import tomllib
    except ModuleNotFoundError as exc:  # Python 3.10
        raise ValueError(
            "--config needs Python >= 3.11 (tomllib); on 3.10 give the options as flags"
        ) from exc
    with open(path, "rb") as f:
        return tomllib.load(f)


def apply_config(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Fill options not given on the command line from ``args.config``."""
    cfg = load_config(args.config)
    defaults = {a.dest: a.default for a in parser._actions}
    for key, value in cfg.items():
        dest = key.replace("-", "_")
        if dest not in defaults:
            raise ValueError(f"unknown key {key!r} in {args.config}")
        if getattr(args, dest) == defaults[dest]:
            setattr(args, dest, value)


def planet(name: str):
    if name not in PLANETS:
        raise ValueError(f"planet must be one of {sorted(PLANETS)}; got {name!r}")
    return PLANETS[name]
