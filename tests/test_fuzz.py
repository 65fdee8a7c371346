"""Seeded fuzz of the reliability promise (README, "no result is a silent NaN").

1. Concrete bad input raises ``ValueError`` naming the argument and its range, before any
   solver is traced.
2. Traced bad input gives that element a non-success status and leaves the other elements
   of the batch unchanged.
3. A success status means finite outputs (modulo the two flagged exceptions of
   :class:`jaxentry.Metrics`: heat outputs without heating, an unbound exit orbit).
4. Each way a flight ends has its own outcome (``IN_FLIGHT``/``FLYBY`` at the time limit).
5. Sweeps keep the same promise.

One compiled, batched call per entry point (``lax.map`` of ``vmap`` chunks over a few
thousand drawn elements), with a short ``max_time`` and a modest ``max_steps`` so that
hostile elements stop early. Every draw comes from ``numpy.random.default_rng(SEED)``.
"""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.solvers._metrics_result import PRESSURE_FIELDS

SEED = 20240611
EARTH = je.planets.EARTH
# Solver settings of the fuzz: a short time limit and a modest step budget so that hostile
# elements stop early; looser tolerances than the defaults (the promise holds for any).
MAX_TIME = 3000.0  # s: long enough for most plausible entries to end, short for the rest
OPTS = dict(max_steps=2048, rtol=1e-8, atol=1e-10)
METRICS_OPTS = dict(OPTS, max_events=4)
BATCH = 32  # lax.map chunk (vmapped together); a slow element holds up only its chunk
N_METRICS, N_METRICS_ALONE = 1536, 512  # drawn elements + valid copies run apart (sec. 2)
N_EXACT, N_EXACT_ALONE = 768, 256
N_SWEEP = 256
ALTS = np.array([60e3, 30e3])  # solve_exact outputs

HEAT_FIELDS = (
    "peak_heat_rate",
    "peak_heat_rate_altitude",
    "peak_heat_rate_speed",
    "peak_heat_rate_time",
    "heat_load",
)
UNBOUND_FIELDS = ("capture_margin", "exit_apoapsis_altitude")
LEAVES = ("area_over_mass", "nose_radius", "lift", "drag", "altitude", "speed", "angle")

# The spec's flyby example (section 4): hyperbolic, periapsis ~91,000 km, never enters.
FLYBY = dict(
    area_over_mass=0.01,
    nose_radius=1.0,
    lift=0.3,
    drag=1.0,
    altitude=100e6,
    speed=5000.0,
    angle=-0.5,
)

# ------------------------------------------------------------------------------------------
# draws


def _plausible(rng, n):
    return dict(
        area_over_mass=10 ** rng.uniform(-3, np.log10(0.05), n),
        nose_radius=rng.uniform(0.1, 3.0, n),
        lift=rng.uniform(-0.5, 0.5, n),
        drag=rng.uniform(0.5, 2.0, n),
        altitude=rng.uniform(80e3, 200e3, n),
        speed=rng.uniform(3e3, 12e3, n),
        angle=np.deg2rad(rng.uniform(-30.0, -0.5, n)),
    )


# extremes: finite, in range (the spec's list, plus a few cheap neighbours)
_EXTREME = dict(
    area_over_mass=[1e-9, 1e3],
    nose_radius=[1e-6, 1e3],
    lift=[-2.0, 2.0, 0.0],
    drag=[0.0, 1e-6, 20.0],
    altitude=[0.0, 1e9, 5e5],
    speed=[1e-6, 1e6, 20e3],
    angle=[-np.pi / 2, np.pi / 2, 0.0],
)
# hostile: NaN, +-inf, 0 and negative (out of range) values
_HOSTILE = dict(
    area_over_mass=[np.nan, np.inf, -np.inf, 0.0, -0.01],
    nose_radius=[np.nan, np.inf, -np.inf, 0.0, -0.5],
    lift=[np.nan, np.inf, -np.inf],
    drag=[np.nan, np.inf, -np.inf, -1.0],
    altitude=[np.nan, np.inf, -np.inf, -1.0, -100e3],
    speed=[np.nan, np.inf, -np.inf, 0.0, -7e3],
    angle=[np.nan, np.inf, -np.inf, np.pi / 2 + 1e-3, -np.pi / 2 - 1e-3, -4.0],
)


