"""The streamed sweep's parts that need no long compilation: the lazy grid, the chunk
store (manifest, atomic files, formats), retries and failures, and the CLI's checks of
``--out``/``--resume``/``--distributed``."""

from __future__ import annotations

import json
import sys

import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.cli import main
from jaxentry.studies import _stream
from jaxentry.studies._store import ChunkStore, fingerprint


def test_grid_rows_are_the_meshgrid_in_c_order():
    a, b, c = np.array([1.0, 2.0]), np.array([10.0, 20.0, 30.0]), np.array([-1.0, -2.0])
    g = je.Grid({"x": a, "y": b, "z": c})
    A, B, C = np.meshgrid(a, b, c, indexing="ij")
    want = np.stack([A.ravel(), B.ravel(), C.ravel()], axis=1)
    assert g.shape == (12, 3) and len(g) == 12
    np.testing.assert_array_equal(g[:], want)
    np.testing.assert_array_equal(np.asarray(g), want)
    np.testing.assert_array_equal(g[3:9:2], want[3:9:2])
    np.testing.assert_array_equal(g[np.array([11, 0, -1])], want[[11, 0, -1]])
    view = g.rows(5, 10)
    np.testing.assert_array_equal(view[:], want[5:10])
    np.testing.assert_array_equal(view.rows(1, 3)[:], want[6:8])
    with pytest.raises(IndexError):
        g[np.array([12])]
    with pytest.raises(ValueError, match="axis 'y' has no values"):
        je.Grid({"x": a, "y": []})
    assert g.fingerprint_bytes() != je.Grid({"x": a, "y": b, "z": -c}).fingerprint_bytes()


def test_grid_names_are_checked_before_compiling():
    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0))
    entry = je.EntryState(120e3, 7000.0, -0.1)
    with pytest.raises(ValueError, match="axis 'speed' must name an input"):
        je.sweep(je.planets.EARTH, veh, entry, grid={"speed": [7000.0]})
    with pytest.raises(ValueError, match="axis 'entry.sped' names no scalar input"):
        je.sweep(je.planets.EARTH, veh, entry, grid={"entry.sped": [7000.0]})
    batched = je.EntryState(120e3, jnp.array([7000.0, 7100.0]), -0.1)
    with pytest.raises(ValueError, match="grid: the inputs must be scalars"):
        je.sweep(je.planets.EARTH, veh, batched, grid={"entry.flight_path_angle": [-0.1]})


def _manifest(**kw):
    m = dict(n=10, chunk_size=4, format="npz", fingerprint="abc", names=["a", "b"],
             shapes=[[], [2]], dtypes=["<f8", "<i4"])  # fmt: skip
    m.update(kw)
    return m


@pytest.mark.parametrize("fmt", ["npz", "parquet"])
def test_chunk_store_round_trip_and_layout(tmp_path, fmt):
    store = ChunkStore(tmp_path / "run", _manifest(format=fmt), resume=False)
    assert store.n_chunks == 3 and store.rows(2) == (8, 10)
    a = np.array([0.1, np.nan, 1e-300, -2.5])
    b = np.arange(8, dtype=np.int32).reshape(4, 2)
    store.write(1, [a, b])
    assert store.done() == {1}
    got = store.read(1)
    np.testing.assert_array_equal(got[0], a)  # bit for bit, the NaN in place
    assert got[0].dtype == a.dtype and got[1].dtype == b.dtype
    np.testing.assert_array_equal(got[1], b)
    with pytest.raises(ValueError, match="chunk 2: expected 2 leaves of 2 rows"):
        store.write(2, [a, b])
    # no temporary file is left beside the chunk
    assert sorted(p.name for p in (tmp_path / "run" / "chunks").iterdir()) == [f"000001.{fmt}"]


def test_chunk_store_refuses_another_run(tmp_path):
    ChunkStore(tmp_path, _manifest(), resume=False)
    with pytest.raises(FileExistsError, match="pass resume=True"):
        ChunkStore(tmp_path, _manifest(), resume=False)
    ChunkStore(tmp_path, _manifest(), resume=True)  # the same run: fine
    for key, value in (("fingerprint", "xyz"), ("n", 11), ("chunk_size", 8)):
        with pytest.raises(ValueError, match=f"holds a different sweep \\({key} "):
            ChunkStore(tmp_path, _manifest(**{key: value}), resume=True)
    with pytest.raises(ValueError, match="format must be one of"):
        ChunkStore(tmp_path / "other", _manifest(format="hdf5"), resume=False)


