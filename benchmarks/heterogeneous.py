"""Heterogeneous (random) batches: where the steps go, and the two-pass sweep against one pass.

Two modes, one random batch (``draw``: Earth, altitudes 60-200 km, speeds 2-12 km/s,
flight-path angles -15..+2 deg, L/D -1..1, area over mass 1e-3..0.05 m^2/kg log-uniform,
nose radius 0.1-3 m; default metrics options: rtol 1e-10, max_steps 16384, max_events 8,
max_time 20 T):

* ``python benchmarks/heterogeneous.py profile [N]`` (default N = 1024): counts the solver
  steps of every segment of every element (a ``jax.debug.callback`` on the segment solve,
  installed by this script only), joins them with the outputs, models the cost of vmapped
  chunks (a chunk's while loops run until their slowest lane stops) for one pass and for a
  first pass with a smaller step budget, and writes
  ``benchmarks/results/heterogeneous_profile.json`` and ``heterogeneous_profile.md``.
* ``python benchmarks/heterogeneous.py [N] [--budgets K1,K2] [--repeat R]`` (default
  N = 1024, the default budget, R = 2): wall and CPU time of :func:`jaxentry.sweep` on both
  batches (``draw`` and ``draw_fuzz``) with two passes (``first_pass_steps=K``) against
  ``first_pass_steps=None`` (one pass), every program compiled first, best of R interleaved
  runs, outputs compared bit for bit; writes ``benchmarks/results/heterogeneous.json``.

2 CPU cores shared with other jobs: timings are indicative.
"""

from __future__ import annotations

import inspect
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import RESULTS, write  # noqa: E402

BATCH, CHUNKS = 128, 8  # sweep defaults


def draw(seed: int, n: int):
    """(vehicle, entry, raw inputs) of a random batch (vehicle leaves batched)."""
    import jaxentry as je

    rng = np.random.default_rng(seed)
    x = dict(
        altitude=rng.uniform(60e3, 200e3, n),
        speed=rng.uniform(2e3, 12e3, n),
        angle_deg=rng.uniform(-15.0, 2.0, n),
        lift_over_drag=rng.uniform(-1.0, 1.0, n),
        area_over_mass=10 ** rng.uniform(-3.0, np.log10(0.05), n),
        nose_radius=rng.uniform(0.1, 3.0, n),
    )
    veh = je.Vehicle(
        x["area_over_mass"],
        je.aero.Constant(x["lift_over_drag"] * 1.0, np.ones(n)),
        nose_radius=x["nose_radius"],
    )
    entry = je.EntryState.from_degrees(x["altitude"], x["speed"], x["angle_deg"])
    return veh, entry, x


def draw_fuzz(seed: int, n: int):
    """The fuzz test's draws (tests/test_fuzz.py: plausible leaves, 5 % extreme per leaf),
    without its hostile (non-finite, out-of-range) values: valid inputs only."""
    import jaxentry as je

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_fuzz import draw as fuzz_draw  # noqa: PLC0415

    f, _ = fuzz_draw(seed, n, p_hostile=0.0)
    x = dict(
        altitude=f["altitude"], speed=f["speed"], angle_deg=np.rad2deg(f["angle"]),
        lift_over_drag=f["lift"] / np.where(f["drag"] > 0, f["drag"], np.nan),
        area_over_mass=f["area_over_mass"], nose_radius=f["nose_radius"],
    )  # fmt: skip
    veh = je.Vehicle(
        f["area_over_mass"], je.aero.Constant(f["lift"], f["drag"]), nose_radius=f["nose_radius"]
    )
    entry = je.EntryState(f["altitude"], f["speed"], f["angle"])
    return veh, entry, x


POPULATIONS = {"brief": draw, "fuzz": draw_fuzz}


# -- profile -------------------------------------------------------------------------------


_RECORDS: list = []


