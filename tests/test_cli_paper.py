"""The ``jaxentry paper`` command."""

import csv
import io
import json
import os
import subprocess
import sys

import pytest

from jaxentry.cli import main


@pytest.mark.slow
def test_paper_table_output(capsys):
    assert main(["paper", "--tables", "1"]) == 0
    out = capsys.readouterr().out
    assert "Table 1" in out and "printed_theta_deg" in out and "144345.0" in out


@pytest.mark.slow
def test_paper_csv_and_json(capsys):
    assert main(["paper", "--tables", "2", "--format", "csv"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert len(rows) == 4 and abs(float(rows[-1]["d_v_fps"])) < 13
    assert main(["paper", "--tables", "2", "--format", "json", "--variant", "printed"]) == 0
    data = json.loads(capsys.readouterr().out)
    # the printed C_D = 0.41 gives 26,367 ft/s at the bottom row (docs/paper-conventions.md)
    assert abs(data[-1]["exact_v_fps"] - 26_367) < 3


def test_console_script_reports_bad_input():
    r = subprocess.run(
        [sys.executable, "-m", "jaxentry.cli", "paper", "--tables", "7"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--tables must be among [1, 2, 3, 4]; got 7" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.slow
def test_paper_reports_progress_and_fills_the_compilation_cache(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
    env["JAXENTRY_CACHE_DIR"] = str(tmp_path / "cache")
    cmd = [sys.executable, "-m", "jaxentry.cli", "paper", "--tables", "1", "--no-series"]
    r = subprocess.run([*cmd, "--progress"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "solving table 1" in r.stderr and "table 1 done" in r.stderr
    assert "Table 1" in r.stdout
    assert any((tmp_path / "cache").iterdir())  # the second run loads from here
    # the compiled exact solve itself, loaded by the second run without tracing
    assert len(list((tmp_path / "cache" / "programs").glob("*.xla"))) == 1
    quiet = subprocess.run([*cmd, "--no-progress"], capture_output=True, text=True, env=env)
    assert quiet.returncode == 0 and quiet.stderr == ""
    assert quiet.stdout == r.stdout