def test_fingerprint_sees_values_not_addresses():
    def f(x):
        return x

    tree = (je.Limits(), np.arange(3.0))
    assert fingerprint(tree, f) == fingerprint((je.Limits(), np.arange(3.0)), f)
    assert fingerprint(tree) != fingerprint((je.Limits(), np.arange(3.0) + 1e-16 * 0 + 1.0))
    assert fingerprint(np.zeros(2, np.float32)) != fingerprint(np.zeros(2, np.float64))


def _cheap(planet, vehicle, entry):  # a per-trajectory function that compiles in a moment
    return {"twice": 2.0 * entry.speed, "sum": entry.speed + entry.flight_path_angle}


def test_failing_chunk_is_retried_once_then_recorded(tmp_path, monkeypatch):
    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0))
    entry = je.EntryState(120e3, jnp.linspace(6000.0, 8000.0, 40), jnp.linspace(-0.3, -0.1, 40))
    kw = dict(fn=_cheap, batch_size=4, chunk_size=8)
    want = je.sweep(je.planets.EARTH, veh, entry, fn=_cheap, batch_size=4)
    tries: dict[int, int] = {}
    compute = _stream.ChunkJob.compute

    def flaky(self, k):
        tries[k] = tries.get(k, 0) + 1
        if k == 1 and tries[k] == 1:
            raise RuntimeError("a transient fault")
        if k == 3:
            raise RuntimeError("a persistent fault")
        return compute(self, k)

    monkeypatch.setattr(_stream.ChunkJob, "compute", flaky)
    out = tmp_path / "run"
    run = je.sweep(je.planets.EARTH, veh, entry, out=out, **kw)
    assert tries == {0: 1, 1: 2, 2: 1, 3: 2, 4: 1}  # retried once, each
    assert (run.computed, run.resumed, run.failed_rows) == (32, 0, 8)
    assert run.failed == {3: "RuntimeError: a persistent fault"}
    assert not run.complete
    failed = json.loads((out / "chunks" / "000003.failed.json").read_text())
    assert failed["rows"] == [24, 32] and failed["attempts"] == 2
    with pytest.raises(ValueError, match=r"1 of 5 chunks .* not written \(chunks \[3\]\)"):
        run.load()
    monkeypatch.setattr(_stream.ChunkJob, "compute", compute)  # the fault is mended
    again = je.sweep(je.planets.EARTH, veh, entry, out=out, resume=True, **kw)
    assert (again.computed, again.resumed, again.failed_rows) == (8, 32, 0)
    assert again.computed_chunks == (3,) and again.failed == {} and again.complete
    got = again.load()
    for name in ("twice", "sum"):
        np.testing.assert_array_equal(got.outputs[name], want.outputs[name])
    csv = tmp_path / "run.csv"
    again.to_csv(csv)
    lines = csv.read_text().splitlines()
    assert lines[0].split(",") == list(want.columns()) and len(lines) == 41
    last = dict(zip(lines[0].split(","), lines[40].split(","), strict=True))
    assert float(last["sum"]) == float(want.outputs["sum"][-1])  # full precision