def draw(seed, n, p_extreme=0.05, p_hostile=0.04, with_flyby=False):
    """A mix: each leaf is plausible, or (independently per leaf) extreme or hostile."""
    rng = np.random.default_rng(seed)
    x = _plausible(rng, n)
    kind = np.zeros(n, int)  # 0 plausible, 1 some extreme leaf, 2 some hostile leaf
    for name in LEAVES:
        u = rng.uniform(size=n)
        ext = u < p_extreme
        hos = (u >= p_extreme) & (u < p_extreme + p_hostile)
        x[name] = np.where(ext, rng.choice(_EXTREME[name], n), x[name])
        x[name] = np.where(hos, rng.choice(_HOSTILE[name], n), x[name])
        kind = np.maximum(kind, np.where(hos, 2, np.where(ext, 1, 0)))
    if with_flyby:
        for name in LEAVES:
            x[name][0] = FLYBY[name]
        kind[0] = 1
    return x, kind


def spec_valid(x, nose=True):
    """Inputs the spec calls valid (section 1's ranges), element-wise."""
    ok = np.isfinite(x["speed"]) & (x["speed"] > 0)
    ok &= np.isfinite(x["altitude"]) & (x["altitude"] >= 0)
    ok &= np.isfinite(x["angle"]) & (np.abs(x["angle"]) <= np.pi / 2)
    ok &= np.isfinite(x["area_over_mass"]) & (x["area_over_mass"] > 0)
    if nose:
        ok &= np.isfinite(x["nose_radius"]) & (x["nose_radius"] > 0)
    return ok


def _as_batch(x):
    return tuple(jnp.asarray(x[k]) for k in LEAVES)


def _status_name(s):
    try:
        return je.Status(int(s)).name
    except ValueError:
        return f"<unknown status {int(s)}>"


def _outcome_name(o):
    try:
        return je.Outcome(int(o)).name
    except ValueError:
        return f"<unknown outcome {int(o)}>"


def report(bad, x, out, fields=(), k=5):
    """The first ``k`` offending elements: index, inputs, status and the named fields."""
    idx = np.flatnonzero(bad)
    lines = [f"{idx.size} offending element(s); first {min(k, idx.size)}:"]
    for i in idx[:k]:
        inp = ", ".join(f"{n}={x[n][i]!r}" for n in LEAVES if n in x)
        st = _status_name(out.status[i])
        extra = ""
        if hasattr(out, "outcome"):
            extra = f" outcome={_outcome_name(out.outcome[i])}"
        vals = ", ".join(f"{f}={np.asarray(getattr(out, f))[i]!r}" for f in fields)
        lines.append(f"  [{i}] {inp} -> status={st}{extra} {vals}")
    return "\n".join(lines)


def _float_fields(out):
    return [
        f.name
        for f in dataclasses.fields(out)
        if np.issubdtype(np.asarray(getattr(out, f.name)).dtype, np.floating)
    ]


def _np(tree):
    return jax.tree_util.tree_map(np.asarray, jax.device_get(tree))


# ------------------------------------------------------------------------------------------
# compiled batched calls (one per entry point, built once)


def _metrics_one(a, rn, cl, cd, h, v, g):
    vehicle = je.Vehicle(a, je.aero.Constant(cl, cd), nose_radius=rn)
    entry = je.EntryState(h, v, g)
    return je.metrics(EARTH, vehicle, entry, max_time=MAX_TIME, **METRICS_OPTS)


def _exact_one(a, rn, cl, cd, h, v, g):
    vehicle = je.Vehicle(a, je.aero.Constant(cl, cd), nose_radius=rn)
    entry = je.EntryState(h, v, g)
    return je.solve_exact(EARTH, vehicle, entry, altitudes=ALTS, max_time=MAX_TIME, **OPTS)


