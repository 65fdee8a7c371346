"""Shared pieces of ``jaxentry sweep`` and ``jaxentry corridor``: config files, presets."""

from __future__ import annotations

import argparse
import os
import sys

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport (a dependency there)
    import tomli as tomllib

from .. import planets

PLANETS = {
    "earth": planets.EARTH,
    "earth_us76": planets.EARTH_US76,
    "mars": planets.MARS,
    "mars_gram": planets.MARS_GRAM,
    "venus": planets.VENUS,
    "venus_gram": planets.VENUS_GRAM,
    "titan": planets.TITAN,
    "titan_gram": planets.TITAN_GRAM,
    "earth_1963": planets.EARTH_1963,
}


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` with each flag's default, except the empty ones (None: not given)."""

    def _get_help_string(self, action):
        if action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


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
        if getattr(args, dest, defaults[dest]) == defaults[dest]:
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


def add_progress_flag(parser: argparse.ArgumentParser) -> None:
    """``--progress/--no-progress`` (default: on when stderr is a terminal)."""
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        # not set unless given (and no "(default: None)" in --help): see progress_on
        default=argparse.SUPPRESS,
        help="report progress on stderr: what is compiling, then a bar with an ETA "
        "(default: when stderr is a terminal)",
    )


def progress_on(args: argparse.Namespace) -> bool:
    """Whether to report progress: ``--progress``/``--no-progress``, else stderr is a tty."""
    flag = getattr(args, "progress", None)
    return sys.stderr.isatty() if flag is None else bool(flag)


def note(args: argparse.Namespace, text: str) -> None:
    """A progress line on stderr (when progress is on)."""
    if progress_on(args):
        print(text, file=sys.stderr, flush=True)


def compilation_cache_dir() -> str | None:
    """Where the CLI keeps JAX's persistent compilation cache, or None (turned off).

    ``JAXENTRY_CACHE_DIR`` if set (``0`` or empty: off), else
    ``$XDG_CACHE_HOME/jaxentry/jax`` (``~/.cache/jaxentry/jax``).
    """
    env = os.environ.get("JAXENTRY_CACHE_DIR")
    if env is not None:
        return None if env in ("", "0") else env
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "jaxentry", "jax")


def enable_compilation_cache() -> str | None:
    """Turn on JAX's persistent compilation cache for this process (the CLI's default).

    A second run of a command loads its compiled programs from disk instead of compiling
    them again. A cache directory that is already configured (e.g. by the test suite) is
    kept. Returns the directory in use, or None.
    """
    import jax

    current = jax.config.jax_compilation_cache_dir
    if current:
        return current
    path = compilation_cache_dir()
    if path is None:
        return None
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:  # a read-only home: run without the cache
        return None
    jax.config.update("jax_compilation_cache_dir", path)
    # every kernel, the small eager ones too (each would compile again in 10-40 ms)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path


def enable_program_store(cache_dir: str | None) -> str | None:
    """Keep the compiled solves themselves in ``cache_dir/programs``, beside JAX's
    compilation cache (the CLI's default; :mod:`jaxentry.solvers._program_store`): a
    second run loads them without tracing them again. ``cache_dir`` None (the cache is
    off, ``JAXENTRY_CACHE_DIR=0``) turns the store off too. Returns the directory.
    """
    from ..solvers._program_store import program_store, use_program_store

    if cache_dir is None:
        use_program_store(None)
        return None
    use_program_store(os.path.join(cache_dir, "programs"))
    store = program_store()
    return None if store is None else str(store)
