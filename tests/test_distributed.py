"""Sweeps across processes and streamed to disk (issue 14's must-shows).

- 2 and 4 local CPU processes under ``jax.distributed`` (loopback) run a 20,000-trajectory
  sweep, gathered in memory and streamed to a shared directory: their outputs equal the
  single-process sweep's bit for bit.
- A streamed sweep killed with SIGKILL partway and resumed gives exactly the
  uninterrupted run's outputs: no missing or duplicated rows.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import jax.tree_util as jtu
import numpy as np
import pytest

import jaxentry as je

HERE = Path(__file__).resolve().parent
WORKER = HERE / "distributed_worker.py"
pytestmark = pytest.mark.slow


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def reference():
    """The single-process, in-memory sweep's output leaves."""
    import distributed_worker  # noqa: PLC0415

    planet, veh, entry = distributed_worker.problem()
    res = je.sweep(planet, veh, entry, **distributed_worker.OPTIONS)
    assert res.n == 20_000
    return [np.asarray(a) for a in jtu.tree_leaves(res.outputs)]


def _leaves(path) -> list[np.ndarray]:
    with np.load(path) as z:
        return [z[f"leaf{i}"] for i in range(len(z.files))]


def _assert_identical(got, want):
    assert len(got) == len(want)
    for a, b in zip(got, want, strict=True):
        assert a.shape == b.shape and a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)  # NaNs in the same places count as equal


def _launch(count, tmp_path, out=None, chunk=1024):
    port = _port()
    procs, results, logs = [], [], []
    for i in range(count):
        res, log = tmp_path / f"p{i}.npz", tmp_path / f"p{i}.log"
        args = [sys.executable, str(WORKER), str(port), str(count), str(i), str(res)]
        if out is not None:
            args += [str(out), str(chunk)]
        with open(log, "w") as f:  # a file, not a pipe: a full pipe would stall the process
            procs.append(subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT))
        results.append(res)
        logs.append(log)
    for p in procs:
        p.wait(timeout=600)
    texts = [log.read_text() for log in logs]
    for p, text in zip(procs, texts, strict=True):
        assert p.returncode == 0, text[-3000:]
    return results, texts


