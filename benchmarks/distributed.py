"""Sweeps across processes and streamed to disk: overhead, not speed-up, on 2 cores.

``python benchmarks/distributed.py`` writes ``benchmarks/results/distributed.json``:

1. **Processes**: the 20,000-trajectory sweep of ``tests/distributed_worker.py`` (ballistic
   Earth entries, speed x angle, the metrics on the fast kernel at rtol 1e-6) run by 1, 2
   and 4 local processes under ``jax.distributed`` (loopback), results gathered to every
   process. Each process compiles its own programs (no shared cache here), so on a 2-core
   machine this measures the overhead of more processes, not a speed-up.
2. **Streaming overhead**: the same sweep in one process, in memory against streamed to a
   directory (``out=``), both after a first call that compiles.
3. **Peak memory** (``VmHWM`` of a fresh process) of a streamed gridded sweep at
   N = 1e5, 1e6, 1e7 against the in-memory sweep at the same N. The per-trajectory
   function here is the closed-form Allen-Eggers peak deceleration of a ballistic entry
   (so that 1e7 trajectories take seconds, the machinery's memory is what is measured);
   the metrics on the fast kernel are measured at N = 1e4 and 1e5.
"""

from __future__ import annotations

import argparse
import json
import resource
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
WORKER = HERE.parent / "tests" / "distributed_worker.py"


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def processes(count: int, tmp: Path) -> dict:
    port, procs, logs = _port(), [], []
    t0 = time.perf_counter()
    for i in range(count):
        log = tmp / f"p{count}-{i}.log"
        with open(log, "w") as f:
            args = [sys.executable, str(WORKER), str(port), str(count), str(i),
                    str(tmp / f"p{count}-{i}.npz")]  # fmt: skip
            procs.append(subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT))
        logs.append(log)
    for p in procs:
        p.wait()
    wall = time.perf_counter() - t0
    assert all(p.returncode == 0 for p in procs), [log.read_text()[-2000:] for log in logs]
    seconds = [float(x.split()[1]) for log in logs for x in log.read_text().splitlines()
               if x.startswith("seconds: ")]  # fmt: skip
    return {"processes": count, "wall_s": wall, "sweep_s_per_process": seconds,
            "trajectories_per_s": 20_000 / max(seconds)}  # fmt: skip


def streaming_overhead(tmp: Path) -> dict:
    sys.path.insert(0, str(WORKER.parent))
    import distributed_worker as w  # noqa: PLC0415

    import jaxentry as je  # noqa: PLC0415

    planet, veh, entry = w.problem()
    je.sweep(planet, veh, entry, **w.OPTIONS)  # compiles
    t0 = time.perf_counter()
    je.sweep(planet, veh, entry, **w.OPTIONS)
    memory = time.perf_counter() - t0
    je.sweep(planet, veh, entry, out=tmp / "warm", chunk_size=1024, **w.OPTIONS)
    t0 = time.perf_counter()
    je.sweep(planet, veh, entry, out=tmp / "timed", chunk_size=1024, **w.OPTIONS)
    streamed = time.perf_counter() - t0
    return {"n": 20_000, "in_memory_s": memory, "streamed_s": streamed,
            "streamed_over_in_memory": streamed / memory, "chunk_size": 1024}  # fmt: skip


def _allen_eggers(planet, vehicle, entry):
    """Peak deceleration [g] of a ballistic entry, closed form (Allen & Eggers 1958)."""
    import jax.numpy as jnp  # noqa: PLC0415

    h = planet.atmosphere.scale_height
    n = entry.speed**2 * jnp.sin(-entry.flight_path_angle) / (2.0 * jnp.e * h * 9.80665)
    return {"peak_deceleration": n, "speed": entry.speed}


def _peak_rss_mib() -> float:
    """This process's peak resident set (``VmHWM``; ``ru_maxrss`` would keep the parent's
    peak across ``exec``)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:  # pragma: no cover - not Linux
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def memory_run(n: int, fn_name: str, mode: str) -> dict:
    """One fresh process: a gridded sweep of ``n`` trajectories; its peak RSS."""
    import numpy as np  # noqa: PLC0415

    import jaxentry as je  # noqa: PLC0415

    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0),
                                                nose_radius=0.5)  # fmt: skip
    entry = je.EntryState(120e3, 7000.0, -0.1)
    m = 100  # speeds; n // m angles
    grid = {"entry.speed": np.linspace(6000.0, 11500.0, m),
            "entry.flight_path_angle": np.deg2rad(np.linspace(-20.0, -4.0, n // m))}  # fmt: skip
    kw = dict(kernel="fast", rtol=1e-6) if fn_name == "metrics" else dict(fn=_allen_eggers)
    batch = 64 if fn_name == "metrics" else 4096
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        if mode == "stream":
            res = je.sweep(je.planets.EARTH, veh, entry, grid=grid, batch_size=batch,
                           chunk_size=batch * 16, out=d, **kw)  # fmt: skip
            assert res.complete and res.computed == n
        else:
            res = je.sweep(je.planets.EARTH, veh, entry, grid=grid, batch_size=batch, **kw)
            assert res.n == n
    rss = _peak_rss_mib()
    return {"n": n, "fn": fn_name, "mode": mode, "peak_rss_mib": rss,
            "seconds": time.perf_counter() - t0}  # fmt: skip


def memory(n: int, fn_name: str, mode: str) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--memory", str(n), fn_name, mode],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--memory", nargs=3, metavar=("N", "FN", "MODE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory:
        n, fn_name, mode = args.memory
        print(json.dumps(memory_run(int(n), fn_name, mode)))
        return
    sys.path.insert(0, str(HERE))
    from _common import write  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        procs = [processes(c, tmp) for c in (1, 2, 4)]
        for r in procs:
            rate = r["trajectories_per_s"]
            print(f"{r['processes']} processes: {r['wall_s']:.1f} s wall, "
                  f"{rate:,.0f} trajectories/s (compilation included)")  # fmt: skip
        stream = streaming_overhead(tmp)
    print(f"streamed / in memory: {stream['streamed_over_in_memory']:.3f} "
          f"({stream['streamed_s']:.2f} s / {stream['in_memory_s']:.2f} s)")  # fmt: skip
    mem = []
    for n in (100_000, 1_000_000, 10_000_000):
        for mode in ("stream", "memory"):
            mem.append(memory(n, "closed_form", mode))
            print(f"N = {n:>10,} {mode:>6}: peak RSS {mem[-1]['peak_rss_mib']:,.0f} MiB "
                  f"({mem[-1]['seconds']:.1f} s)")  # fmt: skip
    for n in (10_000, 100_000):
        mem.append(memory(n, "metrics", "stream"))
        print(f"N = {n:>10,} metrics stream: peak RSS {mem[-1]['peak_rss_mib']:,.0f} MiB "
              f"({mem[-1]['seconds']:.1f} s)")  # fmt: skip
    path = write("distributed", {"processes": procs, "streaming": stream, "memory": mem})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
