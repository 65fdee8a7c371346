"""jaxentry against the integrators a user would pick instead, on one problem, in one run.

The paper's case 1 (nonlifting, C_D = 0.1, 300,000 ft, 30,000 ft/s) with N entry angles
3-8 deg below the horizontal, integrated to Table 1's lowest altitude (144,345 ft) or a
skip-out through the entry altitude, in the same dimensionless equations (r, v, gamma),
at rtol = atol*100 = 1e-8 and 1e-10:

* jaxentry ``solve_exact`` on the fast kernel and on the diffrax path, ``jax.lax.map``
  over chunks of a vmapped solve (compile time reported apart), with the default Tsit5
  pair, and on the fast kernel with the 8th-order Dopri8 pair (``jaxentry_fast_dopri8``);
* scipy ``solve_ivp`` DOP853, one trajectory at a time (timed on a subset);
* heyoka (Taylor method, LLVM): ``taylor_adaptive`` in a Python loop, and
  ``taylor_adaptive_batch`` (batch 4) with terminal events; optional (the ``bench``
  extra); skipped with a note when it is not installed;
* the floor: the right-hand side alone, evaluated under vmap as often as the fast
  kernel evaluates it (7 per step, the steps it took).

Every method's final speed is compared with scipy at rtol 1e-12 on the subset.

    python benchmarks/peers.py [--n 10000] [--subset 200] [--batch-size 256]

Writes benchmarks/results/peers.json and peers.md.
"""

from __future__ import annotations

import argparse
import os
import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from _common import RESULTS, timed, write
from scipy.integrate import solve_ivp

import jaxentry as je
from jaxentry.equations._dynamics import time_vector_field
from jaxentry.equations._problem import EntryProblem


def _problem():
    planet, vehicle, entry, alts = je.paper.case(1)
    p = EntryProblem(planet, vehicle, entry)
    atm = planet.atmosphere
    consts = dict(
        r_e=float(p.r_entry),
        v_e=float(p.v_entry),
        r_low=float(p.r_of_altitude(alts[-1])),
        rho0=float(p.rho_of_density(atm.rho0)),
        inv_eps=float(planet.radius / atm.scale_height),
        cd=float(vehicle.aero.drag),
    )
    return planet, vehicle, entry, float(alts[-1]), consts


def _rhs_np(c):
    def rhs(t, y):
        r, v, g = y
        rho = c["rho0"] * np.exp(-r * c["inv_eps"])
        one_r = 1.0 + r
        return [
            v * np.sin(g),
            -0.5 * c["cd"] * rho * v * v - np.sin(g) / one_r**2,
            (-np.cos(g) / one_r**2 + v * v * np.cos(g) / one_r) / v,
        ]

    return rhs


def scipy_solve(c, gammas, rtol, atol):
    rhs = _rhs_np(c)

    def low(t, y):
        return y[0] - c["r_low"]

    def skip(t, y):
        return y[0] - c["r_e"] - 1e-12

    low.terminal, low.direction = True, -1
    skip.terminal, skip.direction = True, 1
    out = []
    for g in gammas:
        sol = solve_ivp(
            rhs, (0.0, 20.0), [c["r_e"], c["v_e"], g], method="DOP853", rtol=rtol,
            atol=atol, events=[low, skip],
        )  # fmt: skip
        out.append(sol.y[1, -1])
    return np.array(out)


def heyoka_solvers(c, rtol):
    """(scalar solve fn, batch solve fn) or None when heyoka is not installed."""
    try:
        import heyoka as hy
    except ImportError:
        return None
    r, v, g = hy.make_vars("r", "v", "g")
    rho = c["rho0"] * hy.exp(-r * c["inv_eps"])
    one_r = 1.0 + r
    sys_ = [
        (r, v * hy.sin(g)),
        (v, -0.5 * c["cd"] * rho * v * v - hy.sin(g) / one_r**2),
        (g, (-hy.cos(g) / one_r**2 + v * v * hy.cos(g) / one_r) / v),
    ]
    ev = [hy.t_event(r - c["r_low"], direction=hy.event_direction.negative)]
    ev.append(hy.t_event(r - (c["r_e"] + 1e-12), direction=hy.event_direction.positive))
    ta = hy.taylor_adaptive(sys_, [c["r_e"], c["v_e"], -0.1], tol=rtol, t_events=ev)
    evb = [hy.t_event_batch(r - c["r_low"], direction=hy.event_direction.negative)]
    evb.append(hy.t_event_batch(r - (c["r_e"] + 1e-12), direction=hy.event_direction.positive))
    nb = 4
    tb = hy.taylor_adaptive_batch(
        sys_, np.tile([[c["r_e"]], [c["v_e"]], [-0.1]], (1, nb)), tol=rtol, t_events=evb
    )

    def scalar(gammas):
        out = np.empty(len(gammas))
        for i, gg in enumerate(gammas):
            ta.time = 0.0
            ta.state[:] = [c["r_e"], c["v_e"], gg]
            ta.propagate_until(20.0)
            out[i] = ta.state[1]
        return out

    def batch(gammas):
        # a terminal event stops its lane's propagation call, and the next call carries
        # every lane on: record each lane at its first terminal event
        n = len(gammas) // nb * nb
        out = np.empty(n)
        for i in range(0, n, nb):
            tb.set_time(np.zeros(nb))
            tb.state[0, :] = c["r_e"]
            tb.state[1, :] = c["v_e"]
            tb.state[2, :] = gammas[i : i + nb]
            done = np.zeros(nb, bool)
            while not done.all():
                tb.propagate_until(20.0)
                for j, res in enumerate(tb.propagate_res):
                    code = int(res[0])
                    hit = (-1000 < code < 0) or tb.time[j] >= 20.0
                    if hit and not done[j]:
                        done[j] = True
                        out[i + j] = tb.state[1, j]
        return out

    return scalar, batch, hy.__version__


