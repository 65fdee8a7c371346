"""The ``jaxentry paper`` command."""

import csv
import io
import json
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
    assert r.returncode == 2 and "n must be one of" in r.stderr
