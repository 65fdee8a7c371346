"""The ``jaxentry sweep`` and ``jaxentry corridor`` commands (small runs)."""

from __future__ import annotations

import csv
import json
import sys

import pytest

from jaxentry.cli import main


@pytest.mark.slow
def test_sweep_cli_writes_csv_and_figure(tmp_path):
    out, fig = tmp_path / "s.csv", tmp_path / "s.png"
    rc = main(["sweep", "--speeds", "6500", "7500", "2", "--angles", "-15", "-5", "2",
               "--output", str(out), "--figure", str(fig)])  # fmt: skip
    assert rc == 0 and fig.stat().st_size > 1000
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 4 and all(r["status_name"] == "HIT_FLOOR" for r in rows)
    # steeper and faster entries pull more g
    loads = {(float(r["entry.speed"]), round(float(r["entry.flight_path_angle_deg"]))):
             float(r["peak_load_factor"]) for r in rows}  # fmt: skip
    assert loads[(7500.0, -15)] > loads[(6500.0, -15)] > 0
    assert loads[(7500.0, -15)] > loads[(7500.0, -5)]


@pytest.mark.slow
@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib")
def test_corridor_cli_reads_toml_and_writes_json(tmp_path):
    cfg = tmp_path / "c.toml"
    # two limits: batched with the speeds and L/D (one row each)
    cfg.write_text(
        "speeds = [11000.0, 11000.0, 1]\nlift_to_drag = [0.3]\nlimit_value = [10.0, 12.0]\n"
    )
    out, fig = tmp_path / "c.json", tmp_path / "c.png"
    rc = main(["corridor", "--config", str(cfg), "--output", str(out), "--figure", str(fig)])
    assert rc == 0 and fig.stat().st_size > 1000
    rows = json.load(open(out))
    assert len(rows) == 2 and [r["limit_value"] for r in rows] == [10.0, 12.0]
    for r in rows:
        assert r["overshoot_status"] == r["undershoot_status"] == 0
        assert r["overshoot_roots"] == r["undershoot_roots"] == 1
        assert r["undershoot_deg"] < r["overshoot_deg"] < 0
    # the same overshoot; a higher limit allows a steeper entry
    assert rows[0]["overshoot_deg"] == rows[1]["overshoot_deg"]
    assert rows[1]["undershoot_deg"] < rows[0]["undershoot_deg"]


def test_cli_bad_input_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:  # argparse refuses a planet not among its choices
        main(["sweep", "--planet", "pluto", "--output", str(tmp_path / "x.csv")])
    assert exc.value.code == 2
    assert "--planet: invalid choice: 'pluto'" in capsys.readouterr().err
    cfg = tmp_path / "bad.toml"
    cfg.write_text("no_such_option = 1\n")
    if sys.version_info >= (3, 11):
        assert main(["corridor", "--config", str(cfg)]) == 2
        assert "unknown key" in capsys.readouterr().err