def jax_sweep(planet, vehicle, entry, h_low, angles, rtol, atol, kernel, batch_size, solver=None):
    opts = je.SolverOptions(rtol=rtol, atol=atol, kernel=kernel)
    if solver is not None:
        opts = opts.replace(solver=solver)

    def one(gamma):
        s = je.EntryState(entry.altitude, entry.speed, gamma)
        return je.solve_exact(planet, vehicle, s, altitudes=jnp.array([h_low]), options=opts)

    f = jax.jit(lambda g: jax.lax.map(one, g, batch_size=batch_size))
    t0 = time.perf_counter()
    compiled = f.lower(angles).compile()
    compile_s = time.perf_counter() - t0
    tr, run_s = timed(compiled, angles, repeat=1)
    return _Run(tr, lambda: compiled(angles)), compile_s, run_s


class _Run:
    """A sweep's result, with the call that reruns it (for the timing rounds)."""

    def __init__(self, result, compiled):
        self.final_speed = result.final_speed
        self.compiled = compiled


def steps_taken(planet, vehicle, entry, h_low, angles, rtol, atol):
    """Mean steps per trajectory of the fast kernel (the same loop, counted)."""
    from jaxentry.core._status import RUNNING, Status
    from jaxentry.solvers import _kernel as K

    def one(gamma):
        e = je.EntryState(entry.altitude, entry.speed, gamma)
        p = EntryProblem(planet, vehicle, e)
        y0 = jnp.stack([p.r_entry, p.v_entry, gamma, 0.0, 0.0])
        r_low = p.r_of_altitude(h_low)

        def hook(w, s, y1, f1):
            skip = (s.y0[0] <= p.r_entry) & (y1[0] > p.r_entry)
            return w, jnp.where((y1[0] <= r_low) | skip, Status.REACHED, RUNNING)

        *_, n = K.integrate(
            lambda t, y: time_vector_field(t, y, p), 0.0, y0, 20.0, hook, jnp.zeros(()),
            RUNNING, rtol=rtol, atol=atol, dtmin=1e-11, dtmax=None, dt0=None,
            max_steps=100_000, kind="lax", checkpoints=None,
        )  # fmt: skip
        return n

    return float(jnp.mean(jax.jit(jax.vmap(one))(angles)))


