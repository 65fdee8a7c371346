"""One process of a multi-process sweep (started by tests/test_distributed.py).

``python distributed_worker.py PORT NUM_PROCESSES PROCESS_ID RESULT [OUT [CHUNK]]``: joins
the JAX cluster on 127.0.0.1:PORT (with NUM_PROCESSES > 1), runs the test's sweep (in
memory, gathered to every process; or streamed to the directory OUT in chunks of CHUNK
rows, resuming what is there), and writes its view of the outputs to RESULT (an .npz, one
array per output leaf).
"""

from __future__ import annotations

import sys

import jax
import jax.tree_util as jtu
import numpy as np

#: the metrics' options: the fast kernel at rtol 1e-6 (a sweep that costs seconds, not minutes)
OPTIONS = dict(kernel="fast", rtol=1e-6, batch_size=64)


def problem():
    """The sweep of the test: 20,000 ballistic Earth entries, speed x angle, the metrics."""
    import jaxentry as je  # noqa: PLC0415

    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0), nose_radius=0.5)
    speeds = np.linspace(6000.0, 11500.0, 200)
    angles = np.deg2rad(np.linspace(-20.0, -4.0, 100))
    v, g = np.meshgrid(speeds, angles, indexing="ij")
    entry = je.EntryState(120e3, v.ravel(), g.ravel())
    return je.planets.EARTH, veh, entry


def main(argv: list[str]) -> int:
    port, count, index, result = argv[0], int(argv[1]), int(argv[2]), argv[3]
    out = argv[4] if len(argv) > 4 else None
    chunk = int(argv[5]) if len(argv) > 5 else 1024
    jax.config.update("jax_enable_x64", True)
    if count > 1:
        jax.distributed.initialize(
            coordinator_address=f"127.0.0.1:{port}", num_processes=count, process_id=index
        )
    assert jax.process_count() == count and jax.process_index() == index
    import jaxentry as je  # noqa: PLC0415

    planet, veh, entry = problem()
    kw = dict(OPTIONS, chunk_size=chunk)
    if out is None:
        res = je.sweep(planet, veh, entry, **kw)
    else:
        run = je.sweep(planet, veh, entry, out=out, resume=True, **kw)
        print(f"process {index}: {run!r}", flush=True)
        print(f"chunks: {list(run.computed_chunks)}", flush=True)
        res = run.load()
    print(f"seconds: {res.seconds}", flush=True)
    leaves = jtu.tree_leaves(res.outputs)
    np.savez(result, **{f"leaf{i}": np.asarray(a) for i, a in enumerate(leaves)})
    if count > 1:
        jax.distributed.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
