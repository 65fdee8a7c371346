"""Monte Carlo campaigns: dispersed inputs, every sample flown exactly, statistics.

:func:`monte_carlo` draws the named inputs of ``(planet, vehicle, entry, bank)`` either as
Gaussian dispersions (``std=`` or ``covariance=``, drawn as one block from the key) or
from declared distributions (``dispersions=``: one random stream per input and one key
per sample, :mod:`jaxentry.studies._dispersions`), and evaluates the named outputs of
every sample with :func:`jaxentry.sweep`. A campaign with ``dispersions=`` can run by
rounds until a statistic's bootstrap interval is narrow enough (``until=``,
:class:`~jaxentry.dispersions.Convergence`); sample ``i`` is the same whatever the number
of samples, rounds or devices.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike, Float, PRNGKeyArray

from ..models._guidance import AbstractGuidance
from ..models._planet import Planet
from ..models._programs import AbstractSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ..solvers._limits import Limits, resolve_limits
from ..solvers._options import SolverOptions, resolve_options
from ._bootstrap import Convergence, bootstrap_interval
from ._dispersions import Dispersions
from ._distributions import AbstractDistribution, DensityProfile
from ._guided_outputs import guided_outputs
from ._sensitivity import (
    _covariance,
    _make_outputs,
    _Outputs,
    _problem,
    get_parameter,
    set_parameters,
)
from ._stragglers import DEFAULT_FIRST_PASS_STEPS, OptionsBudget, TwoPass

__all__ = ["MonteCarloResult", "monte_carlo"]


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """Monte Carlo dispersion results (numpy arrays).

    Attributes:
        samples: drawn inputs, shape (N, n).
        values: outputs per sample, shape (N, m); NaN rows failed.
        ok: samples whose solves ended normally (metrics status a normal end, every
            requested altitude reached) with finite outputs; the statistics use only these.
        mean, std, covariance: of the outputs (ddof = 1).
        percentiles: dict percentile -> (m,) array.
        output_names, parameter_names: names, in order.
        two_pass: the sweep's :class:`~jaxentry.studies._stragglers.TwoPass` (samples
            re-run with the full step budget), or None for a single pass (or a campaign
            run by rounds, ``until=``).
        convergence: with ``until=``: one row per round, ``(samples, estimate, low,
            high)`` of the watched statistic and its bootstrap interval; else None.
        converged: with ``until=``: whether the interval met the target before ``n``
            samples; else None.

    With ``dispersions=``, ``samples`` holds the dispersed inputs' values (a
    :class:`~jaxentry.dispersions.DensityProfile`'s log-factors at its nodes, columns
    ``"planet.atmosphere@H"``) and ``parameter_names`` names the columns.
    """

    samples: np.ndarray
    values: np.ndarray
    ok: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    percentiles: dict
    output_names: tuple[str, ...]
    parameter_names: tuple[str, ...]
    two_pass: TwoPass | None = None
    convergence: tuple[tuple[int, float, float, float], ...] | None = None
    converged: bool | None = None

    def interval(
        self,
        output: str,
        statistic: str = "mean",
        *,
        level: float = 0.95,
        resamples: int = 2000,
        method: str = "BCa",
        seed: int = 0,
    ) -> tuple[float, float, float]:
        """(estimate, low, high): the bootstrap interval of ``statistic`` (``"mean"``,
        ``"std"``, ``"median"``, a percentile ``"p99"``) of ``output`` over the successful
        samples, in the output's unit (:func:`jaxentry.dispersions.bootstrap_interval`)."""
        if output not in self.output_names:
            raise ValueError(f"output must be one of {self.output_names}; got {output!r}")
        v = self.values[self.ok, self.output_names.index(output)]
        return bootstrap_interval(
            v, statistic, level=level, resamples=resamples, method=method, seed=seed
        )

    def rows(self) -> list[dict]:
        """One row per output: mean, std and the percentiles."""
        out = []
        for i, o in enumerate(self.output_names):
            row = {"output": o, "mean": float(self.mean[i]), "std": float(self.std[i])}
            row |= {f"p{q:g}": float(v[i]) for q, v in self.percentiles.items()}
            out.append(row)
        return out