def rhs_floor(planet, vehicle, entry, angles, evals: int, batch_size: int):
    """Seconds for ``evals`` right-hand-side evaluations per trajectory, vmapped."""

    def one(gamma):
        e = je.EntryState(entry.altitude, entry.speed, gamma)
        p = EntryProblem(planet, vehicle, e)
        y0 = jnp.stack([p.r_entry, p.v_entry, gamma, 0.0, 0.0])

        def body(i, y):
            return y + 1e-9 * time_vector_field(0.0, y, p)

        return jax.lax.fori_loop(0, evals, body, y0)[1]

    f = jax.jit(lambda g: jax.lax.map(one, g, batch_size=batch_size))
    compiled = f.lower(angles).compile()
    _, s = timed(compiled, angles, repeat=2)
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--subset", type=int, default=200)
    ap.add_argument("--batch-size", type=int, default=256)
    ap.add_argument("--rtols", default="1e-8,1e-10")
    ap.add_argument("--rounds", type=int, default=3, help="timing rounds, each method per round")
    ap.add_argument("--name", default="peers", help="results file name (e.g. for XLA_FLAGS runs)")
    args = ap.parse_args()
    planet, vehicle, entry, h_low, c = _problem()
    angles = -jnp.deg2rad(jnp.linspace(3.0, 8.0, args.n))
    idx = np.linspace(0, args.n - 1, args.subset).astype(int)
    sub = np.asarray(angles)[idx]
    ref = scipy_solve(c, sub, 1e-12, 1e-14)
    vc = float(planet.circular_speed)
    payload = {"benchmark": "peers", "n": args.n, "subset": args.subset, "rounds": args.rounds}
    payload["xla_flags"] = os.environ.get("XLA_FLAGS", "")
    rows = []
    for rtol in (float(x) for x in args.rtols.split(",")):
        atol = rtol / 100
        res = {}

        def agree(v):
            return float(np.max(np.abs(np.asarray(v) / ref[: len(v)] - 1)))

        # every method is timed in the same rounds, one after another, and keeps its best
        # round: the machine's speed drifts over a run (measured: heyoka's time doubled
        # between two runs minutes apart), and interleaving puts the drift on every method
        timers = {}  # name -> (run, trajectories per run)
        for name, kernel, solver in (
            ("jaxentry_fast", "fast", None),
            ("jaxentry_diffrax", "diffrax", None),
            ("jaxentry_fast_dopri8", "fast", diffrax.Dopri8()),
        ):
            tr, comp, _ = jax_sweep(
                planet, vehicle, entry, h_low, angles, rtol, atol, kernel, args.batch_size, solver
            )
            v = np.asarray(tr.final_speed)[idx] / vc
            res[name] = dict(compile_s=comp, max_rel_diff=agree(v))
            timers[name] = (tr.compiled, args.n)
        res["scipy_dop853"] = dict(max_rel_diff=agree(scipy_solve(c, sub, rtol, atol)))
        timers["scipy_dop853"] = (
            lambda rt=rtol, at=atol: scipy_solve(c, sub, rt, at),
            len(sub),
        )
        hy = heyoka_solvers(c, rtol)
        if hy is not None:
            scalar, batch, version = hy
            payload["heyoka_version"] = version
            many = np.tile(sub, max(1, 2000 // len(sub)))
            for name, fn in (("heyoka_scalar", scalar), ("heyoka_batch4", batch)):
                fn(sub[:8])  # warm
                v = fn(many)
                res[name] = dict(max_rel_diff=agree(v[: len(sub)]))
                timers[name] = (lambda fn=fn, many=many: fn(many), len(v))
        best = {k: float("inf") for k in timers}
        for _ in range(args.rounds):
            for name, (run, count) in timers.items():
                t0 = time.perf_counter()
                jax.block_until_ready(run())
                best[name] = min(best[name], (time.perf_counter() - t0) / count)
        for name, sec in best.items():
            res[name]["us"] = sec * 1e6
        steps = steps_taken(planet, vehicle, entry, h_low, angles, rtol, atol)
        floor_s = rhs_floor(planet, vehicle, entry, angles, int(round(7 * steps)), args.batch_size)
        res["rhs_floor"] = dict(us=floor_s / args.n * 1e6, steps_per_trajectory=steps)
        fast = res["jaxentry_fast"]["us"]
        best_peer = min(
            res[k]["us"] for k in res if k.startswith("heyoka") or k.startswith("scipy")
        )
        best_jax = min(res["jaxentry_fast"]["us"], res["jaxentry_fast_dopri8"]["us"])
        res["ratios"] = {
            "scipy_over_fast": res["scipy_dop853"]["us"] / fast,
            "best_peer_over_fast": best_peer / fast,
            "best_peer_over_best_fast": best_peer / best_jax,
            "fast_over_rhs_floor": fast / res["rhs_floor"]["us"],
            "diffrax_over_fast": res["jaxentry_diffrax"]["us"] / fast,
            "tsit5_over_dopri8": fast / res["jaxentry_fast_dopri8"]["us"],
        }
        payload[f"rtol_{rtol:g}"] = res
        for k, r in res.items():
            if k != "ratios":
                rows.append((f"{rtol:g}", k, r["us"], r.get("max_rel_diff", float("nan"))))
        print(f"rtol {rtol:g}:", {k: round(v["us"], 2) for k, v in res.items() if k != "ratios"})
        print("  ratios", {k: round(v, 2) for k, v in res["ratios"].items()})
    path = write(args.name, payload)
    md = [
        "# Peers: paper case 1, N entry angles to Table 1's lowest altitude",
        "",
        f"`python benchmarks/peers.py --n {args.n}` (2 CPU cores; wall time, the best of"
        f" {args.rounds} interleaved rounds; XLA_FLAGS={payload['xla_flags'] or '(none)'}).",
        "",
        "| rtol | method | us / trajectory | max rel. diff. vs scipy 1e-12 |",
        "|---|---|---|---|",
    ]
    md += [f"| {a} | {b} | {c_:.2f} | {d:.1e} |" for a, b, c_, d in rows]
    (RESULTS / f"{args.name}.md").write_text("\n".join(md) + "\n")
    print(f"written to {path}")


if __name__ == "__main__":
    main()
