"""The CLI's streamed and distributed runs: ``--out DIR --resume`` and ``--distributed``.

``--out DIR`` streams a sweep to DIR chunk by chunk (:func:`jaxentry.sweep`'s ``out=``);
``--resume`` continues a run that stopped there. ``--distributed`` joins a JAX cluster
before anything else (``jax.distributed.initialize``): on SLURM or Open MPI the
coordinator, process count and index are found from the environment; elsewhere give them
with ``--coordinator HOST:PORT --num-processes N --process-id I``. Every process runs the
same command; the chunks are shared out among them and process 0 writes the tables.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from . import _checks as check

# ``jax.distributed.initialize`` must come before JAX starts its backend, which importing
# jaxentry does (its presets are JAX arrays). So ``--distributed`` starts the command
# again in the same process (``os.execve``: the same PID, as srun and mpirun expect), with
# the cluster joined first; this variable holds the initialize keywords and marks the
# second start.
_JOINED = "JAXENTRY_CLUSTER_JOINED"
_BOOT = (
    "import json, os, sys\n"
    "import jax\n"
    f"jax.distributed.initialize(**json.loads(os.environ[{_JOINED!r}]))\n"
    "from jaxentry.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def add_stream_flags(p) -> None:
    """``--out``, ``--resume``, ``--chunk-size`` and the cluster flags."""
    g = p.add_argument_group("streamed and distributed runs")
    g.add_argument("--out", default=None, metavar="DIR",
                   help="stream the results to DIR in chunk files (resumable); "
                        "--output is then written from them")  # fmt: skip
    g.add_argument("--resume", action="store_true",
                   help="continue the run stopped in --out DIR (same arguments)")  # fmt: skip
    g.add_argument("--chunk-size", type=int, default=None, metavar="N",
                   help="trajectories per chunk file, a multiple of --batch-size "
                        "(default: one compiled call)")  # fmt: skip
    g.add_argument("--distributed", action="store_true",
                   help="join a JAX cluster (jax.distributed); found from SLURM or Open MPI, "
                        "or given by the three flags below")  # fmt: skip
    g.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                   help="the cluster's coordinator (process 0's address)")  # fmt: skip
    g.add_argument("--num-processes", type=int, default=None, metavar="N",
                   help="processes in the cluster")  # fmt: skip
    g.add_argument("--process-id", type=int, default=None, metavar="I",
                   help="this process's index, 0 to N - 1")  # fmt: skip


def check_stream_flags(args) -> None:
    """Refuse inconsistent stream and cluster flags by name, before any computation."""
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR (the directory of the run to continue)")
    if args.chunk_size is not None:
        if args.out is None and not args.distributed:
            raise ValueError("--chunk-size needs --out DIR or --distributed")
        n = check.count("--chunk-size", args.chunk_size)
        if n % args.batch_size:
            raise ValueError(f"--chunk-size must be a multiple of --batch-size = "
                             f"{args.batch_size}; got {n}")  # fmt: skip
    if args.out is not None:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ValueError(f"--out must be a directory; {args.out!r} is a file")
        # (with --distributed the library checks it, all processes together: here another
        # process may already have started the run)
        if (out / "manifest.json").exists() and not args.resume and not args.distributed:
            raise ValueError(f"--out {args.out!r} already holds a run: pass --resume to "
                             "continue it, or choose another directory")  # fmt: skip
    manual = (args.coordinator, args.num_processes, args.process_id)
    if any(v is not None for v in manual):
        if not args.distributed:
            raise ValueError("--coordinator, --num-processes and --process-id need --distributed")
        if any(v is None for v in manual):
            raise ValueError("--coordinator, --num-processes and --process-id go together "
                             "(or give none of them on SLURM / Open MPI)")  # fmt: skip
        n = check.count("--num-processes", args.num_processes)
        i = check.count("--process-id", args.process_id, lo=0)
        if i >= n:
            raise ValueError(f"--process-id must lie in [0, {n - 1}]; got {i}")
        host, _, port = args.coordinator.rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"--coordinator must be HOST:PORT; got {args.coordinator!r}")


def join_cluster(args) -> bool:
    """Join the cluster for ``--distributed`` (this process is replaced by the same
    command with ``jax.distributed.initialize`` run first, see ``_BOOT``); then True on
    process 0 (the one that writes the tables), always True without a cluster."""
    import jax  # noqa: PLC0415

    if args.distributed and _JOINED not in os.environ:
        kw = {}
        if args.coordinator is not None:
            kw = dict(coordinator_address=args.coordinator, num_processes=args.num_processes,
                      process_id=args.process_id)  # fmt: skip
        env = dict(os.environ, **{_JOINED: json.dumps(kw)})
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, [sys.executable, "-c", _BOOT, *args.argv], env)
    return jax.process_index() == 0
