"""Declared dispersions (issue 12, item 2): distributions against scipy, one stream per
input, per-sample keys, density profiles, bootstrap intervals at their nominal coverage.

Everything here draws or resamples (no trajectory is flown), so it runs in the default
tier; the campaigns that fly the draws are in ``test_sensitivity.py`` (slow).
"""

from __future__ import annotations

import hashlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

import jaxentry as je
from jaxentry.dispersions import (
    Convergence,
    DensityProfile,
    Dispersions,
    Normal,
    TruncatedNormal,
    Uniform,
    bootstrap_interval,
    stream_id,
)

KEY = jax.random.key(2026)
N = 20_000


def _draws(dist, n=N, key=KEY):
    return np.asarray(Dispersions({"entry.speed": dist}).draw(key, np.arange(n))["entry.speed"])


@pytest.mark.parametrize(
    ("dist", "ref"),
    [
        (Normal(5.0, mean=1.0), stats.norm(1.0, 5.0)),
        (Uniform(-0.03, 0.05), stats.uniform(-0.03, 0.08)),
        # an asymmetric truncation, so a wrong mean or bound handling shows
        (TruncatedNormal(2.0, -1.0, 5.0, mean=0.5), stats.truncnorm(-0.75, 2.25, 0.5, 2.0)),
    ],
)
def test_distributions_against_scipy(dist, ref):
    x = _draws(dist)
    # Kolmogorov-Smirnov against scipy's distribution (fixed seed: a wrong law fails with
    # p far below 1e-3 at this N)
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3
    mean, std = dist.moments()
    np.testing.assert_allclose([mean, std], [ref.mean(), ref.std()], rtol=1e-12)
    se = std / np.sqrt(N)
    assert abs(x.mean() - mean) < 4 * se
    assert x.min() >= ref.support()[0] and x.max() <= ref.support()[1]


def test_one_stream_per_input_and_one_key_per_sample():
    a = Dispersions({"entry.speed": Normal(5.0), "entry.flight_path_angle": Normal(1e-3)})
    b = Dispersions(  # another input added, the order changed
        {
            "vehicle.area_over_mass": Uniform(-0.05, 0.05, relative=True),
            "entry.flight_path_angle": Normal(1e-3),
            "entry.speed": Normal(5.0),
        }
    )
    da, db = a.draw(KEY, np.arange(100)), b.draw(KEY, np.arange(100))
    for name in a.names:
        np.testing.assert_array_equal(da[name], db[name])
    # the inputs' streams are independent of each other
    assert abs(np.corrcoef(da["entry.speed"], da["entry.flight_path_angle"])[0, 1]) < 0.3
    # sample i is the same whatever else is drawn with it: a campaign in rounds, or split
    # over devices, draws exactly the samples of one block
    part = a.draw(KEY, np.array([7, 42, 99]))
    np.testing.assert_array_equal(part["entry.speed"], np.asarray(da["entry.speed"])[[7, 42, 99]])
    # another key, other draws; the stream number is a stable function of the name
    assert not np.array_equal(a.draw(jax.random.key(1), np.arange(100))["entry.speed"],
                              da["entry.speed"])  # fmt: skip
    assert stream_id("entry.speed") == stream_id(" entry.speed ") != stream_id("entry.Speed")
    digest = hashlib.blake2b(b"entry.speed", digest_size=4).digest()
    assert stream_id("entry.speed") == int.from_bytes(digest, "little")


