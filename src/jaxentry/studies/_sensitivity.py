"""Sensitivities, Monte Carlo dispersions and linear covariance propagation.

Inputs are named leaves of ``(planet, vehicle, entry, bank)`` by dotted path, with an
optional index for array leaves: ``"entry.speed"``, ``"entry.flight_path_angle"``,
``"vehicle.area_over_mass"``, ``"vehicle.aero.cd0"``, ``"vehicle.aero.lift_model.lift[1,0]"``,
``"planet.atmosphere.rho0"``, ``"planet.atmosphere.scale_height"``, ``"planet.mu"``...; for a
3-DOF entry (:class:`jaxentry.EntryState3D`) also ``"entry.latitude"``,
``"entry.heading"``, ``"planet.rotation_rate"``, ``"planet.j2"`` and the bank program's
leaves: ``"bank.value"`` for a constant bank, ``"bank.magnitude.value"`` or
``"bank.switches[0]"`` for :class:`jaxentry.programs.Reversals`.

Outputs are named metrics: every float field of :class:`jaxentry.Metrics` (and, for a
3-DOF entry, of :class:`jaxentry.Metrics3D`: ``crossrange``, ``final_latitude``, ...)
(``peak_load_factor``, ``heat_load``, ``peak_heat_rate``, ``downrange``, ``final_speed``,
...) and ``speed@H`` / ``angle@H`` (speed [length/time] and flight-path angle [rad] at the
first crossing of altitude H, by :func:`jaxentry.solve_exact`).

* :func:`sensitivities`: the Jacobian d outputs / d inputs by forward (``jax.jacfwd`` with
  ``diffrax.ForwardMode``) or reverse mode (``jax.jacrev``), with the normalised table of
  elasticities (x_j / y_i) dy_i/dx_j.
* :func:`jaxentry.monte_carlo` (``_monte_carlo.py``) draws dispersions of the same named
  inputs and evaluates the same outputs.
* :func:`linear_covariance`: J Sigma J^T about the nominal, to set beside the Monte Carlo.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..models._planet import Planet
from ..models._programs import AbstractSchedule, ConstantSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._limits import Limits, resolve_limits
from ..solvers._metrics import Metrics, metrics
from ..solvers._metrics_result import Metrics3D, check_pressure_outputs
from ..solvers._options import SolverOptions, resolve_options
from ._stragglers import BUDGET_STATUSES

__all__ = [
    "Sensitivities",
    "LinearCovariance",
    "sensitivities",
    "linear_covariance",
    "get_parameter",
    "set_parameters",
    "METRIC_OUTPUTS",
]

_NOT_OUTPUTS = {"status", "outcome", "complete", "n_skips"}
#: Names of the :class:`Metrics` fields usable as outputs.
METRIC_OUTPUTS = tuple(f.name for f in dataclasses.fields(Metrics3D) if f.name not in _NOT_OUTPUTS)
#: the outputs only a 3-DOF flight has
LATERAL_OUTPUTS = tuple(
    f.name for f in dataclasses.fields(Metrics3D) if f.name not in Metrics.__dataclass_fields__
)
_ROOTS = ("planet", "vehicle", "entry", "bank")
_PATH = re.compile(r"^(planet|vehicle|entry|bank)((?:\.[A-Za-z_]\w*)+)(?:\[([\d,\s]+)\])?$")
_AT = re.compile(r"^(speed|angle)@([-+0-9.eE]+)$")


def _parse(name: str):
    m = _PATH.match(name.strip())
    if m is None:
        raise ValueError(
            f"parameter {name!r} must look like 'entry.speed' or "
            "'vehicle.aero.lift_model.lift[1,0]' (planet|vehicle|entry|bank, attributes, "
            "index)"
        )
    root = _ROOTS.index(m.group(1))
    attrs = m.group(2)[1:].split(".")
    index = None if m.group(3) is None else tuple(int(i) for i in m.group(3).split(","))
    return root, attrs, index


def _getter(name: str, check: bool = True):
    root, attrs, _ = _parse(name)

    def get(tree):
        if not check:  # inside eqx.tree_at, leaves are wrapped
            node = tree[root]
            for a in attrs:
                node = getattr(node, a)
            return node
        node = tree[root]
        if node is None:
            raise ValueError(f"parameter {name!r}: there is no bank (a 3-DOF entry's program)")
        for a in attrs:
            if not hasattr(node, a):
                raise ValueError(f"parameter {name!r}: {type(node).__name__} has no {a!r}")
            node = getattr(node, a)
        if node is None or not eqx.is_inexact_array(node):
            raise ValueError(f"parameter {name!r} is not a float array leaf (got {node!r})")
        return node

    return get


def get_parameter(problem: tuple, name: str) -> Float[Array, ""]:
    """The value of the named input in ``problem = (planet, vehicle, entry, bank)``."""
    leaf = _getter(name)(problem)
    _, _, index = _parse(name)
    if index is None:
        if leaf.ndim != 0:
            raise ValueError(f"parameter {name!r} has shape {leaf.shape}; give an index [i,j]")
        return leaf
    return leaf[index]


def set_parameters(problem: tuple, names: Sequence[str], values: Float[Array, " n"]) -> tuple:
    """``problem = (planet, vehicle, entry, bank)`` with the named inputs set to
    ``values``."""
    for k, name in enumerate(names):
        get = _getter(name, check=False)
        _, _, index = _parse(name)
        old = _getter(name)(problem)
        new = values[k] if index is None else old.at[index].set(values[k])
        problem = eqx.tree_at(get, problem, jnp.asarray(new, old.dtype))
    return problem


class _Outputs(eqx.Module):
    """``fn(planet, vehicle, entry) -> (m,)`` array of the named outputs."""

    names: tuple[str, ...] = eqx.field(static=True)
    metric_names: tuple[str, ...] = eqx.field(static=True)
    at: tuple[tuple[str, int], ...] = eqx.field(static=True)  # (kind, index into altitudes)
    altitudes: Array | None
    limits: Limits
    options: SolverOptions = eqx.field(static=True)
    forward: bool = eqx.field(static=True)

    def __call__(self, planet, vehicle, entry, bank=None):
        return self.evaluate(planet, vehicle, entry, bank)[0]

    def evaluate(self, planet, vehicle, entry, bank=None):
        """(outputs (m,), ok, over budget): ok when every solve ended normally (reached its
        altitudes); over budget when one may have ended because of ``max_steps``."""
        out = {}
        ok = jnp.asarray(True)
        budget = jnp.asarray(BUDGET_STATUSES)
        over = jnp.asarray(False)
        if self.metric_names:
            m = metrics(
                planet, vehicle, entry, bank=bank, limits=self.limits, options=self._options()
            )
            for n in self.metric_names:
                out[n] = getattr(m, n)
            ok &= m.ok
            over |= jnp.isin(m.status, budget)
        if self.at:
            # the same options and limits object as the metrics: one solver set-up
            tr = solve_exact(
                planet,
                vehicle,
                entry,
                bank=bank,
                altitudes=self.altitudes,
                limits=self.limits,
                options=self._options(),
            )
            for name, (kind, i) in zip(self._at_names(), self.at, strict=True):
                out[name] = tr.speed[i] if kind == "speed" else tr.flight_path_angle[i]
            ok &= jnp.all(tr.reached)
            over |= jnp.isin(tr.status, budget)
        return jnp.stack([jnp.asarray(out[n], float) for n in self.names]), ok, over

    def _options(self) -> SolverOptions:
        if self.forward:
            return self.options.replace(adjoint=diffrax.ForwardMode())
        return self.options

    def _at_names(self):
        return [n for n in self.names if "@" in n]


def _make_outputs(names, limits: Limits, options: SolverOptions, forward: bool) -> _Outputs:
    names = tuple(names)
    if not names:
        raise ValueError("outputs must name at least one output")
    metric_names, at, alts = [], [], []
    for n in names:
        m = _AT.match(n)
        if m is not None:
            alts.append(float(m.group(2)))
            at.append((m.group(1), len(alts) - 1))
        elif n in METRIC_OUTPUTS:
            metric_names.append(n)
            check_pressure_outputs([n], options.use_fast_kernel, "outputs")
        else:
            raise ValueError(
                f"output {n!r} must be one of {METRIC_OUTPUTS} or 'speed@H' / 'angle@H' "
                "(H an altitude in length units)"
            )
    altitudes = None
    if alts:
        order = sorted(set(alts), reverse=True)
        at = [(kind, order.index(alts[i])) for kind, i in at]
        altitudes = jnp.asarray(order)
    return _Outputs(
        names=names,
        metric_names=tuple(metric_names),
        at=tuple(at),
        altitudes=altitudes,
        limits=limits,
        options=options,
        forward=forward,
    )


@dataclasses.dataclass(frozen=True)
class Sensitivities:
    """Jacobian of outputs with respect to inputs at a nominal point.

    Attributes:
        jacobian: d output_i / d parameter_j, shape (m, n), in the user's units.
        elasticity: (x_j / y_i) d y_i / d x_j, dimensionless (NaN where y_i or x_j is 0).
        outputs: nominal output values, shape (m,).
        parameters: nominal input values, shape (n,).
        output_names, parameter_names: the names, in order.
        mode: ``"forward"`` or ``"reverse"``.
    """

    jacobian: np.ndarray
    elasticity: np.ndarray
    outputs: np.ndarray
    parameters: np.ndarray
    output_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    mode: str

    def rows(self, normalised: bool = True) -> list[dict]:
        """One row per output (elasticities, or raw derivatives), for tables/CSV/JSON."""
        mat = self.elasticity if normalised else self.jacobian
        return [
            {"output": o, "value": float(self.outputs[i]), **{
                p: float(mat[i, j]) for j, p in enumerate(self.parameter_names)
            }}
            for i, o in enumerate(self.output_names)
        ]  # fmt: skip


def _problem(planet, vehicle, entry, bank, outputs) -> tuple:
    """``(planet, vehicle, entry, bank)``: the bank as a schedule for a 3-DOF entry (None
    for a planar one); the 3-DOF-only outputs refused for a planar entry."""
    if not isinstance(entry, EntryState3D):
        if bank is not None:
            raise ValueError(
                "bank applies to the 3-DOF model (entry=EntryState3D(...)); the planar "
                "model steers with its aero model (e.g. programs.BankModulated)"
            )
        lateral = [n for n in outputs if n in LATERAL_OUTPUTS]
        if lateral:
            raise ValueError(
                f"outputs {lateral} exist for a 3-DOF entry (EntryState3D) only; the planar "
                "model has no lateral state"
            )
        return (planet, vehicle, entry, None)
    if not isinstance(bank, AbstractSchedule):
        bank = ConstantSchedule(0.0 if bank is None else bank)
    return (planet, vehicle, entry, bank)


def sensitivities(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    *,
    parameters: Sequence[str],
    outputs: Sequence[str],
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    mode: str = "forward",
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    **option_kwargs,
) -> Sensitivities:
    """Jacobian of named ``outputs`` with respect to named ``parameters``.

    Arguments:
        planet, vehicle, entry: the nominal problem (user's units).
        parameters: input names (see the module docstring), each a scalar.
        outputs: output names: :data:`METRIC_OUTPUTS` or ``"speed@H"``, ``"angle@H"``.
        bank: a 3-DOF entry's bank angle [rad] or bank program (default 0); its leaves
            are parameters ``"bank...."``.
        mode: ``"forward"`` (jax.jacfwd, cheaper for few inputs) or ``"reverse"``
            (jax.jacrev, cheaper for few outputs).
        limits: a :class:`jaxentry.Limits` (or the keyword ``floor_altitude``, where the
            flight ends [length]).
        options: a :class:`jaxentry.SolverOptions` (or its fields as keywords), used by
            the metrics and by the ``speed@H`` / ``angle@H`` solves alike (solver,
            controller, root finder, tolerances, ``max_steps``, ``dtmax``, equations;
            the adjoint is replaced by ``ForwardMode`` in forward mode).

    Returns:
        :class:`Sensitivities`.
    """
    if mode not in ("forward", "reverse"):
        raise ValueError(f"mode must be 'forward' or 'reverse'; got {mode!r}")
    names = tuple(parameters)
    if not names:
        raise ValueError("parameters must name at least one input")
    problem = _problem(planet, vehicle, entry, bank, tuple(outputs))
    x0 = jnp.stack([get_parameter(problem, n) for n in names])
    lim = resolve_limits(limits, dict(floor_altitude=floor_altitude), "sensitivities")
    opts = resolve_options(options, option_kwargs, "sensitivities")
    fn = _make_outputs(outputs, lim, opts, mode == "forward")

    def f(x):
        return fn(*set_parameters(problem, names, x))

    jac = jax.jacfwd(f) if mode == "forward" else jax.jacrev(f)
    y, J = eqx.filter_jit(lambda x: (f(x), jac(x)))(x0)
    y, J, x = np.asarray(y), np.asarray(J), np.asarray(x0)
    with np.errstate(divide="ignore", invalid="ignore"):
        el = J * x[None, :] / y[:, None]
    el = np.where((y[:, None] != 0) & np.isfinite(el), el, np.nan)
    return Sensitivities(J, el, y, x, fn.names, names, mode)


def _covariance(names, std, covariance):
    n = len(names)
    if (std is None) == (covariance is None):
        raise ValueError("give exactly one of std (per parameter) or covariance (n x n)")
    if std is not None:
        s = np.asarray(std, float)
        if s.shape != (n,) or np.any(~np.isfinite(s)) or np.any(s < 0):
            raise ValueError(f"std must be {n} finite values >= 0, one per parameter; got {s}")
        return np.diag(s**2)
    c = np.asarray(covariance, float)
    if (
        c.shape != (n, n)
        or not np.allclose(c, c.T)
        or np.min(np.linalg.eigvalsh(c)) < -1e-12 * (np.max(np.abs(c)) + 1e-300)
    ):
        raise ValueError(f"covariance must be a symmetric positive semi-definite {n}x{n} matrix")
    return c


@dataclasses.dataclass(frozen=True)
class LinearCovariance:
    """Linear covariance propagation: outputs ~ N(y0, J Sigma J^T).

    Attributes:
        mean: the nominal outputs y0 (first-order mean), shape (m,).
        covariance: J Sigma J^T, shape (m, m).
        std: its square-root diagonal.
        jacobian: J, shape (m, n).
        output_names, parameter_names: names, in order.
    """

    mean: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    jacobian: np.ndarray
    output_names: tuple[str, ...]
    parameter_names: tuple[str, ...]


def linear_covariance(
    sens: Sensitivities,
    *,
    std: Float[ArrayLike, " n"] | None = None,
    covariance: Float[ArrayLike, "n n"] | None = None,
) -> LinearCovariance:
    """Propagate an input covariance (or per-input ``std``) through the Jacobian of ``sens``."""
    cov = _covariance(sens.parameter_names, std, covariance)
    J = sens.jacobian
    out = J @ cov @ J.T
    return LinearCovariance(
        sens.outputs, out, np.sqrt(np.diag(out)), J, sens.output_names, sens.parameter_names
    )