@jax.jit
def metrics_batch(xs):
    return jax.lax.map(lambda r: _metrics_one(*r), xs, batch_size=BATCH)


@jax.jit
def exact_batch(xs):
    return jax.lax.map(lambda r: _exact_one(*r), xs, batch_size=BATCH)


def _with_valid_copies(x, kind, n_alone):
    """Append copies of the first ``n_alone`` plausible elements, in chunks of their own.

    The copies fill whole ``lax.map`` chunks after the drawn (mixed) ones, so each is
    solved again with only valid neighbours, in the same compiled call (section 2).
    """
    assert x["speed"].size % BATCH == 0 and n_alone % BATCH == 0
    idx = np.flatnonzero(kind == 0)[:n_alone]
    assert idx.size == n_alone, "too few plausible draws"
    return {k: np.concatenate([v, v[idx]]) for k, v in x.items()}, idx


def _run(fn, x, kind, n_alone, label):
    """One batched call over the draws and their valid copies; split into the two parts."""
    n = x["speed"].size
    xx, idx = _with_valid_copies(x, kind, n_alone)
    t0 = time.perf_counter()
    out = _np(fn(_as_batch(xx)))
    seconds = time.perf_counter() - t0
    print(f"\n{label}: {n} + {n_alone} elements, {seconds:.1f} s (compilation included)")
    mixed = jax.tree_util.tree_map(lambda a: a[:n], out)
    alone = jax.tree_util.tree_map(lambda a: a[n:], out)
    return x, kind, mixed, (idx, alone)


@pytest.fixture(scope="module")
def metrics_run():
    x, kind = draw(SEED, N_METRICS, with_flyby=True)
    return _run(metrics_batch, x, kind, N_METRICS_ALONE, "metrics fuzz")


@pytest.fixture(scope="module")
def exact_run():
    x, kind = draw(SEED + 1, N_EXACT)
    return _run(exact_batch, x, kind, N_EXACT_ALONE, "solve_exact fuzz")


def _check_metrics_finite(x, m, *, expect_heating):
    """Section 3 for a batch of Metrics; returns a list of failure messages."""
    errors = []
    ok = np.asarray(m.ok)
    heating = getattr(m, "heating", None)
    exit_bound = getattr(m, "exit_bound", None)
    if heating is None:
        errors.append("Metrics has no bool field 'heating' (heat NaNs are not flagged)")
        heating = np.ones_like(ok)
    if exit_bound is None:
        errors.append("Metrics has no bool field 'exit_bound' (+inf margins are not flagged)")
        exit_bound = np.ones_like(ok)
    heating, exit_bound = np.asarray(heating, bool), np.asarray(exit_bound, bool)
    for name in _float_fields(m):
        val = np.asarray(getattr(m, name))
        fine = np.isfinite(val)
        if name in HEAT_FIELDS:
            fine |= np.isnan(val) & ~heating
        if name in UNBOUND_FIELDS:
            fine |= (val == np.inf) & ~exit_bound
        if name in PRESSURE_FIELDS:  # the fast kernel's: NaN and flagged on the diffrax path
            fine |= np.isnan(val) & ~np.asarray(getattr(m, "pressure_peaks", ok), bool)
        bad = ok & ~fine
        if bad.any():
            errors.append(f"{name} not finite on a success status: " + report(bad, x, m, [name]))
    if expect_heating is not None:
        bad = ok & (heating != expect_heating)
        if bad.any():
            errors.append(
                f"heating should be {expect_heating} on these successes: "
                + report(bad, x, m, ["peak_heat_rate"])
            )
    # exit_bound is the sign of the final orbit's energy
    energy = np.asarray(m.exit_energy)
    bad = ok & np.isfinite(energy) & (exit_bound != (energy < 0))
    if bad.any():
        errors.append(
            "exit_bound disagrees with the sign of exit_energy: "
            + report(bad, x, m, ["exit_energy", "exit_apoapsis_altitude"])
        )
    return errors