# four processes, streamed: the extended tier (tests/conftest.py); the streamed path also runs
# in the resume tests below
@pytest.mark.parametrize(
    "count, streamed", [(2, False), pytest.param(4, True, marks=pytest.mark.extended)]
)
def test_processes_equal_one_process(count, streamed, tmp_path, reference):
    out = tmp_path / "out" if streamed else None
    results, logs = _launch(count, tmp_path, out=out)
    for res in results:  # every process holds the whole result
        _assert_identical(_leaves(res), reference)
    if streamed:
        # the chunks were shared out round robin: every process its own, none twice
        n_chunks = -(-20_000 // 1024)
        for i, log in enumerate(logs):
            line = next(x for x in log.splitlines() if x.startswith("chunks: "))
            assert line == f"chunks: {list(range(i, n_chunks, count))}"
        files = sorted(p.name for p in (out / "chunks").iterdir())
        assert files == [f"{k:06d}.npz" for k in range(-(-20_000 // 1024))]
        assert all("20000 computed, 0 resumed, 0 failed" in log for log in logs), logs


def test_killed_sweep_resumes_bit_for_bit(tmp_path, reference):
    out = tmp_path / "out"
    chunks = out / "chunks"
    n_chunks = -(-20_000 // 256)
    args = [sys.executable, str(WORKER), "0", "1", "0", str(tmp_path / "killed.npz"),
            str(out), "256"]  # fmt: skip
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    try:
        while True:
            done = len(list(chunks.glob("*.npz"))) if chunks.exists() else 0
            if done >= 3:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() - t0 < 300
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    written = len(list(chunks.glob("*.npz")))
    assert 3 <= written < n_chunks, "killed too late to test resuming"

    import distributed_worker  # noqa: PLC0415

    planet, veh, entry = distributed_worker.problem()
    with pytest.raises(FileExistsError, match="resume=True"):
        je.sweep(planet, veh, entry, chunk_size=256, out=out, **distributed_worker.OPTIONS)
    run = je.sweep(planet, veh, entry, chunk_size=256, out=out, resume=True,
                   **distributed_worker.OPTIONS)  # fmt: skip
    assert run.resumed >= 3 * 256 and run.computed > 0 and run.failed_rows == 0
    assert run.resumed + run.computed == 20_000
    assert run.complete
    res = run.load()
    assert res.n == 20_000
    _assert_identical([np.asarray(a) for a in jtu.tree_leaves(res.outputs)], reference)
    # no duplicate or missing rows: one file per chunk, each of its chunk's length
    files = sorted(chunks.glob("*.npz"))
    assert [f.name for f in files] == [f"{k:06d}.npz" for k in range(n_chunks)]
    assert sum(np.load(f)["leaf0"].shape[0] for f in files) == 20_000


def test_monte_carlo_streams_and_resumes(tmp_path):
    import jax  # noqa: PLC0415

    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0),
                                                nose_radius=0.5)  # fmt: skip
    entry = je.EntryState.from_degrees(120e3, 7500.0, -10.0)
    kw = dict(parameters=["entry.speed", "entry.flight_path_angle"],
              outputs=["peak_load_factor", "peak_heat_rate"], n=96, std=[50.0, 0.005],
              batch_size=16, kernel="fast", rtol=1e-6)  # fmt: skip
    key = jax.random.key(7)
    want = je.monte_carlo(je.planets.EARTH, veh, entry, key, **kw)
    out = tmp_path / "mc"
    got = je.monte_carlo(je.planets.EARTH, veh, entry, key, out=out, chunk_size=32, **kw)
    np.testing.assert_array_equal(got.values, want.values)
    np.testing.assert_array_equal(got.mean, want.mean)
    assert len(list((out / "chunks").glob("*.npz"))) == 3
    (out / "chunks" / "000001.npz").unlink()  # as if the campaign had stopped there
    again = je.monte_carlo(je.planets.EARTH, veh, entry, key, out=out, chunk_size=32,
                           resume=True, **kw)  # fmt: skip
    np.testing.assert_array_equal(again.values, want.values)
    np.testing.assert_array_equal(again.percentiles[99.0], want.percentiles[99.0])


@pytest.mark.extended
def test_cli_distributed_sweep_equals_one_process(tmp_path):
    """``jaxentry sweep --distributed`` on 2 loopback processes, streamed to one directory:
    process 0's CSV equals the single-process command's, row for row."""
    common = ["sweep", "--speeds", "6000", "8000", "8", "--angles", "-20", "-5", "8",
              "--rtol", "1e-6", "--batch-size", "16", "--no-progress"]  # fmt: skip
    cmd = [sys.executable, "-m", "jaxentry.cli"]
    one = subprocess.run([*cmd, *common, "--output", str(tmp_path / "one.csv")],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert one.returncode == 0, one.stderr[-2000:]
    port, procs = _port(), []
    for i in range(2):
        log = open(tmp_path / f"cli{i}.log", "w")
        procs.append(subprocess.Popen(
            [*cmd, *common, "--output", str(tmp_path / "two.csv"), "--out", str(tmp_path / "db"),
             "--chunk-size", "16", "--distributed", "--coordinator", f"127.0.0.1:{port}",
             "--num-processes", "2",
             "--process-id", str(i)], stdout=log, stderr=subprocess.STDOUT))  # fmt: skip
    for i, p in enumerate(procs):
        p.wait(timeout=600)
        assert p.returncode == 0, (tmp_path / f"cli{i}.log").read_text()[-3000:]
    assert (tmp_path / "two.csv").read_text() == (tmp_path / "one.csv").read_text()
    assert "64 computed, 0 resumed, 0 failed" in (tmp_path / "cli0.log").read_text()
    assert len(list((tmp_path / "db" / "chunks").glob("*.npz"))) == 4


_CORRIDOR = """
import sys
import jax
jax.config.update("jax_enable_x64", True)
port, count, index, result = sys.argv[1:5]
if int(count) > 1:
    jax.distributed.initialize(coordinator_address=f"127.0.0.1:{port}",
                               num_processes=int(count), process_id=int(index))
import numpy as np
import jaxentry as je
veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.3, 1.0), nose_radius=0.5)
c = je.corridor(je.planets.EARTH, veh, 120e3, np.linspace(10500.0, 12500.0, 6),
                limit_value=10.0, tol_deg=1e-6, kernel="fast", rtol=1e-8)
np.savez(result, overshoot=np.asarray(c.overshoot), undershoot=np.asarray(c.undershoot),
         status=np.asarray(c.overshoot_status) + 10 * np.asarray(c.undershoot_status))
"""


@pytest.mark.extended
def test_corridor_map_is_shared_out_over_processes(tmp_path):
    port, procs = _port(), []
    for i in range(2):
        log = open(tmp_path / f"c{i}.log", "w")
        procs.append(subprocess.Popen([sys.executable, "-c", _CORRIDOR, str(port), "2", str(i),
                                       str(tmp_path / f"c{i}.npz")],
                                      stdout=log, stderr=subprocess.STDOUT))  # fmt: skip
    one = subprocess.run([sys.executable, "-c", _CORRIDOR, "0", "1", "0",
                          str(tmp_path / "one.npz")], capture_output=True, text=True)  # fmt: skip
    assert one.returncode == 0, one.stderr[-2000:]
    for i, p in enumerate(procs):
        p.wait(timeout=600)
        assert p.returncode == 0, (tmp_path / f"c{i}.log").read_text()[-3000:]
    want = np.load(tmp_path / "one.npz")
    assert np.all(want["status"] == 0)  # every bound found
    for i in range(2):  # each process holds the whole map, as found by one process
        got = np.load(tmp_path / f"c{i}.npz")
        for key in ("overshoot", "undershoot", "status"):
            np.testing.assert_allclose(got[key], want[key], rtol=0, atol=1e-12)


def test_cli_montecarlo_streams_and_resumes(tmp_path, capsys):
    from jaxentry.cli import main  # noqa: PLC0415

    args = ["montecarlo", "--samples", "48", "--batch-size", "16", "--rtol", "1e-6",
            "--seed", "3", "--out", str(tmp_path / "db"), "--chunk-size", "16"]  # fmt: skip
    assert main([*args, "--output", str(tmp_path / "a.csv")]) == 0
    first = capsys.readouterr().out
    assert "48 samples, 48 ended normally" in first
    (tmp_path / "db" / "chunks" / "000002.npz").unlink()  # stopped before the last chunk
    assert main([*args, "--output", str(tmp_path / "b.csv")]) == 2  # no --resume: refused
    assert "pass --resume" in capsys.readouterr().err
    assert main([*args, "--resume", "--output", str(tmp_path / "b.csv")]) == 0
    assert (tmp_path / "b.csv").read_text() == (tmp_path / "a.csv").read_text()
    rows = (tmp_path / "a.csv").read_text().splitlines()
    assert rows[0] == "entry.speed,entry.flight_path_angle,peak_load_factor,peak_heat_rate,ok"
    assert len(rows) == 49 and all(r.endswith(",True") for r in rows[1:])