def test_apply_adds_scales_and_perturbs_the_atmosphere():
    planet, vehicle, entry, _ = je.paper.case(3)
    problem = (planet, vehicle, entry, None)
    nodes = np.linspace(0.0, 600e3, 7)
    disp = Dispersions(
        {
            "entry.speed": Normal(50.0),
            "vehicle.area_over_mass": Uniform(-0.05, 0.05, relative=True),
            "planet.atmosphere": DensityProfile(0.1, 100e3, nodes),
        }
    )
    draws = {k: v[3] for k, v in disp.draw(KEY, np.arange(5)).items()}
    pl, veh, ent, _ = disp.apply(problem, draws)
    assert float(ent.speed) == float(entry.speed) + float(draws["entry.speed"])
    np.testing.assert_allclose(
        float(veh.area_over_mass),
        float(vehicle.area_over_mass) * (1 + float(draws["vehicle.area_over_mass"])),
        rtol=1e-15,
    )
    atm = pl.atmosphere
    assert isinstance(atm, je.atmosphere.Perturbed)
    f = np.asarray(draws["planet.atmosphere"])
    # exact at the nodes, held beyond them
    ratio = np.asarray(atm.density(nodes) / planet.atmosphere.density(nodes))
    np.testing.assert_allclose(np.log(ratio), f, rtol=0, atol=1e-13)
    beyond = atm.density(jnp.array([-1e3, 700e3])) / planet.atmosphere.density(
        jnp.array([-1e3, 700e3])
    )
    np.testing.assert_allclose(np.log(np.asarray(beyond)), f[[0, -1]], atol=1e-13)
    # between nodes: smooth (C1) and within the range of its neighbours' cubic
    mid = 0.5 * (nodes[2] + nodes[3])
    g = jax.grad(lambda h: jnp.log(atm.factor(h)))
    lo, hi = g(nodes[3] - 1e-3), g(nodes[3] + 1e-3)
    np.testing.assert_allclose(float(lo), float(hi), rtol=1e-4, atol=1e-12)
    assert np.isfinite(float(atm.density(mid)))
    # the table of samples names the profile's nodes
    cols, table = disp.columns(disp.draw(KEY, np.arange(5)))
    assert cols[0] == "entry.speed" and cols[2] == "planet.atmosphere@0"
    assert table.shape == (5, 2 + nodes.size)


def test_density_profile_covariance():
    nodes = np.array([0.0, 20e3, 40e3, 80e3])
    prof = DensityProfile(0.05, 30e3, nodes)
    f = np.asarray(Dispersions({"planet.atmosphere": prof}).draw(KEY, np.arange(N))[
        "planet.atmosphere"])  # fmt: skip
    d = (nodes[:, None] - nodes[None, :]) / 30e3
    want = 0.05**2 * np.exp(-0.5 * d * d)
    # sample covariance: standard error sqrt((s_ii s_jj + s_ij^2) / N) per entry
    se = np.sqrt((np.outer(np.diag(want), np.diag(want)) + want**2) / N)
    assert np.all(np.abs(np.cov(f, rowvar=False) - want) < 4 * se)
    assert abs(f.mean()) < 4 * 0.05 / np.sqrt(N)


@pytest.mark.parametrize("level", [0.9, 0.5])
def test_bootstrap_interval_covers_the_true_mean_at_its_nominal_rate(level):
    """400 independent samples of 60 from a skewed truncated normal (true mean known in
    closed form): the BCa interval must cover it at the nominal rate, within four binomial
    standard errors (0.9: 0.84-0.96; 0.5: 0.40-0.60). A 50 % interval checks that the
    level is honoured, not just that intervals are wide."""
    dist = TruncatedNormal(1.0, -0.5, 4.0)
    true = dist.moments()[0]
    reps, n = 400, 60
    x = _draws(dist, reps * n).reshape(reps, n)
    hits = 0
    for r in range(reps):
        _, lo, hi = bootstrap_interval(x[r], "mean", level=level, resamples=999, seed=r)
        hits += lo <= true <= hi
    rate = hits / reps
    sd = np.sqrt(level * (1 - level) / reps)
    assert abs(rate - level) < 4 * sd, rate


def test_bootstrap_percentile_and_statistics():
    x = _draws(Normal(1.0), 4000)
    est, lo, hi = bootstrap_interval(x, "p90")
    assert lo < est < hi
    assert lo < stats.norm.ppf(0.9) < hi  # the true 90th percentile, 1.2816
    est, lo, hi = bootstrap_interval(x, "std")
    assert lo < 1.0 < hi and hi - lo < 0.1
    assert bootstrap_interval(np.full(10, 3.0)) == (3.0, 3.0, 3.0)
    # the same seed, the same interval
    assert bootstrap_interval(x[:500], seed=4) == bootstrap_interval(x[:500], seed=4)


