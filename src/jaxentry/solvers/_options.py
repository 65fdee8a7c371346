"""How a time-domain solve is integrated: one options object for every solve.

:class:`SolverOptions` is passed the diffrax way, as components: the solver, the step-size
controller, the adjoint and the event root finder are objects the user may replace.
Every time-domain entry point (``solve_exact``, ``metrics``, ``sweep``, ``corridor``,
``fit_lift_program``, ``optimise_program``, ``sensitivities``, ``monte_carlo``) takes it
as ``options=``; their flat keywords (``rtol=``, ``max_steps=``, ...) build one through
:func:`resolve_options`, the thin compatibility layer.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import diffrax
import jax.numpy as jnp
import optimistix as optx

from ..equations._dynamics import check_equations
from ._kernel import TABLEAUS
from ._rootfind import SummedEvents, event_root_finder

__all__ = ["SolverOptions", "resolve_options", "DEFAULT_ADJOINT", "OPTION_NAMES", "KERNELS"]

#: The diffrax solvers whose tableaus the fast kernel runs.
FAST_SOLVERS = tuple(TABLEAUS)

#: The integrators of ``SolverOptions.kernel``.
KERNELS = ("auto", "fast", "diffrax")

#: Reverse-mode default: a fixed number of checkpoints per event segment (measured
#: 1.2-2x cheaper than diffrax's unbounded default for these short segments).
DEFAULT_ADJOINT = diffrax.RecursiveCheckpointAdjoint(checkpoints=16)


def working_eps() -> float:
    """Machine epsilon of the default float dtype (float64 unless JAXENTRY_FLOAT32=1)."""
    return float(jnp.finfo(jnp.result_type(float)).eps)


@dataclasses.dataclass(frozen=True)
class SolverOptions:
    """Static options of a time-domain solve (hashable; changing them recompiles).

    Attributes:
        solver: a diffrax solver (default ``diffrax.Tsit5()``).
        stepsize_controller: a diffrax step-size controller. Default (None): a
            ``diffrax.PIDController(rtol, atol, dtmax=dtmax)`` with a fail-fast ``dtmin``
            (``max(1e-11, 100 eps)``, ``force_dtmin=False``) so that a NaN state ends its
            own solve instead of rejecting steps until ``max_steps``. When given, it is
            used as it is and ``rtol``, ``atol``, ``dtmax`` are not read.
        rtol, atol: tolerances of the default controller (dimensionless states).
        dtmax: largest step of the default controller (dimensionless time); bound it
            where trajectories graze, since events are checked at step ends.
        dt0: initial step (dimensionless time); None lets the controller choose (a
            ``diffrax.ConstantStepSize`` controller needs it).
        max_steps: step budget per event segment (diffrax path); the fast kernel, which
            has no segments, allows what the diffrax path allows in all:
            ``max_steps * (max_events + 1)`` for ``metrics``, ``max_steps * (n + 1)`` for
            ``solve_exact`` with n outputs.
        adjoint: a diffrax adjoint (default, None:
            ``diffrax.RecursiveCheckpointAdjoint(checkpoints=16)``, 16 per event segment;
            the fast kernel's one loop gets 16 per segment the diffrax path would solve);
            ``diffrax.ForwardMode()`` for ``jax.jacfwd``.
        root_finder: an optimistix root finder for every event's crossing time (default,
            None: the bracketing :class:`jaxentry.solvers._rootfind.Chandrupatla`, which
            always converges inside the step, at the solve's own tolerance). Any one
            works, scalar ones (``optx.Bisection``) too: it is handed the sum of the
            event conditions (the triggered one's), bracketed by the step's ends as
            ``options=dict(lower, upper)``. An unbracketed one (``optx.Newton``) can fail
            to converge near an extremum of a condition, and fails that solve.
        equations: ``"full"`` (with the 1 + r terms) or ``"reduced"`` (r dropped against 1).
        max_events: extrema (peaks, apsides) that ``metrics`` follows on the diffrax path
            (``metrics`` only; the fast kernel follows every extremum).
        stop_at_apex: end ``metrics`` at the first apex after a periapsis (``metrics`` only).
        kernel: ``"diffrax"`` (default in this release), ``"fast"`` or ``"auto"``: which
            integrator runs
            ``metrics`` (and so ``sweep``, ``corridor``, ``monte_carlo``; either state model)
            and ``solve_exact`` (either model: its 3-DOF solve too). ``"fast"`` is
            :mod:`jaxentry.solvers._kernel`: one integration per flight in one
            loop, the events found after it on the dense output (no restart per event);
            it runs ``diffrax.Tsit5`` (the default) or ``diffrax.Dopri8`` (8th order:
            fewer steps at tolerances of 1e-10 and below), with the default controller
            and root finder and a
            ``RecursiveCheckpointAdjoint`` or ``ForwardMode`` adjoint. ``"diffrax"`` is
            the general path (any diffrax solver, controller, adjoint, root finder), a
            ``diffeqsolve`` per event segment. ``"auto"`` takes the fast kernel whenever
            the options allow it. The fast kernel is opt-in until its open gaps close
            (see the CHANGELOG).
    """

    solver: diffrax.AbstractSolver = dataclasses.field(default_factory=diffrax.Tsit5)
    stepsize_controller: diffrax.AbstractStepSizeController | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    dtmax: float | None = None
    dt0: float | None = None
    max_steps: int = 16384
    adjoint: diffrax.AbstractAdjoint | None = DEFAULT_ADJOINT
    root_finder: optx.AbstractRootFinder | None = None
    equations: str = "full"
    max_events: int = 8
    stop_at_apex: bool = False
    kernel: str = "diffrax"

    def __post_init__(self):
        if self.adjoint is None:
            object.__setattr__(self, "adjoint", DEFAULT_ADJOINT)
        check_equations(self.equations)
        if not isinstance(self.solver, diffrax.AbstractSolver):
            raise ValueError(f"solver must be a diffrax solver; got {self.solver!r}")
        c = self.stepsize_controller
        if c is not None and not isinstance(c, diffrax.AbstractStepSizeController):
            raise ValueError(f"stepsize_controller must be a diffrax controller; got {c!r}")
        if not isinstance(self.adjoint, diffrax.AbstractAdjoint):
            raise ValueError(f"adjoint must be a diffrax adjoint; got {self.adjoint!r}")
        rf = self.root_finder
        if rf is not None and not isinstance(rf, optx.AbstractRootFinder):
            raise ValueError(f"root_finder must be an optimistix root finder; got {rf!r}")
        if not isinstance(self.max_events, int) or self.max_events < 1:
            raise ValueError(f"max_events must be an int >= 1; got {self.max_events!r}")
        if not isinstance(self.max_steps, int) or self.max_steps < 16:
            raise ValueError(f"max_steps must be an int >= 16; got {self.max_steps!r}")
        if not (self.rtol > 0 and self.atol > 0):
            raise ValueError(f"rtol and atol must be > 0; got {self.rtol}, {self.atol}")
        if self.dtmax is not None and not self.dtmax > 0:
            raise ValueError(f"dtmax must be > 0 (dimensionless time); got {self.dtmax}")
        if self.dt0 is not None and not self.dt0 > 0:
            raise ValueError(f"dt0 must be > 0 (dimensionless time); got {self.dt0}")
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}; got {self.kernel!r}")
        if self.kernel == "fast" and self.fast_kernel_blockers():
            raise ValueError(
                "kernel='fast' cannot run these options: "
                + "; ".join(self.fast_kernel_blockers())
                + " (use kernel='auto' or 'diffrax')"
            )

    def fast_kernel_blockers(self) -> list[str]:
        """Why the fast kernel cannot run these options (empty: it can)."""
        out = []
        if type(self.solver) not in FAST_SOLVERS:
            out.append(
                f"solver={type(self.solver).__name__} (the fast kernel runs Tsit5 or Dopri8)"
            )
        if self.stepsize_controller is not None:
            out.append("a stepsize_controller is given (the fast kernel has its own)")
        if self.root_finder is not None:
            out.append("a root_finder is given (the fast kernel finds events its own way)")
        if not isinstance(self.adjoint, (diffrax.RecursiveCheckpointAdjoint, diffrax.ForwardMode)):
            out.append(f"adjoint={type(self.adjoint).__name__}")
        return out

    @property
    def use_fast_kernel(self) -> bool:
        """Whether ``metrics`` runs on the fast kernel with these options."""
        if self.kernel == "diffrax":
            return False
        return not self.fast_kernel_blockers()

    def controller(self) -> diffrax.AbstractStepSizeController:
        """The step-size controller every segment of the solve uses."""
        if self.stepsize_controller is not None:
            return self.stepsize_controller
        return diffrax.PIDController(
            rtol=self.rtol,
            atol=self.atol,
            dtmin=max(1e-11, 100 * working_eps()),
            force_dtmin=False,
            dtmax=self.dtmax,
        )

    def event_root_finder(self, default_tol: float) -> optx.AbstractRootFinder:
        """The root finder of every event: the user's, or Chandrupatla at ``default_tol``."""
        if self.root_finder is not None:
            return SummedEvents(self.root_finder)
        return event_root_finder(default_tol)

    def replace(self, **changes: Any) -> SolverOptions:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)


#: The fields of :class:`SolverOptions`, the keywords :func:`resolve_options` accepts.
OPTION_NAMES = tuple(f.name for f in dataclasses.fields(SolverOptions))


def resolve_options(
    options: SolverOptions | None, keywords: Mapping[str, Any], where: str
) -> SolverOptions:
    """The options of a call: ``options`` or the keywords (not both), checked.

    ``keywords`` holds the flat option keywords the caller was given (``None`` values are
    dropped: they mean the default). ``where`` names the function, for the error.
    """
    given = {k: v for k, v in keywords.items() if v is not None}
    unknown = sorted(set(given) - set(OPTION_NAMES))
    if unknown:
        raise TypeError(
            f"{where}() got unexpected option keyword(s) {unknown}; options are {OPTION_NAMES}"
        )
    if options is None:
        return SolverOptions(**given)
    if not isinstance(options, SolverOptions):
        raise ValueError(f"options must be a jaxentry.SolverOptions; got {type(options)!r}")
    if given:
        raise ValueError(
            f"{where}(): give either options or option keywords ({sorted(given)}), not both"
        )
    return options
