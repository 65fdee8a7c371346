"""Shared pieces of ``jaxentry sweep`` and ``jaxentry corridor``: config files, presets."""

from __future__ import annotations

import argparse

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport (a dependency there)
    import tomli as tomllib

from .. import planets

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
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ValueError(f"--config {path}: no such file") from None
    except OSError as exc:
        raise ValueError(f"--config {path}: cannot read it ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"--config {path}: not valid TOML: {exc}") from None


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
        raise ValueError(f"--planet must be one of {sorted(PLANETS)}; got {name!r}")
    return PLANETS[name]


def units(name: str) -> dict[str, str]:
    """The unit words of a planet preset's unit system (SI, or ft-slug-s for the paper's)."""
    if name == "earth_1963":
        return {"length": "ft", "speed": "ft/s", "mass": "slug"}
    return {"length": "m", "speed": "m/s", "mass": "kg"}


def pyplot(flag: str = "--figure"):
    """``matplotlib.pyplot`` on the Agg backend, or a clear error naming ``flag``.

    matplotlib is the optional ``plot`` extra: only the CLI's figures need it.
    """
    try:
        import matplotlib
    except ImportError:
        raise ValueError(
            f'{flag} needs matplotlib, which is not installed: pip install "jaxentry[plot]"'
        ) from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