def monte_carlo(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    key: PRNGKeyArray,
    *,
    parameters: Sequence[str] | None = None,
    outputs: Sequence[str],
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    n: int = 1000,
    std: Float[ArrayLike, " n"] | None = None,
    covariance: Float[ArrayLike, "n n"] | None = None,
    dispersions: Dispersions | Mapping[str, AbstractDistribution] | None = None,
    until: Convergence | None = None,
    percentiles: Sequence[float] = (1.0, 5.0, 50.0, 95.0, 99.0),
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    batch_size: int = 64,
    devices: Sequence[jax.Device] | None = None,
    first_pass_steps: int | None = DEFAULT_FIRST_PASS_STEPS,
    guidance: AbstractGuidance | None = None,
    flight: Mapping[str, Any] | None = None,
    capture_orbit: tuple[ArrayLike, ArrayLike] | None = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    chunk_size: int | None = None,
    progress: bool | None = None,
    **option_kwargs,
) -> MonteCarloResult:
    """Dispersions of the named inputs about the nominal, every sample flown exactly.

    Two ways to declare the dispersions:

    * ``parameters`` with ``std`` (per parameter) or ``covariance``: Gaussian,
      ``x = x0 + L z`` with ``z ~ N(0, I)`` drawn from ``key`` as one (n, k) block
      (``L L^T = covariance``, or ``diag(std**2)``);
    * ``dispersions``: ``{name: distribution}`` or a
      :class:`~jaxentry.dispersions.Dispersions` (:class:`~jaxentry.dispersions.Normal`,
      :class:`~jaxentry.dispersions.Uniform`,
      :class:`~jaxentry.dispersions.TruncatedNormal`, added to the nominal or relative to
      it, and :class:`~jaxentry.dispersions.DensityProfile` for ``"planet.atmosphere"``).
      Each input draws from its own stream and each sample from its own key, so adding an
      input leaves the others' draws unchanged and sample ``i`` does not depend on ``n``,
      the batch size or the devices. ``parameters`` is then implied.

    The outputs of every sample come from :func:`jaxentry.sweep` (fixed-size compiled
    chunks). Statistics use the samples that ended normally (``ok``); failed ones keep
    NaN outputs. ``limits`` and ``options`` (or ``floor_altitude`` and option keywords)
    as for :func:`jaxentry.sensitivities`. ``first_pass_steps`` as for
    :func:`jaxentry.sweep`: samples that reach that step budget re-run with the full
    ``max_steps`` in a compact second pass (``two_pass`` of the result counts them); the
    values are those of one full pass. ``bank`` as for :func:`jaxentry.sensitivities`: a
    3-DOF entry's bank program, whose leaves can be dispersed (``"bank.value"``,
    ``"bank.switches[0]"``, ...).

    ``until``: a :class:`~jaxentry.dispersions.Convergence` (with ``dispersions`` only):
    run rounds of ``until.batch`` samples, and stop as soon as the bootstrap interval of
    ``until.statistic`` of ``until.output`` is narrow enough, or at ``n`` samples. The
    result's ``convergence`` lists the rounds; the samples are the first ones of the
    campaign that ``n`` alone would run.

    ``guidance``: a **guided campaign**. Every sample is flown closed loop by
    :func:`jaxentry.fly_guided` with this law (:mod:`jaxentry.guidance`) and the keywords
    in ``flight`` (``final_speed``, required, ``None`` for an aerocapture; ``target``,
    ``lateral``, ``bank_limits``, ``cycle``, ``substeps``, ``max_time``,
    ``floor_altitude``). ``entry`` is then an :class:`~jaxentry.EntryState3D` and the
    outputs are the flight's end values (``range_error``, ``crossrange_error``,
    ``miss_distance``, ``heat_load``, ``final_*``, ``reversals``,
    ``exit_apoapsis_altitude``, ``exit_periapsis_altitude``, ``final_time``) and, for an
    aerocapture with ``capture_orbit=(periapsis altitude, apoapsis altitude)``, the burns
    to that orbit (``delta_v``, ``periapsis_raise``, ``apoapsis_correction``,
    :func:`jaxentry.capture_burns`). A sample is ``ok`` where its flight reached its end
    (and, with burns, was captured). The law's onboard model is not dispersed: the
    dispersions act on the flown ``(planet, vehicle, entry)``. ``bank``, ``limits``,
    ``options`` and option keywords do not apply (the flight is fixed-step, per guidance
    cycle); ``first_pass_steps`` is ignored.

    ``out``, ``resume``, ``chunk_size`` as for :func:`jaxentry.sweep` (not with
    ``until``): the samples' outputs are streamed to the directory ``out`` chunk by chunk,
    and a rerun with ``resume=True`` (same arguments, same key) computes only the chunks
    not yet written, with the same draws, so its statistics equal an uninterrupted
    campaign's. ``progress`` and ``devices`` as for :func:`jaxentry.sweep`.

    Units: inputs and outputs in the problem's units (outputs as named in
    :func:`jaxentry.sensitivities`).
    """
    from ._sweep import sweep  # noqa: PLC0415

    if not isinstance(n, int) or n < 2:
        raise ValueError(f"n must be an int >= 2; got {n!r}")
    if guidance is None:
        if flight is not None or capture_orbit is not None:
            raise ValueError("flight= and capture_orbit= belong to a guided campaign (guidance=)")
        problem = _problem(planet, vehicle, entry, bank, tuple(outputs))
        lim = resolve_limits(limits, dict(floor_altitude=floor_altitude), "monte_carlo")
        opts = resolve_options(options, option_kwargs, "monte_carlo")
        fn = _make_outputs(outputs, lim, opts, False)
    else:
        given = dict(bank=bank, limits=limits, options=options, floor_altitude=floor_altitude)
        given = [k for k, v in given.items() if v is not None] + sorted(option_kwargs)
        if given:
            raise ValueError(
                f"{given} do not apply to a guided campaign (guidance=): the guidance "
                "commands the bank and the flight is fly_guided's (give its keywords, "
                "floor_altitude among them, in flight=)"
            )
        fn = guided_outputs(outputs, guidance, flight, capture_orbit, (planet, vehicle, entry))
        problem = (planet, vehicle, entry, None)
    if dispersions is None:
        if until is not None:
            raise ValueError(
                "until= needs dispersions= (per-sample keys, so that a campaign run by "
                "rounds draws the same samples); std=/covariance= draw one block"
            )
        if parameters is None:
            raise ValueError("give parameters with std or covariance, or dispersions")
        names = tuple(parameters)
        cov = _covariance(names, std, covariance)
        x0 = np.asarray(jnp.stack([get_parameter(problem, p) for p in names]))
        w, v = np.linalg.eigh(cov)
        L = v * np.sqrt(np.clip(w, 0.0, None))
        z = np.asarray(jax.random.normal(key, (n, len(names))))
        xs = x0[None, :] + z @ L.T
        batched = jnp.asarray(xs)
        sample = _Sample(fn, names, entry, problem[3])
    else:
        disp = Dispersions(dispersions)
        if std is not None or covariance is not None:
            raise ValueError("give dispersions or std/covariance, not both")
        if parameters is not None and tuple(parameters) != disp.names:
            raise ValueError(
                f"parameters {tuple(parameters)} differ from the dispersions' inputs "
                f"{disp.names}; leave parameters out with dispersions"
            )
        disp.check(problem)
        sample = _DispersedSample(fn, disp, entry, problem[3])
        batched = None
    if until is not None:
        if out is not None:
            raise ValueError("until= runs in memory by rounds; it does not take out=")
        if until.output not in fn.names:
            raise ValueError(f"until.output must be one of {fn.names}; got {until.output!r}")
    stream = {} if out is None else dict(out=out, resume=resume, chunk_size=chunk_size)
    if guidance is not None:
        first_pass_steps = None  # a guided flight's cycles are fixed: no step budget

    def run(lo: int, hi: int):
        xb = batched if batched is not None else disp.draw(key, np.arange(lo, hi))
        res = sweep(
            planet, vehicle, xb, in_axes=(None, None, 0), fn=sample,
            batch_size=batch_size, chunks_per_call=1, devices=devices,
            first_pass_steps=first_pass_steps, progress=progress, **stream,
        )  # fmt: skip
        if out is not None:
            res = res.load()  # raises, naming them, if chunks failed
        values, ok_solve, _ = (np.asarray(a) for a in res.outputs)
        return values, ok_solve, res.two_pass, xb

    history, converged = None, None
    if until is None:
        values, ok_solve, two_pass, xb = run(0, n)
        draws = [xb]
    else:
        history, converged, parts, draws, two_pass, done = [], False, [], [], None, 0
        col = fn.names.index(until.output)
        while done < n and not converged:
            hi = min(n, done + until.batch)
            v_round, ok_round, _, xb = run(done, hi)
            parts.append((v_round, ok_round))
            draws.append(xb)  # the round's draws, made once
            done = hi
            v = np.concatenate([p[0] for p in parts])
            ok_ = np.concatenate([p[1] for p in parts]) & np.all(np.isfinite(v), axis=1)
            est, lo, hi_, converged = until.check(v[ok_, col])
            history.append((done, est, lo, hi_))
        values = np.concatenate([p[0] for p in parts])
        ok_solve = np.concatenate([p[1] for p in parts])
        history = tuple(history)
    if dispersions is None:
        xs_out, names_out = xs, names
    else:
        merged = {k: np.concatenate([np.asarray(d[k]) for d in draws]) for k in disp.names}
        names_out, xs_out = _sample_table(disp, problem, merged)
    ok = ok_solve & np.all(np.isfinite(values), axis=1)
    vals = values[ok]
    if vals.shape[0] < 2:
        raise ValueError("fewer than two samples ended normally; check the dispersions")
    return MonteCarloResult(
        samples=xs_out,
        values=np.where(ok[:, None], values, np.nan),
        ok=ok,
        mean=vals.mean(axis=0),
        std=vals.std(axis=0, ddof=1),
        covariance=np.atleast_2d(np.cov(vals, rowvar=False)),
        percentiles={float(q): np.percentile(vals, q, axis=0) for q in percentiles},
        output_names=fn.names,
        parameter_names=names_out,
        two_pass=two_pass,
        convergence=history,
        converged=converged,
    )


