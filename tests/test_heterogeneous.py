"""Heterogeneous (random) batches: the two-pass sweep (``first_pass_steps``).

A first pass with a small per-segment step budget, then the elements that ended it at the
budget re-run from scratch with the full one in compact chunks (``_stragglers``):

(a) the outputs equal a one-pass full-budget sweep's bit for bit, every field, NaN-aware;
    every status is a real one with a message, and a normal status has finite outputs;
(b) the work is bounded and counted: the re-run elements are exactly those the first
    pass's budget stopped, and the full-budget lanes are those elements in whole chunks
    (each in its first-pass lane), a small fraction of the batch;
(c) a Monte Carlo of random dispersions completes with every sample's status reported,
    equal to its one-pass run.

Small settings (short time limit, a 2,048-step budget, loose tolerances, chunks of 16) keep
it quick; the random batch mixes plausible entries with a few extreme ones (1,000 km/s,
area over mass 1,000 m^2/kg) that run the whole budget. Seeded.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest

import jaxentry as je
from jaxentry.solvers._metrics_result import PRESSURE_FIELDS
from jaxentry.studies._stragglers import (
    BUDGET_STATUSES,
    DEFAULT_FIRST_PASS_STEPS,
    lane_layout,
    run_passes,
)

EARTH = je.planets.EARTH
SEED = 20250105
N, BATCH, CHUNKS = 192, 16, 2
FIRST = 384  # first-pass budget of the tests: ~4 % of the batch needs more
# on the diffrax path, whose per-segment budget these settings are tuned for (the fast
# kernel's whole-flight budget, max_steps * (max_events + 1), lets the extremes finish)
OPTS = dict(rtol=1e-8, atol=1e-10, max_steps=2048, max_events=4, kernel="diffrax")
MAX_TIME = 3000.0
MC_FIRST = 256  # the Monte Carlo's first-pass budget
# extremes that take many steps or fail: (speed [m/s], area over mass [m^2/kg], altitude
# [m], flight-path angle [deg])
EXTREME = [
    (1e6, 1e3, 150e3, -5.0), (1e6, 1e-9, 90e3, -17.0), (2e4, 0.01, 150e3, -17.0),
    (9e3, 0.01, 90e3, -5.0), (9e3, 0.01, 150e3, -17.0), (9e3, 1e3, 150e3, -17.0),
]  # fmt: skip


def _batch(seed=SEED, n=N):
    rng = np.random.default_rng(seed)
    h = rng.uniform(60e3, 200e3, n)
    v = rng.uniform(2e3, 12e3, n)
    g = rng.uniform(-15.0, 2.0, n)
    ld = rng.uniform(-1.0, 1.0, n)
    am = 10 ** rng.uniform(-3.0, np.log10(0.05), n)
    where = rng.choice(n, len(EXTREME), replace=False)
    for i, (speed, a, alt, angle) in zip(where, EXTREME, strict=True):
        v[i], am[i], h[i], g[i] = speed, a, alt, angle
    veh = je.Vehicle(am, je.aero.Constant(ld, np.ones(n)), nose_radius=rng.uniform(0.1, 3.0, n))
    return veh, je.EntryState(h, v, np.deg2rad(g))


def _sweep(veh, entry, first_pass_steps, **kw):
    kw = dict(OPTS, **kw)
    return je.sweep(
        EARTH, veh, entry, in_axes=(None, 0, 0), batch_size=BATCH, chunks_per_call=CHUNKS,
        max_time=MAX_TIME, first_pass_steps=first_pass_steps, **kw,
    )  # fmt: skip


def _fields(out):
    return {f.name: np.asarray(getattr(out, f.name)) for f in dataclasses.fields(out)}


def _assert_identical(a, b):
    fa, fb = _fields(a), _fields(b)
    for name, u in fa.items():
        v = fb[name]
        assert u.dtype == v.dtype and u.shape == v.shape, name
        same = (u == v) | (np.isnan(u) & np.isnan(v)) if u.dtype.kind == "f" else u == v
        assert same.all(), f"{name} differs at {np.flatnonzero(~same)}"


@pytest.fixture(scope="module")
def runs():
    veh, entry = _batch()
    one = _sweep(veh, entry, None)  # the reference: one pass, the full budget
    two = _sweep(veh, entry, FIRST)
    # one pass at the first pass's budget: the same compiled program as the first pass
    budget = _sweep(veh, entry, None, max_steps=FIRST)
    return one, two, budget


@pytest.mark.slow
def test_two_pass_equals_one_full_pass_bit_for_bit(runs):
    one, two, _ = runs
    assert one.two_pass is None and two.two_pass is not None
    _assert_identical(one.outputs, two.outputs)
    out = two.outputs
    st = np.asarray(out.status)
    codes = {int(s) for s in je.Status}
    assert set(st.tolist()) <= codes, "every status is a Status"
    msgs = je.status_message(st)
    assert len(msgs) == N and all(isinstance(m, str) and m for m in msgs)
    ok = np.asarray(out.ok)
    heating, bound = np.asarray(out.heating), np.asarray(out.exit_bound)
    for name, val in _fields(out).items():
        if val.dtype.kind != "f":
            continue
        fine = np.isfinite(val)
        if name.startswith("peak_heat") or name == "heat_load":
            fine |= ~heating
        if name in ("capture_margin", "exit_apoapsis_altitude"):
            fine |= (val == np.inf) & ~bound
        if name in PRESSURE_FIELDS:
            fine |= ~np.asarray(out.pressure_peaks)
        assert np.all(fine[ok]), f"{name} not finite on a normal status"
        assert np.all(np.isnan(val[~ok])), f"{name} not NaN on a failed status"
    # the batch is heterogeneous: mostly normal ends, and some failures
    assert 0.8 < ok.mean() < 1.0


@pytest.mark.slow
def test_two_pass_work_is_counted_and_bounded(runs):
    one, two, budget = runs
    tp = two.two_pass
    assert (tp.first_pass_steps, tp.max_steps, tp.n) == (FIRST, OPTS["max_steps"], N)
    # re-run: exactly the elements that the first pass's budget stopped
    stopped = np.flatnonzero(np.isin(budget.outputs.status, BUDGET_STATUSES))
    np.testing.assert_array_equal(tp.rerun, stopped)
    # ... which include every element that the full budget stops too
    full_stopped = np.flatnonzero(np.isin(one.outputs.status, BUDGET_STATUSES))
    assert np.isin(full_stopped, tp.rerun).all()
    # the full-budget lanes: the re-run elements, each in its first-pass lane, in whole
    # chunks (one device: calls of one chunk)
    per_lane = np.bincount(tp.rerun % BATCH, minlength=BATCH)
    assert tp.rerun_lanes == BATCH * per_lane.max()
    assert tp.rerun_lanes >= BATCH * -(-tp.n_rerun // BATCH)
    # a small fraction of the batch runs with the full budget (one pass: all N lanes),
    # and most of it ends normally there
    assert 0 < tp.n_rerun <= 0.1 * N and tp.rerun_lanes <= N // 4
    assert np.asarray(two.outputs.ok)[tp.rerun].sum() >= 3


def test_lane_layout_keeps_lanes_and_pads_within_the_chunk():
    rerun = np.array([3, 5, 11, 13, 21, 40, 46])
    gather, slot = lane_layout(rerun, 8)
    assert gather.size == 8 * 3  # lane 5 holds three re-run elements: 5, 13, 21
    np.testing.assert_array_equal(gather[slot], rerun)
    np.testing.assert_array_equal(slot % 8, rerun % 8)
    chunks = gather.reshape(3, 8)
    for k, row in enumerate(chunks):
        real = set(rerun[slot // 8 == k].tolist())
        assert set(row.tolist()) == real  # padding repeats an element of its own chunk
    g0, s0 = lane_layout(np.array([], int), 8)
    assert g0.size == 0 and s0.size == 0


def test_first_pass_steps_checked_and_one_pass_when_it_does_not_apply():
    veh, entry = _batch(n=16)
    for bad in (0, 15, 2.5, True, "auto"):
        with pytest.raises(ValueError, match="first_pass_steps"):
            _sweep(veh, entry, bad)  # raises before anything compiles
    assert DEFAULT_FIRST_PASS_STEPS >= 16

    # a plain function has no step budget: a single pass
    def fn(planet, vehicle, e):
        return e.speed * 2.0

    r = je.sweep(EARTH, veh, entry, in_axes=(None, 0, 0), fn=fn, batch_size=BATCH)
    assert r.two_pass is None
    np.testing.assert_array_equal(r.outputs, np.asarray(entry.speed) * 2.0)


class _Budgeted:
    """A stand-in per-element function: element x needs x steps; over budget -> -1."""

    def __init__(self, max_steps):
        self.max_steps = max_steps

    def with_max_steps(self, k):
        return _Budgeted(k)

    def over_budget(self, out):
        return out == -1


def test_run_passes_reruns_what_the_budget_stopped_and_writes_back():
    steps = np.array([5, 300, 7, 40, 900, 3, 2, 500, 1, 2, 3, 4], float)  # steps needed
    calls = []
    full = _Budgeted(1000)

    def run(fn, part, m, compact):
        calls.append((fn.max_steps, m, compact))
        out = np.where(part <= fn.max_steps, part * 10.0, -1.0)
        return [out], jax.tree_util.tree_structure(out), -(-m // 4) * 4

    leaves, _, tp = run_passes(run, full, full, steps, steps.size, 1000, 4)
    assert tp is None and calls == [(1000, 12, False)]  # budget >= full: one pass
    calls.clear()
    leaves, _, tp = run_passes(run, full, full, steps, steps.size, 100, 4)
    np.testing.assert_array_equal(leaves[0], steps * 10.0)  # as one full pass
    np.testing.assert_array_equal(tp.rerun, [1, 4, 7])
    # lanes 1, 0, 3 of chunks of 4: one chunk of 4 lanes holds them all
    assert calls == [(100, 12, False), (1000, 4, True)] and tp.rerun_lanes == 4
    leaves, _, tp = run_passes(run, full, None, steps, steps.size, 100, 4)
    assert tp is None  # no budget protocol: one pass


@pytest.mark.slow
def test_monte_carlo_of_random_dispersions_completes_with_every_status():
    entry = je.EntryState.from_degrees(120e3, 7.5e3, -5.0)
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=0.5)
    kw = dict(
        parameters=["entry.speed", "entry.flight_path_angle", "vehicle.area_over_mass",
                    "vehicle.aero.lift"],
        outputs=["peak_load_factor", "downrange", "final_speed"],
        n=96, std=[1500.0, np.deg2rad(3.0), 0.002, 0.3], batch_size=BATCH, **OPTS,
    )  # fmt: skip
    key = jax.random.PRNGKey(SEED)
    mc = je.monte_carlo(EARTH, vehicle, entry, key, first_pass_steps=MC_FIRST, **kw)
    ref = je.monte_carlo(EARTH, vehicle, entry, key, first_pass_steps=None, **kw)
    assert ref.two_pass is None and mc.two_pass is not None
    assert 0 < mc.two_pass.n_rerun < kw["n"] // 2  # some samples needed the full budget
    assert mc.ok.shape == (kw["n"],) and mc.ok.dtype == bool
    assert mc.ok.all(), f"samples not ok: {np.flatnonzero(~mc.ok)}"
    assert np.isfinite(mc.values).all()
    np.testing.assert_array_equal(mc.values, ref.values)
    np.testing.assert_array_equal(mc.mean, ref.mean)
