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


def test_paper_cases_share_one_aero_form_with_the_same_values():
    # jaxentry paper writes the constant C_L, C_D of Tables 1 and 2 in the polynomial
    # form of Tables 3 and 4, so that Tables 2-4 run one compiled program: same structure
    # as Table 3, and bit-identical solutions
    import jax

    import jaxentry as je
    from jaxentry.cli._paper import one_aero_form

    planet, vehicle, entry, alts = paper.case(2)
    shared = one_aero_form(vehicle, planet)
    table3 = paper.case(3)[1]
    assert jax.tree.structure(shared) == jax.tree.structure(table3)
    assert [x.shape for x in jax.tree.leaves(shared)] == [x.shape for x in jax.tree.leaves(table3)]
    assert one_aero_form(table3, planet) is table3
    for a, b in (
        (je.solve_exact(planet, vehicle, entry, altitudes=alts),
         je.solve_exact(planet, shared, entry, altitudes=alts)),
        (je.solve_series(planet, vehicle, entry, altitudes=alts, order=3),
         je.solve_series(planet, shared, entry, altitudes=alts, order=3)),
    ):  # fmt: skip
        np.testing.assert_array_equal(np.asarray(a.speed), np.asarray(b.speed))
        np.testing.assert_array_equal(
            np.asarray(a.flight_path_angle), np.asarray(b.flight_path_angle)
        )
        np.testing.assert_array_equal(np.asarray(a.time), np.asarray(b.time))


def test_paper_pads_every_table_to_one_shape_without_changing_a_value():
    # all four tables run at PADDED_ALTITUDES altitudes (one compiled exact solve and one
    # compiled series for the whole command); the rows equal unpadded solves
    import jaxentry as je
    from jaxentry.cli._paper import (
        PADDED_ALTITUDES,
        one_aero_form,
        padded_below,
        padded_between,
        paper_rows,
    )

    planet, vehicle, entry, alts = paper.case(3)
    alts = np.asarray(alts, float)
    below = padded_below(alts, PADDED_ALTITUDES)
    between, keep = padded_between(alts, PADDED_ALTITUDES)
    for padded in (below, between):
        assert padded.shape == (PADDED_ALTITUDES,) and np.all(np.diff(padded) < 0)
    np.testing.assert_array_equal(below[: len(alts)], alts)
    np.testing.assert_array_equal(between[keep], alts)
    assert between[-1] == alts[-1]  # the series' interval is unchanged
    seen = []  # the exact columns, handed over before the series is expanded
    rows = paper_rows(3, order=3, on_exact=seen.append)
    assert len(seen) == 1 and [list(r) for r in seen[0]] == [list(r)[:8] for r in rows]
    assert all(r.items() <= full.items() for r, full in zip(seen[0], rows, strict=True))
    shared = one_aero_form(vehicle, planet)
    exact = je.solve_exact(planet, shared, entry, altitudes=alts)
    s3 = je.solve_series(planet, shared, entry, altitudes=alts, order=3)
    np.testing.assert_array_equal([r["exact_v_fps"] for r in rows], np.asarray(exact.speed))
    np.testing.assert_array_equal([r["exact_theta_deg"] for r in rows], np.asarray(exact.theta_deg))
    np.testing.assert_allclose([r["series3_v_fps"] for r in rows], s3.speed, rtol=1e-13)
    np.testing.assert_allclose(
        [r["series3_theta_deg"] for r in rows], s3.theta_deg, rtol=1e-12, atol=1e-12
    )