# ------------------------------------------------------------------------------------------
# 1. concrete bad input


class _SolverReached(Exception):
    """Raised by the aero model if a solver is traced: no ValueError came first."""


def _tripwire(condition, params):
    raise _SolverReached("the solver was traced: no ValueError was raised before it")


TRIP = je.aero.FromCallable(_tripwire)
GOOD_ENTRY = dict(altitude=120e3, speed=7.5e3, flight_path_angle=-0.1)


def _metrics_call(entry=None, area_over_mass=0.01, nose_radius=0.5, **kw):
    e = dict(GOOD_ENTRY, **(entry or {}))
    vehicle = je.Vehicle(area_over_mass, TRIP, nose_radius=nose_radius)
    return je.metrics(EARTH, vehicle, je.EntryState(**e), max_steps=64, **kw)


def _exact_call(entry=None, area_over_mass=0.01, nose_radius=0.5, **kw):
    e = dict(GOOD_ENTRY, **(entry or {}))
    vehicle = je.Vehicle(area_over_mass, TRIP, nose_radius=nose_radius)
    kw.setdefault("altitudes", np.array([60e3]))
    return je.solve_exact(EARTH, vehicle, je.EntryState(**e), max_steps=64, **kw)


_NAN, _INF = np.nan, np.inf
BAD_CONCRETE = [
    # (argument name the message must contain, call)
    ("speed", lambda: _metrics_call(entry=dict(speed=0.0))),
    ("speed", lambda: _metrics_call(entry=dict(speed=-1.0))),
    ("speed", lambda: _metrics_call(entry=dict(speed=_NAN))),
    ("speed", lambda: _metrics_call(entry=dict(speed=_INF))),
    ("altitude", lambda: _metrics_call(entry=dict(altitude=-1.0))),
    ("altitude", lambda: _metrics_call(entry=dict(altitude=_NAN))),
    ("altitude", lambda: _metrics_call(entry=dict(altitude=_INF))),
    ("flight_path_angle", lambda: _metrics_call(entry=dict(flight_path_angle=2.0))),
    ("flight_path_angle", lambda: _metrics_call(entry=dict(flight_path_angle=-_INF))),
    ("flight_path_angle", lambda: _metrics_call(entry=dict(flight_path_angle=_NAN))),
    ("area_over_mass", lambda: _metrics_call(area_over_mass=0.0)),
    ("area_over_mass", lambda: _metrics_call(area_over_mass=-1.0)),
    ("area_over_mass", lambda: _metrics_call(area_over_mass=_NAN)),
    ("area_over_mass", lambda: _metrics_call(area_over_mass=_INF)),
    ("nose_radius", lambda: _metrics_call(nose_radius=0.0)),
    ("nose_radius", lambda: _metrics_call(nose_radius=-0.5)),
    ("nose_radius", lambda: _metrics_call(nose_radius=_NAN)),
    ("nose_radius", lambda: _metrics_call(nose_radius=_INF)),
    ("floor_altitude", lambda: _metrics_call(floor_altitude=-1.0)),
    ("floor_altitude", lambda: _metrics_call(floor_altitude=_NAN)),
    ("max_time", lambda: _metrics_call(max_time=0.0)),
    ("max_time", lambda: _metrics_call(max_time=-10.0)),
    ("max_time", lambda: _metrics_call(max_time=_NAN)),
    ("min_speed", lambda: _metrics_call(min_speed=-1.0)),
    ("min_speed", lambda: _metrics_call(min_speed=_NAN)),
    ("interface_altitude", lambda: _metrics_call(interface_altitude=-1.0)),
    ("interface_altitude", lambda: _metrics_call(interface_altitude=_NAN)),
    ("exit_altitude", lambda: _metrics_call(exit_altitude=-1.0)),
    ("exit_altitude", lambda: _metrics_call(exit_altitude=_NAN)),
    ("speed", lambda: _exact_call(entry=dict(speed=0.0))),
    ("area_over_mass", lambda: _exact_call(area_over_mass=-1.0)),
    ("floor_altitude", lambda: _exact_call(floor_altitude=-1.0)),
    ("max_time", lambda: _exact_call(max_time=-1.0)),
    ("min_speed", lambda: _exact_call(min_speed=-1.0)),
    ("altitudes", lambda: _exact_call(altitudes=np.array([60e3, _NAN]))),
    ("altitudes", lambda: _exact_call(altitudes=np.array([30e3, 60e3]))),
    ("altitudes", lambda: _exact_call(altitudes=np.array([200e3]))),
    ("altitudes", lambda: _exact_call(altitudes=np.array([]))),
]
_RANGE_WORDS = (">", "<", "[", "(", "finite", "descending", "increasing", "positive")


