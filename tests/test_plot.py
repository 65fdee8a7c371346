"""jaxentry.plot: every figure renders to a PNG, with its axes labelled in unit words.

The quick tests draw hand-built results (the result types are plain pytrees or
dataclasses): they check the drawing, not the solvers. The notebooks (tests/test_notebooks.py,
run in CI) draw every one of these figures from real solves.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")  # the test's choice; the library never picks a backend
import matplotlib.pyplot as plt  # noqa: E402

import jaxentry as je  # noqa: E402
import jaxentry.plot as jp  # noqa: E402
from jaxentry.studies._corridor import Corridor  # noqa: E402

EARTH, EARTH_1963 = je.planets.EARTH, je.planets.EARTH_1963
VEHICLE = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.3, 1.0), nose_radius=0.5)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _png(fig, tmp_path, name: str) -> None:
    path = tmp_path / f"{name}.png"
    fig.savefig(path, dpi=50)
    assert path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _labels(fig) -> str:
    return " | ".join(f"{a.get_xlabel()} / {a.get_ylabel()}" for a in fig.axes)


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


# -- hand-built results ---------------------------------------------------------------------
def _metrics(outcome) -> je.Metrics:
    n = len(outcome)
    rng = np.random.default_rng(0)
    fields = {f.name: rng.uniform(1.0, 2.0, n) for f in dataclasses.fields(je.Metrics)}
    fields |= {
        "outcome": np.asarray(outcome),
        "status": np.where(np.asarray(outcome) == je.Outcome.FAILED, je.Status.MAX_STEPS, 2),
        "peak_load_speed": np.linspace(5e3, 11e3, n),
        "peak_load_altitude": np.linspace(40e3, 110e3, n),
        "peak_load_factor": np.linspace(2.0, 30.0, n),
    }
    failed = np.asarray(outcome) == je.Outcome.FAILED
    for k in ("peak_load_speed", "peak_load_altitude", "peak_load_factor"):
        fields[k] = np.where(failed, np.nan, fields[k])
    return je.Metrics(**fields)


def _sweep_result(outcome) -> je.SweepResult:
    n = len(outcome)
    entry = je.EntryState.from_degrees(np.full(n, 120e3), np.linspace(6e3, 12e3, n),
                                       np.linspace(-12.0, -2.0, n))  # fmt: skip
    return je.SweepResult(_metrics(outcome), (None, None, entry), n, 0.0)


def _trajectory(n: int = 40) -> je.Trajectory:
    t = np.linspace(0.0, 300.0, n)
    h = 120e3 * np.exp(-t / 120.0)
    v = 7500.0 * np.exp(-((t / 150.0) ** 2))
    g = np.deg2rad(-5.0) * np.ones(n)
    z = np.zeros(n)
    return je.Trajectory(h, v, g, t, z, z, np.ones(n, bool), np.asarray(0), h[-1], v[-1],
                         g[-1], t[-1], 0.0)  # fmt: skip


def _corridor(n: int = 4) -> Corridor:
    over = np.linspace(-4.0, -5.0, n)
    over[0] = np.nan  # a bound not found: left out
    under = np.linspace(-6.5, -7.0, n)
    zero = np.zeros(n, int)
    return Corridor(np.deg2rad(over), np.deg2rad(under), zero, zero, zero * 0.0, zero * 0.0,
                    zero + 1, zero + 1)  # fmt: skip


def _monte_carlo(n: int = 64):
    rng = np.random.default_rng(1)
    names = ("peak_heat_rate", "angle@60000")
    mean, std = np.array([1.2e6, -0.05]), np.array([3e4, 1e-3])
    values = mean + std * rng.standard_normal((n, 2))
    values[0] = np.nan  # a failed sample: not in the histograms
    ok = np.isfinite(values).all(1)
    cov = np.cov(values[ok].T)
    mc = je.MonteCarloResult(
        samples=rng.standard_normal((n, 1)), values=values, ok=ok, mean=values[ok].mean(0),
        std=values[ok].std(0, ddof=1), covariance=cov, percentiles={}, output_names=names,
        parameter_names=("entry.speed",),
    )  # fmt: skip
    lc = je.LinearCovariance(mean, np.diag(std**2), std, np.ones((2, 1)), names, ("entry.speed",))
    return mc, lc


# -- quick ----------------------------------------------------------------------------------
def test_import_jaxentry_plot_does_not_import_matplotlib():
    code = "import sys, jaxentry.plot; assert 'matplotlib' not in sys.modules"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_units_come_from_the_planet():
    assert jp.units_of(EARTH) is jp.SI and jp.units_of(je.planets.MARS) is jp.SI
    assert jp.units_of(EARTH_1963) is jp.FT_SLUG_S
    assert jp.units_of(None) is jp.SI and jp.units_of(EARTH, "ft-slug-s") is jp.FT_SLUG_S
    odd = je.Planet(1.0, 1.0, je.atmosphere.Exponential(1.0, 0.01), standard_gravity=1.0)
    with pytest.raises(ValueError, match="units="):
        jp.units_of(odd)
    with pytest.raises(ValueError, match="SI"):
        jp.units_of(EARTH, "furlongs")
    # a heating model in its own units (Betts' Shuttle rate, BTU/(ft^2 s)): shown as given
    from jaxentry.plot._units import quantity

    btu = jp.FT_SLUG_S_BTU

    assert quantity("peak_heat_rate", btu) == ("peak heat rate [BTU/(ft²·s)]", 1.0)
    assert quantity("heat_load", btu) == ("heat load [BTU/ft²]", 1.0)
    # ft-slug-s power per area is ft-lbf/(ft^2 s): 778.169 of them make one BTU/(ft^2 s)
    label, factor = quantity("peak_heat_rate", jp.FT_SLUG_S)
    assert label == "peak heat rate [BTU/(ft²·s)]" and abs(factor * 778.169262 - 1) < 1e-12
    assert btu.altitude == jp.FT_SLUG_S.altitude
    assert jp.SI.with_heat(("MW/m²", 1e-6)).heat_load == jp.SI.heat_load


def test_sweep_map_marks_every_outcome(tmp_path):
    oc = je.Outcome
    outcome = [oc.CAPTURED] * 5 + [oc.SKIP_REENTRY] * 3 + [oc.ESCAPED, oc.FAILED, oc.FAILED]
    fig = jp.sweep_map(_sweep_result(outcome), planet=EARTH)
    _png(fig, tmp_path, "sweep")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "speed at peak load [km/s]"
    assert ax.get_ylabel() == "altitude at peak load [km]"
    legend = _legend(ax)
    assert "captured: 5" in legend and "skipped out (bound: re-enters): 3" in legend
    assert "skipped out (unbound: escaped): 1" in legend
    assert "failed: 2 (at their entry state)" in legend
    # coloured by a metric: a colour bar with its unit, markers still by outcome
    fig = jp.sweep_map(_sweep_result(outcome), planet=EARTH, color="peak_load_factor")
    _png(fig, tmp_path, "sweep_colour")
    assert fig.axes[1].get_ylabel() == "peak load factor [g]"
    # ft-slug-s
    fig = jp.sweep_map(_sweep_result(outcome), planet=EARTH_1963)
    assert "[ft/s]" in fig.axes[0].get_xlabel() and "[1000 ft]" in fig.axes[0].get_ylabel()


def test_histories_with_and_without_a_nose_radius(tmp_path):
    fig = jp.histories(_trajectory(), EARTH, VEHICLE)
    _png(fig, tmp_path, "histories")
    top, bottom = fig.axes
    assert top.get_ylabel() == "load factor [g]" and bottom.get_ylabel() == "heat rate [W/cm²]"
    assert bottom.get_xlabel() == "time since entry [s]"
    bare = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.3, 1.0))
    fig = jp.histories(_trajectory(), EARTH, bare, against="altitude")
    _png(fig, tmp_path, "histories_bare")
    (ax,) = fig.axes
    assert jp._histories.NO_NOSE_RADIUS in ax.get_title()
    assert ax.get_xlabel() == "altitude [km]" and ax.xaxis_inverted()
    # the formulas: load factor of the library's own function at the first point
    vals = jp.history_values(_trajectory(), EARTH, VEHICLE)
    rho = EARTH.atmosphere.density(vals["altitude"][0])
    n0 = je.load_factor(EARTH, VEHICLE, rho, vals["speed"][0], 0.3, 1.0)
    q0 = je.heat_rate(EARTH, VEHICLE, rho, vals["speed"][0])
    np.testing.assert_allclose(vals["load_factor"][0], n0, rtol=1e-12)
    np.testing.assert_allclose(vals["heat_rate"][0], q0, rtol=1e-12)


def test_histories_refuses_a_batch():
    tr = _trajectory()
    batch = je.Trajectory(*(np.stack([x, x]) for x in (tr.altitude, tr.speed)),
                          *(np.stack([x, x]) for x in (tr.flight_path_angle, tr.time)),
                          tr.downrange, tr.heat_integral, tr.reached, tr.status,
                          tr.final_altitude, tr.final_speed, tr.final_flight_path_angle,
                          tr.final_time, tr.final_downrange)  # fmt: skip
    with pytest.raises(ValueError, match="one trajectory"):
        jp.histories(batch, EARTH, VEHICLE)


def test_corridor_plot_names_limit_vehicle_planet(tmp_path):
    speeds = np.linspace(9e3, 12e3, 4)
    fig = jp.corridor_plot(speeds, _corridor(), limit_value=10.0, vehicle=VEHICLE, planet=EARTH)
    _png(fig, tmp_path, "corridor")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "entry speed [km/s]"
    assert ax.get_ylabel() == "entry flight-path angle [deg]"
    title = ax.get_title()
    assert "Entry corridor, peak load factor ≤ 10 g" in title
    assert "B = 100 kg/m², L/D 0.3, nose 0.5 m" in title and "Earth" in title
    assert len(ax.collections) == 1  # the shaded corridor
    fig = jp.corridor_plot(speeds, _corridor(), kind="aerocapture", target_apoapsis=2000e3,
                           vehicle="capsule", planet=EARTH)  # fmt: skip
    assert "Aerocapture corridor, target apoapsis 2,000 km" in fig.axes[0].get_title()
    with pytest.raises(ValueError, match="one length"):
        jp.corridor_plot(speeds[:2], _corridor())


def test_series_convergence_from_given_solutions(tmp_path):
    planet, vehicle, entry, alts = je.paper.case(1)
    assert alts[0] == entry.altitude
    n, order, eps = alts.size, 3, 0.01
    # eps^k y_k = (eps / 10)^k in speed and cos(theta) below the entry (a geometric series);
    # the exact solution is the whole series' sum
    r = eps * 0.1
    y0 = np.stack([np.full(n, 1.0), np.full(n, 0.9), *np.zeros((3, n))], -1)
    yk = np.full((n, 5), 0.1) * (np.arange(n) > 0)[:, None]
    terms = np.stack([y0] + [yk**k for k in range(1, order + 1)])
    st = je.SeriesTerms(s=np.zeros(n), eps=np.asarray(eps), terms=terms)
    total = np.where(np.arange(n) > 0, r / (1 - r), 0.0)
    exact = dataclasses.replace(
        _trajectory(n),
        speed=(1.0 + total) * float(planet.circular_speed),
        flight_path_angle=-np.arccos(0.9 + total),
    )
    fig = jp.series_convergence(planet, vehicle, entry, alts, orders=range(1, order + 1),
                                terms=st, exact=exact)  # fmt: skip
    _png(fig, tmp_path, "series")
    assert fig.axes[0].get_xlabel() == "|speed error| [ft/s]"
    assert fig.axes[0].get_ylabel() == "altitude [1000 ft]"
    assert fig.axes[1].get_xlabel() == "|flight-path angle error| [deg]"
    errors = jp.series_errors(planet, vehicle, entry, alts, orders=(1, 2), terms=st, exact=exact)
    dv1, dv2 = errors[1][0][1:], errors[2][0][1:]
    assert np.all(dv2 < dv1)  # the error falls with order


def test_monte_carlo_hist_and_scatter(tmp_path):
    mc, lc = _monte_carlo()
    fig = jp.monte_carlo_hist(mc, linear=lc, planet=EARTH)
    _png(fig, tmp_path, "mc_hist")
    a, b = fig.axes
    assert a.get_xlabel() == "peak heat rate [W/cm²]"
    assert b.get_xlabel() == "flight-path angle at 60 km [deg]"
    assert "Monte Carlo (N = 63)" in _legend(a) and "linear covariance" in _legend(a)
    fig = jp.monte_carlo_scatter(mc, "peak_heat_rate", 1, linear=lc, planet=EARTH)
    _png(fig, tmp_path, "mc_scatter")
    ax = fig.axes[0]
    assert "[W/cm²]" in ax.get_xlabel() and "[deg]" in ax.get_ylabel()
    assert {"sample covariance", "linear covariance"} <= set(_legend(ax))
    # the 1-sigma ellipse of a diagonal covariance spans mean +- std on each axis
    x, y = jp._monte_carlo.ellipse([0.0, 0.0], np.diag([4.0, 1.0]), 1.0)
    np.testing.assert_allclose([x.max(), y.max()], [2.0, 1.0], rtol=1e-3)
    with pytest.raises(ValueError, match="not one of the outputs"):
        jp.monte_carlo_scatter(mc, "downrange", 0)


def test_axes_arguments_draw_into_a_given_figure(tmp_path):
    fig, axs = plt.subplots(2, 3, figsize=(12, 6))
    mc, lc = _monte_carlo()
    assert jp.corridor_plot(np.linspace(9e3, 12e3, 4), _corridor(), ax=axs[0, 0]) is fig
    assert jp.histories(_trajectory(), EARTH, VEHICLE, axes=axs[:, 1]) is fig
    assert jp.monte_carlo_hist(mc, outputs=[0], axes=[axs[0, 2]]) is fig
    assert jp.monte_carlo_scatter(mc, 0, 1, ax=axs[1, 2]) is fig
    assert jp.sweep_map(_sweep_result([0, 1, 2]), ax=axs[1, 0]) is fig
    _png(fig, tmp_path, "grid")


# -- real, small solves -------------------------------------------------------------------


def test_three_dof_outputs_are_labelled_in_degrees_and_km():
    from jaxentry.plot._units import quantity, units_of

    u = units_of(EARTH)
    assert quantity("final_latitude", u) == ("final latitude [deg]", pytest.approx(57.29578, 1e-6))
    assert quantity("final_heading", u)[0] == "final heading [deg]"
    label, scale = quantity("crossrange", u)
    assert label == "crossrange [km]" and scale == pytest.approx(1e-3)


def test_footprint_places_the_end_points_about_the_target(tmp_path):
    rng = np.random.default_rng(3)
    v = np.column_stack([rng.normal(2e3, 4e3, 50), rng.normal(-1e3, 1e3, 50)])
    ok = np.ones(50, bool)
    ok[:3] = False
    v[~ok] = np.nan
    good = v[ok]
    mc = je.MonteCarloResult(
        samples=np.zeros((50, 1)), values=v, ok=ok, mean=good.mean(0), std=good.std(0),
        covariance=np.cov(good.T), percentiles={}, output_names=("range_error",
        "crossrange_error"), parameter_names=("x",),
    )  # fmt: skip
    fig = jp.footprint(mc, planet=EARTH)
    _png(fig, tmp_path, "footprint")
    ax = fig.axes[0]
    # crossrange across, range error up, in km
    np.testing.assert_allclose(ax.collections[0].get_offsets(), good[:, ::-1] / 1e3)
    assert ax.get_xlabel() == "crossrange error [km]"
    assert "range error" in ax.get_ylabel() and "[km]" in ax.get_ylabel()
    p99 = np.percentile(np.hypot(*good.T), 99) / 1e3
    assert "47 flights (3 did not reach the end)" in ax.get_title()
    assert f"p99 {p99:.3g} km" in ax.get_title()
    assert "target" in _legend(ax)
    with pytest.raises(ValueError, match="downrange: 'downrange' is not one of the outputs"):
        jp.footprint(mc, downrange="downrange")