def test_chunk_size_is_checked():
    veh = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.0, 1.0))
    entry = je.EntryState(120e3, jnp.linspace(6000.0, 8000.0, 8), -0.1)
    with pytest.raises(ValueError, match="chunk_size must be a multiple of batch_size = 4"):
        je.sweep(je.planets.EARTH, veh, entry, fn=_cheap, batch_size=4, chunk_size=6, out="x")
    with pytest.raises(ValueError, match="chunk_size must be an int >= 1"):
        je.sweep(je.planets.EARTH, veh, entry, fn=_cheap, batch_size=4, chunk_size=0, out="x")
    with pytest.raises(ValueError, match="resume and chunk_size are for a streamed sweep"):
        je.sweep(je.planets.EARTH, veh, entry, fn=_cheap, resume=True)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--resume"], "--resume needs --out DIR"),
        (["--chunk-size", "128"], "--chunk-size needs --out DIR or --distributed"),
        (["--out", "D", "--chunk-size", "100"], "--chunk-size must be a multiple of --batch-size"),
        (["--coordinator", "h:1"], "need --distributed"),
        (["--distributed", "--coordinator", "h:1"], "go together"),
        (["--distributed", "--coordinator", "h:1", "--num-processes", "2", "--process-id", "2"],
         r"--process-id must lie in \[0, 1\]"),
        (["--distributed", "--coordinator", "nohost", "--num-processes", "2",
          "--process-id", "0"], "--coordinator must be HOST:PORT"),
    ],
)  # fmt: skip
def test_cli_stream_flags_are_checked(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *args, "--output", "s.csv"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert __import__("re").search(message, err), err
    assert not (tmp_path / "s.csv").exists()


def test_cli_refuses_to_overwrite_a_run(tmp_path, capsys):
    ChunkStore(tmp_path / "run", _manifest(), resume=False)
    assert main(["sweep", "--out", str(tmp_path / "run"), "--output", str(tmp_path / "s.csv")]) == 2
    assert "already holds a run: pass --resume" in capsys.readouterr().err
    assert not (tmp_path / "s.csv").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--samples", "1"], "--samples must be an integer >= 2"),
        (["--disperse", "entry.speed", "-1"], "--disperse entry.speed STD must be >= 0"),
        (["--disperse", "entry.speed", "1", "--disperse", "entry.speed", "2"], "given twice"),
        (["--disperse", "entry.sped", "1"], "--disperse 'entry.sped'"),
        (["--resume"], "--resume needs --out DIR"),
        (["--angle", "-95"], r"--angle must lie in \[-90, 90\]"),
        (["--dispersion", "entry.speed", "gamma", "1"], "--dispersion entry.speed: the law"),
        (["--dispersion", "entry.speed", "uniform", "1"], "uniform takes 2 number"),
        (["--dispersion", "entry.speed", "normal", "x"], "normal: not numbers"),
        (["--dispersion", "entry.speed", "normal", "-1"], "Normal std must be a finite"),
        (
            ["--dispersion", "entry.speed", "normal", "1", "--disperse", "entry.speed", "1"],
            "do not mix",
        ),
        (["--dispersion", "entry.sped", "normal", "1"], "--dispersion 'entry.sped'"),
        (["--density-profile", "0.05", "-1"], "--density-profile LENGTH must be > 0"),
        (
            ["--until", "heat_load", "mean", "0.01", "--dispersion", "entry.speed", "normal", "1"],
            "--until OUTPUT must be one of --outputs",
        ),
        (["--until", "peak_heat_rate", "mean", "0.01"], "--until needs declared laws"),
        (
            ["--until", "peak_heat_rate", "p200", "0.01", "--density-profile", "0.05", "1e4"],
            "--until: statistic must be",
        ),
        (["--convergence-figure", "c.png"], "--convergence-figure needs --until"),
    ],
)
def test_cli_montecarlo_bad_input(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(["montecarlo", *args, "--output", "mc.csv"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and __import__("re").search(message, err), err
    assert not (tmp_path / "mc.csv").exists()


def test_cli_montecarlo_writes_parquet_equal_to_its_csv(tmp_path):
    # the writer of `jaxentry montecarlo --output`: the .parquet table holds what the CSV
    # holds, at full precision, a failed sample's outputs null
    import csv  # noqa: PLC0415
    import types  # noqa: PLC0415

    import pyarrow.parquet as pq  # noqa: PLC0415

    from jaxentry.cli._montecarlo import _write  # noqa: PLC0415

    rng = np.random.default_rng(3)
    mc = types.SimpleNamespace(
        samples=rng.normal(size=(5, 2)) * 1e3 + 7000.0,
        values=rng.normal(size=(5, 3)),
        ok=np.array([True, True, False, True, True]),
        parameter_names=("entry.speed", "entry.flight_path_angle"),
        output_names=("peak_load_factor", "peak_heat_rate", "heat_load"),
    )
    mc.values[2] = np.nan
    _write(mc, str(tmp_path / "mc.csv"))
    _write(mc, str(tmp_path / "mc.parquet"))
    table = pq.read_table(tmp_path / "mc.parquet").to_pydict()
    with open(tmp_path / "mc.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(table) == [*mc.parameter_names, *mc.output_names, "ok"] == list(rows[0])
    for i, row in enumerate(rows):
        for name in (*mc.parameter_names, *mc.output_names):
            want = float(row[name]) if row[name] else None
            assert table[name][i] == want, (name, i)
        assert table["ok"][i] == (row["ok"] == "True")
    assert table["heat_load"][2] is None and table["ok"][2] is False
    np.testing.assert_array_equal(table["peak_heat_rate"][:2], mc.values[:2, 1])


def test_cli_montecarlo_parquet_without_pyarrow_is_named(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow -> ImportError
    assert main(["montecarlo", "--output", "mc.parquet"]) == 2
    err = capsys.readouterr().err
    assert "--output *.parquet needs pyarrow" in err and "Traceback" not in err, err
    assert not (tmp_path / "mc.parquet").exists()