@pytest.mark.parametrize(
    "name, call", BAD_CONCRETE, ids=[f"{i}-{n}" for i, (n, _) in enumerate(BAD_CONCRETE)]
)
def test_concrete_bad_input_raises_naming_the_argument(name, call):
    try:
        call()
    except ValueError as err:
        msg = str(err)
        assert name in msg, f"ValueError does not name {name!r}: {msg!r}"
        assert any(w in msg for w in _RANGE_WORDS), f"no allowed range in: {msg!r}"
    except _SolverReached:
        pytest.fail(f"no ValueError for bad {name!r}: the call went on to trace the solver")
    else:  # pragma: no cover - the tripwire fires first
        pytest.fail(f"no ValueError for bad {name!r}")


def test_tripwire_fires_on_good_input():
    """The good baseline of the list above reaches the solver (so the checks are real)."""
    with pytest.raises(_SolverReached):
        _metrics_call()
    with pytest.raises(_SolverReached):
        _exact_call()


# ------------------------------------------------------------------------------------------
# 2. traced bad input: per-element status, the others unchanged


@pytest.mark.slow
def test_metrics_invalid_traced_inputs_fail_alone(metrics_run):
    x, kind, m, _ = metrics_run
    valid = spec_valid(x)
    ok = np.asarray(m.ok)
    bad = ~valid & ok
    assert not bad.any(), "invalid inputs with a success status:\n" + report(
        bad, x, m, ["peak_heat_rate", "final_speed"]
    )


# absolute tolerances: 1e-12 of the problem's own scales (an altitude at the floor is ~0 m)
_R, _T, _VC = float(EARTH.radius), float(EARTH.time_scale), float(EARTH.circular_speed)
_SCALES = (
    ("energy", _VC**2),
    ("time", _T),
    ("speed", _VC),
    ("angle", 1.0),
    ("altitude", _R),
    ("downrange", _R),
    ("margin", _R),
)


def _atol(name):
    return next((1e-12 * s for key, s in _SCALES if key in name), 0.0)


def _assert_same(mixed, alone, idx, x, label):
    errors = []
    for f in dataclasses.fields(mixed):
        va = getattr(mixed, f.name)
        if va is None:
            continue
        va, vb = np.asarray(va)[idx], np.asarray(getattr(alone, f.name))
        if np.issubdtype(va.dtype, np.floating):
            same = np.isclose(va, vb, rtol=1e-12, atol=_atol(f.name), equal_nan=True)
        else:
            same = va == vb
        same = same.reshape(same.shape[0], -1).all(axis=1)
        if not same.all():
            i = np.flatnonzero(~same)[:3]
            errors.append(
                f"{f.name}: {(~same).sum()} differ, e.g. elements {idx[i]}: "
                f"{va[i].tolist()} (mixed batch) vs {vb[i].tolist()} (valid alone)"
            )
    assert not errors, f"{label}: valid elements changed by invalid neighbours:\n" + "\n".join(
        errors
    )


