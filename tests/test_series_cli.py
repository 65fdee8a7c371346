"""``jaxentry paper`` with the series columns."""

import csv
import io
import json

import numpy as np

from jaxentry import paper
from jaxentry.cli import main


def test_paper_series_columns_csv(capsys):
    assert main(["paper", "--tables", "1", "--format", "csv", "--order", "3"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    tab = paper.table(1)
    assert len(rows) == len(tab.altitude)
    printed = np.array([float(r["printed_series_v_fps"]) for r in rows])
    np.testing.assert_array_equal(printed, tab.series_speed)
    exact = np.array([float(r["exact_v_fps"]) for r in rows])
    s2 = np.array([float(r["series2_v_fps"]) for r in rows])
    d2 = np.array([float(r["d_series2_v_fps"]) for r in rows])
    d3 = np.array([float(r["d_series3_v_fps"]) for r in rows])
    np.testing.assert_allclose(d2, s2 - exact, atol=0.2)  # csv rounds to 0.1 ft/s above 1000
    # order 3 is closer to the exact solve than order 2 at the bottom row: 71 -> 32 ft/s against
    # the full exact solve shown here (62 -> 23 against the reduced; docs/paper-conventions.md)
    assert abs(d3[-1]) < abs(d2[-1]) and abs(d2[-1]) > 20
    assert abs(float(rows[-1]["d_printed_series_v_fps"]) - (29_458 - exact[-1])) < 0.2


def test_paper_no_series_and_json(capsys):
    assert main(["paper", "--tables", "1", "--format", "json", "--no-series"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "series2_v_fps" not in data[0] and "exact_v_fps" in data[0]
    assert main(["paper", "--tables", "1", "--order", "3"]) == 0
    out = capsys.readouterr().out
    assert "Table 1, series (reduced equations" in out and "d_series3_v_fps" in out