def _instrument(records: list = _RECORDS):
    """Record (entry altitude, speed, angle, area over mass, segment start t, steps,
    accepted steps) of every segment solve, per element (``jax.debug.callback`` is called
    once per vmapped lane). Wraps the ``integrate`` that the metrics' segment scan calls;
    once per process, since compiled kernels keep the callback."""
    import importlib

    import jax

    for name in ("jaxentry.solvers._flight", "jaxentry.solvers._metrics"):
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        if hasattr(mod, "integrate"):
            break
    else:
        raise RuntimeError("no metrics module with an integrate() to instrument")
    orig = mod.integrate
    if getattr(orig, "instrumented", False):
        return

    def integrate(*args, **kwargs):
        out = orig(*args, **kwargs)
        k = next(i for i, a in enumerate(args) if hasattr(a, "problem"))
        p, t0, sol = args[k].problem, args[k + 1], out[0]
        jax.debug.callback(
            lambda *a: records.append(tuple(float(np.asarray(v)) for v in a)),
            p.entry.altitude,
            p.entry.speed,
            p.entry.flight_path_angle,
            p.vehicle.area_over_mass,
            t0,
            sol.stats["num_steps"],
            sol.stats["num_accepted_steps"],
        )
        return out

    integrate.instrumented = True
    mod.integrate = integrate


def _chunk_cost(seg_steps: np.ndarray, width: int) -> int:
    """Lane-steps of vmapped chunks of ``width`` lanes: per chunk, per segment, the slowest
    lane's steps times the width (padding lanes repeat an element, as in sweep)."""
    n = seg_steps.shape[0]
    total = 0
    for lo in range(0, n, width):
        total += int(seg_steps[lo : lo + width].max(axis=0).sum()) * width
    return total


def _truncate(seg_steps: np.ndarray, budget: int):
    """Per-segment steps of a first pass with ``budget`` steps per segment, and the mask of
    elements that end MAX_STEPS there (the segment past the budget stops the flight)."""
    over = seg_steps > budget
    hit = over.any(axis=1)
    first = np.where(hit, over.argmax(axis=1), seg_steps.shape[1])
    cols = np.arange(seg_steps.shape[1])[None, :]
    trunc = np.where(cols < first[:, None], seg_steps, 0)
    trunc = np.where(cols == first[:, None], budget, trunc)
    return trunc, hit


