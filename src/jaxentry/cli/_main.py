"""The ``jaxentry`` command line: a thin layer over the library, no physics here.

Each subcommand lives in its own module of :mod:`jaxentry.cli` exposing ``register(subparsers)``,
which adds an argparse parser whose default ``func`` runs the command and returns an exit code.
"""

from __future__ import annotations

import argparse
import sys

from ..solvers._program_store import program_store, use_program_store
from . import _corridor as _cli_corridor
from . import _fit as _cli_fit
from . import _montecarlo as _cli_montecarlo
from . import _paper as _cli_paper
from . import _sweep as _cli_sweep
from ._common import add_progress_flag, enable_compilation_cache, enable_program_store

_COMMANDS = [
    _cli_paper.register,
    _cli_fit.register,
    _cli_sweep.register,
    _cli_corridor.register,
    _cli_montecarlo.register,
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxentry",
        description="Differentiable planar atmospheric entry: exact and series solutions.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"jaxentry {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for register in _COMMANDS:
        register(sub)
    for command in sub.choices.values():
        add_progress_flag(command)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``jaxentry`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # to start again (--distributed)
    # compiled programs persist between runs (JAXENTRY_CACHE_DIR=0 turns it off)
    # and the compiled solves too, until the command returns (main may run in a process
    # that goes on: a test, a notebook)
    previous = program_store()
    enable_program_store(enable_compilation_cache())
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # bad input: a clear message, no traceback
        print(f"jaxentry {args.command}: error: {exc}", file=sys.stderr)
        return 2
    finally:
        use_program_store(previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
