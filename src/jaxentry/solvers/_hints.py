"""Errors that say what to do: the forward-mode hint of the public solvers."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

__all__ = ["forward_mode_hint", "FORWARD_MODE_HINT"]

F = TypeVar("F", bound=Callable)

FORWARD_MODE_HINT = (
    "The default adjoint (diffrax.RecursiveCheckpointAdjoint) supports reverse mode only "
    "(jax.grad, jax.jacrev, jax.vjp). For jax.jacfwd, jax.jvp or jax.hessian pass "
    "adjoint=diffrax.ForwardMode() (or SolverOptions(adjoint=diffrax.ForwardMode())): "
    "forward mode is then the cheaper choice for few inputs and many outputs."
)


def forward_mode_hint(fn: F) -> F:
    """Re-raise JAX's bare "forward-mode autodiff ... custom_vjp" error with the fix."""

    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except TypeError as err:
            if "forward-mode autodiff" in str(err) and "custom_vjp" in str(err):
                raise TypeError(f"{err} {FORWARD_MODE_HINT}") from err
            raise

    return wrapped  # type: ignore[return-value]