@pytest.mark.slow
def test_metrics_valid_elements_unchanged_by_invalid_ones(metrics_run):
    x, kind, m, (idx, alone) = metrics_run
    assert (kind[idx] == 0).all() and (kind != 0).sum() > N_METRICS // 4
    _assert_same(m, alone, idx, x, "metrics")


@pytest.mark.slow
def test_exact_valid_elements_unchanged_by_invalid_ones(exact_run):
    x, kind, tr, (idx, alone) = exact_run
    _assert_same(tr, alone, idx, x, "solve_exact")


@pytest.mark.slow
def test_exact_invalid_traced_inputs_fail_alone(exact_run):
    x, kind, tr, _ = exact_run
    valid = spec_valid(x, nose=False)
    bad = ~valid & (np.asarray(tr.status) == je.Status.REACHED)
    assert not bad.any(), "invalid inputs reported REACHED:\n" + report(bad, x, tr, ["speed"])


# ------------------------------------------------------------------------------------------
# 3. a success status means finite outputs


@pytest.mark.slow
def test_metrics_success_means_finite(metrics_run):
    x, kind, m, _ = metrics_run
    errors = _check_metrics_finite(x, m, expect_heating=None)
    # every element has a nose radius: a success with a valid one must have heating on
    ok = np.asarray(m.ok)
    heating = np.asarray(getattr(m, "heating", np.ones_like(ok)), bool)
    bad = ok & spec_valid(x) & ~heating
    if bad.any():
        errors.append("heating False with a valid nose radius: " + report(bad, x, m))
    counts = {_status_name(s): int((m.status == s).sum()) for s in np.unique(m.status)}
    assert not errors, f"statuses {counts}\n" + "\n\n".join(errors)


@pytest.mark.slow
def test_metrics_failure_is_flagged(metrics_run):
    x, kind, m, _ = metrics_run
    ok = np.asarray(m.ok)
    bad = ~ok & (np.asarray(m.outcome) != je.Outcome.FAILED)
    assert not bad.any(), "failed solve without Outcome.FAILED:\n" + report(bad, x, m)
    bad = ok & (np.asarray(m.outcome) == je.Outcome.FAILED)
    assert not bad.any(), "success status with Outcome.FAILED:\n" + report(bad, x, m)
    for s in np.unique(m.status):
        msg = je.status_message(int(s))
        assert isinstance(msg, str) and msg.strip(), f"no message for status {s}"


@pytest.mark.slow
def test_exact_success_means_finite(exact_run):
    x, kind, tr, _ = exact_run
    reached_all = np.asarray(tr.status) == je.Status.REACHED
    errors = []
    for name in ("altitude", "speed", "flight_path_angle", "time", "downrange"):
        val = np.asarray(getattr(tr, name))
        bad = reached_all & ~np.isfinite(val).all(axis=-1)
        if bad.any():
            errors.append(f"{name} not finite with status REACHED: " + report(bad, x, tr, [name]))
        bad = (np.asarray(tr.reached) & ~np.isfinite(val)).any(axis=-1)
        if bad.any():
            errors.append(f"{name} not finite where reached: " + report(bad, x, tr, [name]))
    heat = np.asarray(tr.heat_integral)
    bad = reached_all & ~np.isfinite(heat).all(axis=-1)
    if bad.any():
        errors.append("heat_integral not finite with REACHED: " + report(bad, x, tr))
    for name in ("final_altitude", "final_speed", "final_flight_path_angle", "final_time"):
        bad = reached_all & ~np.isfinite(np.asarray(getattr(tr, name)))
        if bad.any():
            errors.append(f"{name} not finite with REACHED: " + report(bad, x, tr, [name]))
    bad = reached_all & ~np.asarray(tr.reached).all(axis=-1)
    if bad.any():
        errors.append("REACHED but not every point reached: " + report(bad, x, tr))
    for s in np.unique(tr.status):
        msg = je.status_message(int(s))
        assert isinstance(msg, str) and msg.strip(), f"no message for status {s}"
    assert not errors, "\n\n".join(errors)