def test_bad_dispersions_are_refused_naming_the_argument():
    with pytest.raises(ValueError, match="Normal std must be a finite number > 0"):
        Normal(-1.0)
    with pytest.raises(ValueError, match="low < high"):
        Uniform(1.0, 0.0)
    with pytest.raises(ValueError, match="TruncatedNormal needs low < high"):
        TruncatedNormal(1.0, 2.0, 2.0)
    with pytest.raises(ValueError, match="correlation_length must be a finite number > 0"):
        DensityProfile(0.05, 0.0, [0.0, 1e3])
    with pytest.raises(ValueError, match="strictly increasing"):
        DensityProfile(0.05, 1e3, [1e3, 0.0])
    with pytest.raises(ValueError, match="must be a DensityProfile"):
        Dispersions({"planet.atmosphere": Normal(1.0)})
    with pytest.raises(ValueError, match="disperses 'planet.atmosphere' only"):
        Dispersions({"entry.speed": DensityProfile(0.05, 1e3, [0.0, 1e3])})
    with pytest.raises(TypeError, match=r"dispersions\['entry.speed'\] must be a distribution"):
        Dispersions({"entry.speed": 5.0})
    with pytest.raises(ValueError, match="must look like"):
        Dispersions({"speed": Normal(1.0)})
    with pytest.raises(ValueError, match="non-empty"):
        Dispersions({})
    with pytest.raises(ValueError, match="statistic must be"):
        bootstrap_interval([1.0, 2.0], "p101")
    with pytest.raises(ValueError, match="at least 2 finite"):
        bootstrap_interval([1.0, np.nan])
    with pytest.raises(ValueError, match="level must be in"):
        bootstrap_interval([1.0, 2.0], level=1.5)
    with pytest.raises(ValueError, match="half_width must be > 0"):
        Convergence("heat_load", half_width=0.0)
    with pytest.raises(ValueError, match="batch must be an int >= 2"):
        Convergence("heat_load", batch=1)


def test_monte_carlo_refuses_bad_campaigns_before_compiling():
    planet, vehicle, entry, _ = je.paper.case(3)
    args = (planet, vehicle, entry, KEY)
    disp = {"entry.speed": Normal(5.0)}
    with pytest.raises(ValueError, match="not both"):
        je.monte_carlo(*args, outputs=["heat_load"], dispersions=disp, std=[1.0])
    with pytest.raises(ValueError, match="until= needs dispersions="):
        je.monte_carlo(*args, parameters=["entry.speed"], outputs=["heat_load"], std=[1.0],
                       until=Convergence("heat_load"))  # fmt: skip
    with pytest.raises(ValueError, match="until.output must be one of"):
        je.monte_carlo(*args, outputs=["heat_load"], dispersions=disp,
                       until=Convergence("peak_load_factor"))  # fmt: skip
    with pytest.raises(ValueError, match="has no 'mass'"):
        je.monte_carlo(*args, outputs=["heat_load"], dispersions={"entry.mass": Normal(1.0)})
    with pytest.raises(ValueError, match="differ from the dispersions' inputs"):
        je.monte_carlo(*args, outputs=["heat_load"], dispersions=disp,
                       parameters=["entry.flight_path_angle"])  # fmt: skip
    with pytest.raises(ValueError, match="does not take out="):
        je.monte_carlo(*args, outputs=["heat_load"], dispersions=disp, out="x",
                       until=Convergence("heat_load"))  # fmt: skip


