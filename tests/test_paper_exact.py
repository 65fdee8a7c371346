"""The exact solver against the paper's printed exact columns (Tables 1-4)."""

import numpy as np
import pytest

import jaxentry as je


@pytest.mark.parametrize("n", je.paper.CASES)
def test_exact_columns_match_printed_tables(n):
    planet, vehicle, entry, altitudes = je.paper.case(n)
    tab = je.paper.table(n)
    tr = je.solve_exact(planet, vehicle, entry, altitudes=altitudes)
    assert int(tr.status) == je.Status.REACHED
    assert np.all(np.asarray(tr.reached))
    np.testing.assert_allclose(np.asarray(tr.altitude), altitudes, rtol=1e-9)
    d_theta = np.abs(np.asarray(tr.theta_deg) - tab.exact_theta_deg)
    d_speed = np.abs(np.asarray(tr.speed) / tab.exact_speed - 1)
    assert d_theta.max() < 0.006, d_theta
    assert d_speed.max() < 5e-4, d_speed


@pytest.mark.slow
def test_printed_variant_differs_as_documented():
    # docs/paper-conventions.md: with the printed C_D = 0.41, Table 2's bottom speed is
    # 26,367 ft/s, not 26,402; with the literal density variable, Tables 3-4 are off by
    # ~0.17 deg.
    planet, vehicle, entry, alts = je.paper.case(2, variant="printed")
    tr = je.solve_exact(planet, vehicle, entry, altitudes=alts)
    assert abs(float(tr.speed[-1]) - 26_367) < 3
    for n in (3, 4):
        planet, vehicle, entry, alts = je.paper.case(n, variant="printed")
        tr = je.solve_exact(planet, vehicle, entry, altitudes=alts)
        off = abs(float(tr.theta_deg[-1]) - je.paper.table(n).exact_theta_deg[-1])
        assert 0.1 < off < 0.3


def test_paper_case_arguments():
    with pytest.raises(ValueError, match="n must be one of"):
        je.paper.case(5)
    with pytest.raises(ValueError, match="variant must be one of"):
        je.paper.case(1, variant="nope")
    tab = je.paper.table(1)
    assert tab.altitude[0] == 300_000 and np.all(np.diff(tab.altitude) < 0)
    assert "0.406" in je.paper.describe(2) and "0.41" in je.paper.describe(2, "printed")


def test_paper_constants():
    planet = je.planets.EARTH_1963
    # circular speed sqrt(g0 R) = 25,933 ft/s and v_e = 1.1568 (docs/paper-conventions.md)
    assert abs(float(planet.circular_speed) - 25_933) < 1
    assert abs(30_000 / float(planet.circular_speed) - 1.1568) < 1e-4
    _, vehicle, entry, _ = je.paper.case(1)
    prob = je.EntryProblem(planet, vehicle, entry)
    assert abs(float(prob.eps) - 1.1482e-3) < 1e-7