# ------------------------------------------------------------------------------------------
# 4. outcomes


def test_outcome_enum_has_every_ending():
    names = {o.name for o in je.Outcome}
    missing = {"CAPTURED", "SKIP_REENTRY", "ESCAPED", "FAILED", "IN_FLIGHT", "FLYBY"} - names
    assert not missing, f"Outcome lacks {sorted(missing)}"


@pytest.mark.slow
def test_each_ending_has_its_outcome(metrics_run):
    x, kind, m, _ = metrics_run
    if not {"IN_FLIGHT", "FLYBY"} <= {o.name for o in je.Outcome}:
        pytest.fail("Outcome has no IN_FLIGHT / FLYBY")
    status, outcome = np.asarray(m.status), np.asarray(m.outcome)
    first = np.arange(status.size) == 0
    # the spec's example (element 0): a hyperbolic flyby far above the atmosphere
    assert _status_name(status[0]) == "TIME_LIMIT", report(first, x, m)
    assert _outcome_name(outcome[0]) == "FLYBY", report(first, x, m, ["capture_margin"])
    assert np.asarray(m.capture_margin)[0] > -np.inf, report(first, x, m, ["capture_margin"])
    bound = np.asarray(getattr(m, "exit_bound", np.asarray(m.exit_energy) < 0), bool)
    errors = []
    # the time limit leaves the flight undecided: in flight (bound) or a flyby (unbound)
    want = np.where(bound, je.Outcome.IN_FLIGHT, je.Outcome.FLYBY)
    bad = (status == je.Status.TIME_LIMIT) & (outcome != want)
    if bad.any():
        errors.append("TIME_LIMIT with the wrong outcome: " + report(bad, x, m, ["exit_energy"]))
    # leaving through the exit altitude: a skip (bound) or an escape (unbound)
    want = np.where(bound, je.Outcome.SKIP_REENTRY, je.Outcome.ESCAPED)
    bad = (status == je.Status.SKIPPED_OUT) & (outcome != want)
    if bad.any():
        errors.append("SKIPPED_OUT with the wrong outcome: " + report(bad, x, m, ["exit_energy"]))
    assert not errors, "\n\n".join(errors)


# ------------------------------------------------------------------------------------------
# 5. sweeps


@pytest.mark.slow
def test_sweep_success_means_finite():
    """``je.sweep`` over vehicles without a nose radius and hostile entry states."""
    x, kind = draw(SEED + 2, N_SWEEP)
    # a concrete Vehicle batch must pass the constructor's checks: only the aero and the
    # entry state carry hostile values here (the traced fuzz above covers the rest)
    am = np.where(np.isfinite(x["area_over_mass"]) & (x["area_over_mass"] > 0),
                  x["area_over_mass"], 0.01)  # fmt: skip
    x["area_over_mass"] = am
    del x["nose_radius"]
    vehicle = je.Vehicle(am, je.aero.Constant(x["lift"], x["drag"]))
    entry = je.EntryState(x["altitude"], x["speed"], x["angle"])
    res = je.sweep(
        EARTH,
        vehicle,
        entry,
        in_axes=(None, 0, 0),
        batch_size=BATCH,
        chunks_per_call=N_SWEEP // BATCH,
        max_time=MAX_TIME,
        **METRICS_OPTS,
    )
    m = res.outputs
    assert res.n == N_SWEEP
    errors = _check_metrics_finite(x, m, expect_heating=False)
    ok = np.asarray(m.ok)
    bad = ~spec_valid(x, nose=False) & ok
    if bad.any():
        errors.append("invalid inputs with a success status: " + report(bad, x, m))
    bad = ~ok & (np.asarray(m.outcome) != je.Outcome.FAILED)
    if bad.any():
        errors.append("failed solve without Outcome.FAILED: " + report(bad, x, m))
    assert ok.sum() > N_SWEEP // 3, "too few successes for the sweep to test anything"
    assert not errors, "\n\n".join(errors)