@pytest.mark.slow
def test_cli_campaign_of_declared_laws_stops_when_converged(tmp_path, capsys):
    """``jaxentry montecarlo`` with declared laws, a density profile and ``--until``: it
    stops at the first round whose interval meets the target, writes one CSV row per
    sample run (the profile's nodes as columns) and the convergence figure."""
    from jaxentry.cli import main  # noqa: PLC0415

    args = [
        "montecarlo", "--samples", "256", "--batch-size", "32", "--rtol", "1e-6",
        "--dispersion", "entry.speed", "normal", "20",
        "--dispersion", "vehicle.area_over_mass", "uniform", "-0.03", "0.03", "relative",
        "--density-profile", "0.05", "40000",
        "--until", "peak_heat_rate", "mean", "0.002", "--round-size", "32",
        "--output", str(tmp_path / "mc.csv"),
        "--convergence-figure", str(tmp_path / "conv.png"),
    ]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "mean of peak_heat_rate" in out and ": converged" in out, out
    rows = (tmp_path / "mc.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert header[:3] == ["entry.speed", "vehicle.area_over_mass", "planet.atmosphere@0"]
    m = len(rows) - 1
    assert m % 32 == 0 and 32 < m < 256, m
    assert f"after {m} samples" in out
    assert (tmp_path / "conv.png").stat().st_size > 10_000


def test_cli_declared_laws_from_a_config_file(tmp_path, capsys, monkeypatch):
    """The declared laws and the stop rule read from ``--config campaign.toml``, checked
    by flag before anything is compiled."""
    from jaxentry.cli import main  # noqa: PLC0415

    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "campaign.toml"
    cfg.write_text(
        'dispersion = [["entry.speed", "normal", "20"], '
        '["vehicle.area_over_mass", "uniform", "0.03", "-0.03", "relative"]]\n'
        'until = ["peak_heat_rate", "p99", "0.01"]\n'
    )
    assert main(["montecarlo", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "--dispersion vehicle.area_over_mass: Uniform needs low < high" in err, err
    cfg.write_text('dispersion = [["entry.speed", "normal", "20"]]\nuntil = ["x", "p99", "0.01"]\n')
    assert main(["montecarlo", "--config", str(cfg)]) == 2
    assert "--until OUTPUT must be one of --outputs" in capsys.readouterr().err
    assert not (tmp_path / "montecarlo.csv").exists()


# -- differentiable campaign statistics ---------------------------------------------------


def _campaign(theta, z):
    """A stand-in campaign with a known smooth dependence on a design parameter."""
    return theta[0] * jnp.exp(0.3 * z) + theta[1] ** 2 * z**2


def test_campaign_statistics_against_references():
    from scipy.stats.mstats import hdquantiles  # noqa: PLC0415

    from jaxentry.dispersions import (  # noqa: PLC0415
        campaign_mean,
        smooth_quantile,
        smoothed_probability,
        tail_expectation,
    )

    x = _draws(TruncatedNormal(1.0, -1.0, 4.0), 301)
    for q in (0.05, 0.5, 0.99):
        np.testing.assert_allclose(float(smooth_quantile(x, q)), hdquantiles(x, [q])[0],
                                   rtol=1e-12)  # fmt: skip
    # the mean of the largest 10 %: 30.1 runs, the 31st with weight 0.1
    s = np.sort(x)[::-1]
    want = (s[:30].sum() + 0.1 * s[30]) / 30.1
    np.testing.assert_allclose(float(tail_expectation(x, 0.1)), want, rtol=1e-13)
    np.testing.assert_allclose(float(tail_expectation(x, 1.0)), x.mean(), rtol=1e-13)
    assert float(smoothed_probability(x, 1.5, 1e-9)) == pytest.approx((x > 1.5).mean())
    np.testing.assert_allclose(float(campaign_mean(x)), x.mean(), rtol=1e-14)
    # failed runs (ok False, or NaN) are left out of every statistic
    bad = np.concatenate([x, [np.nan, 1e9]])
    ok = np.concatenate([np.ones(x.size, bool), [True, False]])
    np.testing.assert_allclose(float(smooth_quantile(bad, 0.9, ok)), hdquantiles(x, [0.9])[0],
                               rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(float(tail_expectation(bad, 0.1, ok)), want, rtol=1e-13)
    np.testing.assert_allclose(float(campaign_mean(bad, ok)), x.mean(), rtol=1e-14)
    # ... except a smoothed failure probability, where a failed run is a failure
    p = float(smoothed_probability(bad, 1.5, 1e-9, ok))
    assert p == pytest.approx(((x > 1.5).sum() + 2) / bad.size)
    with pytest.raises(ValueError, match="q must be in"):
        smooth_quantile(x, 1.0)
    with pytest.raises(ValueError, match="fraction must be in"):
        tail_expectation(x, 0.0)
    with pytest.raises(ValueError, match="width must be > 0"):
        smoothed_probability(x, 1.0, 0.0)


@pytest.mark.parametrize("stat", ["mean", "quantile", "tail", "probability"])
def test_campaign_statistic_gradients_match_central_differences(stat):
    """Common random numbers: the draws fixed, the statistic's gradient with respect to the
    design against central differences of the whole campaign (one failed run masked)."""
    from jaxentry import dispersions as d  # noqa: PLC0415

    z = jnp.asarray(_draws(Normal(1.0), 400))
    ok = jnp.arange(400) != 17
    fns = {
        "mean": lambda v: d.campaign_mean(v, ok),
        "quantile": lambda v: d.smooth_quantile(v, 0.99, ok),
        "tail": lambda v: d.tail_expectation(v, 0.05, ok),
        "probability": lambda v: d.smoothed_probability(v, 4.0, 0.5, ok),
    }

    def f(theta):
        v = _campaign(theta, z)
        return fns[stat](v.at[17].set(jnp.nan))  # run 17 failed: NaN, masked

    theta = jnp.array([1.3, 0.7])
    g = np.asarray(jax.grad(f)(theta))
    assert np.all(np.isfinite(g))
    for j in range(2):
        e = np.zeros(2)
        e[j] = 1e-6
        fd = (float(f(theta + e)) - float(f(theta - e))) / 2e-6
        np.testing.assert_allclose(g[j], fd, rtol=1e-6, atol=1e-9)
