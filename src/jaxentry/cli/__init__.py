"""Command-line layer: the ``jaxentry`` command. Nothing in the library imports it.

Each subcommand lives in its own module here (``_paper``, ``_fit``, ``_sweep``,
``_corridor``) exposing ``register(subparsers)``; ``_main`` assembles them.
"""

from ._main import main

__all__ = ["main"]