def _sample_table(disp: Dispersions, problem, draws) -> tuple[tuple[str, ...], np.ndarray]:
    """The dispersed inputs' values per sample (a profile's log-factors as they are)."""
    names, table = disp.columns(draws)
    table = table.copy()
    for name, dist in zip(disp.names, disp.distributions, strict=True):
        if isinstance(dist, DensityProfile):
            continue
        k = names.index(name)
        x0 = float(get_parameter(problem, name))
        table[:, k] = dist.apply(x0, table[:, k])
    return names, table


class _Budget(eqx.Module):
    """A sample function's step budget (:class:`~jaxentry.studies._stragglers.StepBudget`),
    so that the sweep runs it in two passes (samples that reach a small step budget re-run
    with the full one)."""

    fn: eqx.AbstractVar[_Outputs]

    @property
    def max_steps(self) -> int:
        return self.fn.options.max_steps

    def with_max_steps(self, max_steps: int):
        return OptionsBudget(self, ("fn", "options")).with_max_steps(max_steps)

    def over_budget(self, outputs) -> np.ndarray:
        return np.asarray(outputs[2], bool)


class _Sample(_Budget):
    """One Gaussian sample: ``(planet, vehicle, x) -> fn.evaluate`` at the drawn ``x``."""

    fn: _Outputs
    names: tuple[str, ...] = eqx.field(static=True)
    entry: EntryState | EntryState3D
    bank: AbstractSchedule | None = None

    def __call__(self, planet, vehicle, x):
        problem = (planet, vehicle, self.entry, self.bank)
        return self.fn.evaluate(*set_parameters(problem, self.names, x))


class _DispersedSample(_Budget):
    """One sample of declared dispersions: ``(planet, vehicle, draws) -> fn.evaluate`` of
    the problem dispersed by ``draws`` (name -> perturbation)."""

    fn: _Outputs
    dispersions: Dispersions
    entry: EntryState | EntryState3D
    bank: AbstractSchedule | None = None

    def __call__(self, planet, vehicle, draws):
        problem = self.dispersions.apply((planet, vehicle, self.entry, self.bank), draws)
        return self.fn.evaluate(*problem)