def profile(n: int, population: str = "brief") -> None:
    import jax

    import jaxentry as je

    records = _RECORDS
    records.clear()
    _instrument()
    veh, entry, x = POPULATIONS[population](0, n)
    n = x["speed"].size
    t0 = time.perf_counter()
    kw = {}
    if "first_pass_steps" in inspect.signature(je.sweep).parameters:
        kw["first_pass_steps"] = None  # one pass: count every element's full flight
    res = je.sweep(
        je.planets.EARTH, veh, entry, in_axes=(None, 0, 0), batch_size=BATCH,
        chunks_per_call=CHUNKS, **kw,
    )  # fmt: skip
    jax.block_until_ready(res.outputs)
    seconds = time.perf_counter() - t0
    out = res.outputs
    n_seg = je.MetricsOptions().max_events + 1
    # records -> per element, per segment (in order of the segment's start time)
    gam = np.asarray(entry.flight_path_angle)
    index = {k: i for i, k in enumerate(
        zip(x["altitude"], x["speed"], gam, x["area_over_mass"], strict=True))}  # fmt: skip
    per: dict[int, list] = {}
    for alt, spd, g, am, t_start, steps, acc in records:
        i = index.get((alt, spd, g, am))
        if i is not None:
            per.setdefault(i, {})[t_start, steps] = (t_start, steps, acc)
    seg_steps = np.zeros((n, n_seg), int)
    accepted = np.zeros(n, int)
    for i, segs in per.items():
        # a lane that stopped runs zero-step segments (t1 = t0); padding duplicates dedupe
        rows = sorted(v for v in segs.values() if v[1] > 0)
        for j, (_, steps, acc) in enumerate(rows[:n_seg]):
            seg_steps[i, j] = int(steps)
            accepted[i] += int(acc)
    total = seg_steps.sum(axis=1)
    mx = seg_steps.max(axis=1)
    status = np.asarray(out.status)
    outcome = np.asarray(out.outcome)
    tof = np.asarray(out.time_of_flight)

    def name(enum, c):
        return enum(int(c)).name

    groups = {}
    for s, o in sorted(set(zip(status, outcome, strict=True))):
        m = (status == s) & (outcome == o)
        groups[f"{name(je.Status, s)}/{name(je.Outcome, o)}"] = dict(
            count=int(m.sum()),
            share_of_elements=float(m.mean()),
            share_of_steps=float(total[m].sum() / total.sum()),
            median_steps=float(np.median(total[m])),
            max_steps=int(total[m].max()),
            median_max_segment_steps=float(np.median(mx[m])),
            median_time_of_flight_s=float(np.nanmedian(tof[m])) if np.any(np.isfinite(tof[m]))
            else None,
        )  # fmt: skip
    qs = (50, 90, 95, 98, 99, 99.5, 100)
    useful = int(total.sum())
    one_pass = _chunk_cost(seg_steps, BATCH)
    budgets = []
    for k in (256, 512, 768, 1024, 1536, 2048, 4096):
        trunc, hit = _truncate(seg_steps, k)
        c1 = _chunk_cost(trunc, BATCH)
        c2 = _chunk_cost(seg_steps[hit], BATCH) if hit.any() else 0
        budgets.append(dict(
            first_pass_steps=k, max_steps_in_first_pass=int(hit.sum()),
            share=float(hit.mean()), second_pass_lanes=int(-(-hit.sum() // BATCH) * BATCH),
            pass1_lane_steps=c1, pass2_lane_steps=c2,
            modelled_speedup=one_pass / (c1 + c2),
        ))  # fmt: skip
    # the same elements, reordered (an oracle: the counts are known only after the solve)
    longest_at = seg_steps.argmax(axis=1)
    orders = dict(
        by_total_steps=np.argsort(total, kind="stable"),
        by_longest_segment_index_then_steps=np.lexsort((total, longest_at)),
    )
    # what a cheap probe pass could give: the outputs' (status, skips, time of flight)
    orders["by_status_skips_time_of_flight"] = np.lexsort((tof, np.asarray(out.n_skips), status))
    reordered = {k: _chunk_cost(seg_steps[o], BATCH) for k, o in orders.items()}
    widths = {w: _chunk_cost(seg_steps, w) for w in (1, 4, 8, 16, 32, 64, 128)}
    if os.environ.get("HETEROGENEOUS_DUMP"):
        np.savez(os.environ["HETEROGENEOUS_DUMP"] + f"_{population}.npz", seg_steps=seg_steps,
                 status=status, n_skips=np.asarray(out.n_skips), tof=tof, **x)  # fmt: skip
    slow = np.argsort(-total)[:15]
    slowest = [
        dict(
            index=int(i),
            altitude_km=float(x["altitude"][i] / 1e3),
            speed_km_s=float(x["speed"][i] / 1e3),
            angle_deg=float(x["angle_deg"][i]),
            lift_over_drag=float(x["lift_over_drag"][i]),
            area_over_mass=float(x["area_over_mass"][i]),
            status=name(je.Status, status[i]),
            outcome=name(je.Outcome, outcome[i]),
            n_skips=int(out.n_skips[i]),
            time_of_flight_s=float(tof[i]),
            min_altitude_km=float(out.min_altitude[i] / 1e3),
            segment_steps=[int(s) for s in seg_steps[i]],
            accepted=int(accepted[i]),
        )
        for i in slow
    ]
    payload = dict(
        command=f"python benchmarks/heterogeneous.py profile {n}",
        n=n,
        options="default MetricsOptions (rtol 1e-10, atol 1e-12, max_steps 16384, "
        "max_events 8), max_time 20 T, batch_size 128",
        instrumented_sweep_seconds=seconds,
        recorded_elements=len(per),
        steps_per_element={f"p{q:g}": float(np.percentile(total, q)) for q in qs},
        max_segment_steps={f"p{q:g}": float(np.percentile(mx, q)) for q in qs},
        rejected_share=float(1 - accepted.sum() / max(useful, 1)),
        by_status_outcome=groups,
        useful_lane_steps=useful,
        one_pass_lane_steps=one_pass,
        one_pass_efficiency=useful / one_pass,
        two_pass_model=budgets,
        oracle_reordered_lane_steps=reordered,
        lane_steps_by_batch_size=widths,
        slowest=slowest,
    )
    return payload


def profile_all(n: int) -> None:
    pops = {k: profile(n, k) for k in POPULATIONS}
    payload = dict(command=f"python benchmarks/heterogeneous.py profile {n}", populations=pops)
    path = write("heterogeneous_profile", payload)
    md = ["# Profile of random batches (where the steps go)", "",
          f"Command: `{payload['command']}` (writes this file and "
          "`heterogeneous_profile.json`).", ""]  # fmt: skip
    md += _findings(pops)
    md += [_markdown(k, p) for k, p in pops.items()]
    (RESULTS / "heterogeneous_profile.md").write_text("\n".join(md))
    print(f"wrote {path}")


def _findings(pops: dict) -> list[str]:
    b, f = pops["brief"], pops["fuzz"]
    full = [s for s in f["slowest"] if max(s["segment_steps"]) >= 16384]
    b_budget = {r["first_pass_steps"]: r for r in b["two_pass_model"]}
    f_budget = {r["first_pass_steps"]: r for r in f["two_pass_model"]}
    oracle = b["oracle_reordered_lane_steps"]["by_longest_segment_index_then_steps"]
    w16 = b["lane_steps_by_batch_size"]["16"]
    return [
        "## Findings",
        "",
        f"* **Plausible random entries** (`brief`): no straggler. The longest segment of any "
        f"element takes {b['max_segment_steps']['p100']:.0f} steps (p99 "
        f"{b['max_segment_steps']['p99']:.0f}); skip-outs are cheap and no flight reaches "
        "the time limit (with the default exit altitude, the entry altitude, a climb ends at "
        "once); captured flights hold "
        f"{b['by_status_outcome']['HIT_FLOOR/CAPTURED']['share_of_steps']:.0%} of the steps, "
        "in their final descent. Yet one pass does "
        f"{1 / b['one_pass_efficiency']:.0f}x the useful work (efficiency "
        f"{b['one_pass_efficiency']:.1%}): segment j of a chunk loops until its slowest "
        "lane, and the long segment falls at a different index for each flight (after 0 to "
        "8 extrema), so a chunk pays the sum over segments of the slowest lane. A step "
        "budget cannot help here (two passes at 2,048: "
        f"{b_budget[2048]['max_steps_in_first_pass']} re-runs, modelled "
        f"{b_budget[2048]['modelled_speedup']:.2f}); alignment would: an oracle sort by "
        f"the index of the longest segment needs {one_over(b, oracle):.1f}x fewer "
        f"lane-steps, chunks of 16 {one_over(b, w16):.1f}x fewer.",
        f"* **Extreme entries** (`fuzz`, the fuzz test's draws: 5 % extreme leaves): "
        f"{f['by_status_outcome'].get('NONFINITE/FAILED', {}).get('count', 0)} elements "
        "(1,000 km/s entries, area over mass 1,000 m^2/kg, a vertical 20 km/s entry) run "
        "the whole 16,384-step "
        f"budget in one segment ({len(full)} of the slowest below) and end NONFINITE (a lane "
        "stopped by max_steps while another lane of its chunk had an event; MAX_STEPS when "
        "run alone). They hold "
        f"{f['by_status_outcome'].get('NONFINITE/FAILED', {}).get('share_of_steps', 0):.0%} "
        f"of the steps, sit in every chunk, and push the efficiency to "
        f"{f['one_pass_efficiency']:.1%}. Two passes isolate them: modelled "
        f"{f_budget[1024]['modelled_speedup']:.2f}x at a first-pass budget of 1,024, "
        f"{f_budget[2048]['modelled_speedup']:.2f}x at 2,048 (measured: "
        "`heterogeneous.json`).",
        "* **Time-limit orbits** are not a cost here: the only TIME_LIMIT flights are "
        "flybys from 1e9 m (8 steps).",
        "",
    ]


def one_over(p: dict, lane_steps: int) -> float:
    return p["one_pass_lane_steps"] / lane_steps


def _markdown(population: str, p: dict) -> str:
    L = [
        f"## Population `{population}`",
        "",
        f"{p['n']} random Earth entries (`{POPULATIONS[population].__name__}` in "
        f"`benchmarks/heterogeneous.py`), instrumented sweep "
        f"{p['instrumented_sweep_seconds']:.0f} s, "
        f"{p['options']}. Steps are diffrax steps (accepted + rejected) per segment solve, "
        f"counted per element; rejected share {p['rejected_share']:.1%}.",
        "",
        "| quantile | steps per element | steps of its longest segment |",
        "|---|---|---|",
    ]
    for q in p["steps_per_element"]:
        L.append(f"| {q} | {p['steps_per_element'][q]:.0f} | {p['max_segment_steps'][q]:.0f} |")
    L += ["", "| status/outcome | elements | share of steps | median steps | max steps | "
          "median longest segment | median time of flight [s] |",
          "|---|---|---|---|---|---|---|"]  # fmt: skip
    for k, g in p["by_status_outcome"].items():
        tof = "-" if g["median_time_of_flight_s"] is None else f"{g['median_time_of_flight_s']:.0f}"
        L.append(
            f"| {k} | {g['count']} | {g['share_of_steps']:.1%} | {g['median_steps']:.0f} | "
            f"{g['max_steps']} | {g['median_max_segment_steps']:.0f} | {tof} |"
        )
    L += [
        "",
        f"Cost model of vmapped chunks of {BATCH} (each segment's while loop runs until its "
        "slowest lane stops): one pass costs "
        f"{p['one_pass_lane_steps']:,} lane-steps for {p['useful_lane_steps']:,} useful "
        f"steps (efficiency {p['one_pass_efficiency']:.1%}). Two passes (first pass with a "
        "per-segment budget, the elements that end MAX_STEPS re-run from scratch with the full "
        "budget, compacted into chunks of their own):",
        "",
        "| first_pass_steps | MAX_STEPS in pass 1 | share | pass-2 lanes | pass-1 lane-steps | "
        "pass-2 lane-steps | modelled speed-up |",
        "|---|---|---|---|---|---|---|",
    ]
    for b in p["two_pass_model"]:
        L.append(
            f"| {b['first_pass_steps']} | {b['max_steps_in_first_pass']} | {b['share']:.1%} | "
            f"{b['second_pass_lanes']} | {b['pass1_lane_steps']:,} | {b['pass2_lane_steps']:,} "
            f"| {b['modelled_speedup']:.2f} |"
        )
    one = p["one_pass_lane_steps"]
    oracle = p["oracle_reordered_lane_steps"]
    L += ["", "Oracle reorderings of the same elements (lane-steps; counts known only after "
          "the solve): " + ", ".join(f"{k}: {v:,} (speed-up {one / v:.2f})"
                                     for k, v in oracle.items())]  # fmt: skip
    widths = p["lane_steps_by_batch_size"]
    L += ["", "One pass at other batch sizes (lane-steps): " + ", ".join(
        f"{w}: {v:,} (efficiency {p['useful_lane_steps'] / v:.0%})"
        for w, v in widths.items())]  # fmt: skip
    L += ["", "Slowest elements:", "",
          "| # | h [km] | V [km/s] | gamma [deg] | L/D | A/m | status/outcome | skips | "
          "t [s] | min h [km] | steps per segment |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for s in p["slowest"]:
        L.append(
            f"| {s['index']} | {s['altitude_km']:.1f} | {s['speed_km_s']:.2f} | "
            f"{s['angle_deg']:.2f} | {s['lift_over_drag']:.2f} | {s['area_over_mass']:.4f} | "
            f"{s['status']}/{s['outcome']} | {s['n_skips']} | {s['time_of_flight_s']:.0f} | "
            f"{s['min_altitude_km']:.1f} | {' '.join(str(v) for v in s['segment_steps'])} |"
        )
    return "\n".join(L) + "\n"


# -- benchmark -----------------------------------------------------------------------------


def _compare(a, b) -> dict:
    """Fields that differ (NaN-aware, bit for bit), and whether only budget statuses do."""
    import dataclasses

    from jaxentry.studies._stragglers import BUDGET_STATUSES

    differ, flips = [], 0
    for f in dataclasses.fields(a):
        u, v = np.asarray(getattr(a, f.name)), np.asarray(getattr(b, f.name))
        same = (u == v) | (np.isnan(u) & np.isnan(v)) if u.dtype.kind == "f" else u == v
        if not same.all():
            differ.append(f.name)
            if f.name == "status":
                both = np.isin(u, BUDGET_STATUSES) & np.isin(v, BUDGET_STATUSES)
                flips = int((~same & both).sum())
                if (same | both).all():
                    differ.pop()
    return dict(identical=not differ and not flips, differ=differ, budget_status_flips=flips)


def bench(n: int, budgets: tuple[int, ...] | None = None, repeat: int = 2) -> None:
    import jax

    import jaxentry as je
    from jaxentry.studies._stragglers import DEFAULT_FIRST_PASS_STEPS

    budgets = budgets or (DEFAULT_FIRST_PASS_STEPS,)
    earth = je.planets.EARTH
    kw = dict(in_axes=(None, 0, 0), batch_size=BATCH, chunks_per_call=CHUNKS)
    pops = {k: f(0, n) for k, f in POPULATIONS.items()}

    def sweep(veh, entry, k):
        t, c = time.perf_counter(), time.process_time()
        r = je.sweep(earth, veh, entry, first_pass_steps=k, **kw)
        return r, time.perf_counter() - t, time.process_time() - c

    def best(veh, entry, ks):
        # interleaved, best of ``repeat`` per configuration (wall and CPU separately)
        out = {}
        for _ in range(repeat):
            for k in ks:
                r, wall, cpu = sweep(veh, entry, k)
                w0, c0 = out.get(k, (None, np.inf, np.inf))[1:]
                out[k] = (r, min(wall, w0), min(cpu, c0))
        return out

    def sub(idx, veh, entry):
        return jax.tree_util.tree_map(lambda a: np.asarray(a)[idx], (veh, entry))

    # compile every program first: the full-budget one (one pass), and per budget its
    # first pass and the compact second pass (on 1,000 km/s entries: the whole budget)
    veh, entry, x = pops["fuzz"]
    slow = np.flatnonzero(x["speed"] >= 1e5)[:8]
    compile_s = {"one_pass": sweep(*sub(slow[:1], veh, entry), None)[1]}
    for k in budgets:
        r, dt, _ = sweep(*sub(slow, veh, entry), k)
        assert r.two_pass is not None and r.two_pass.n_rerun >= 1, r.two_pass
        compile_s[f"two_pass_{k}"] = dt
    print("compile (+ a small run) [s]:", {k: round(v, 1) for k, v in compile_s.items()})
    rows = []
    for name, (veh, entry, x) in pops.items():
        runs = best(veh, entry, (None, *budgets))
        one, wall, cpu = runs[None]
        st = np.asarray(one.outputs.status)
        row = dict(
            population=name, n=int(x["speed"].size), one_pass=dict(wall_s=wall, cpu_s=cpu),
            statuses={je.Status(int(c)).name: int((st == c).sum()) for c in np.unique(st)},
            two_pass={},
        )  # fmt: skip
        for k in budgets:
            res, wall, cpu = runs[k]
            tp = res.two_pass
            row["two_pass"][str(k)] = dict(
                wall_s=wall, cpu_s=cpu,
                speedup_wall=row["one_pass"]["wall_s"] / wall,
                speedup_cpu=row["one_pass"]["cpu_s"] / cpu,
                rerun=tp.n_rerun, rerun_lanes=tp.rerun_lanes,
                **_compare(one.outputs, res.outputs),
            )  # fmt: skip
        rows.append(row)
        print(json.dumps(row), flush=True)
    cmd = f"python benchmarks/heterogeneous.py {n}"
    if budgets != (DEFAULT_FIRST_PASS_STEPS,):
        cmd += f" --budgets {','.join(map(str, budgets))}"
    if repeat != 2:
        cmd += f" --repeat {repeat}"
    path = write(
        "heterogeneous",
        dict(
            command=cmd, batch_size=BATCH, chunks_per_call=CHUNKS,
            options="default (rtol 1e-10, atol 1e-12, max_steps 16384, max_events 8, "
            "max_time 20 T)",
            repeat=repeat,
            note="seconds after compilation (every program compiled first: compile_s), "
            "best of `repeat` interleaved runs; "
            "cpu_s is the process's CPU time (all threads), steadier than wall time on "
            "the 2 CPU cores shared with other jobs",
            compile_s=compile_s, rows=rows,
        ),
    )  # fmt: skip
    print(f"wrote {path}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "profile":
        profile_all(int(sys.argv[2]) if len(sys.argv) > 2 else 1024)
    else:
        args = sys.argv[1:]
        budgets = None
        if "--budgets" in args:
            i = args.index("--budgets")
            budgets = tuple(int(b) for b in args[i + 1].split(","))
            del args[i : i + 2]
        repeat = 2
        if "--repeat" in args:
            i = args.index("--repeat")
            repeat = int(args[i + 1])
            del args[i : i + 2]
        bench(int(args[0]) if args else 1024, budgets, repeat)
