"""The command line checks before it computes: each bad input exits 2 with the flag named,
no traceback, and no output file written (nothing is compiled for any of these)."""

from __future__ import annotations

import pytest

from jaxentry.cli import main

CASES = [
    # sweep
    (["sweep", "--speeds", "-6000", "8000", "3"], "--speeds MIN"),
    (["sweep", "--speeds", "6000", "8000", "2.5"], "--speeds N must be an integer"),
    (["sweep", "--speeds", "8000", "6000", "3"], "empty range"),
    (["sweep", "--angles", "-20", "-2", "0"], "--angles N must be an integer >= 1"),
    (["sweep", "--angles", "-120", "-2", "3"], "--angles MIN must lie in [-90, 90]"),
    (["sweep", "--nose-radius", "0"], "--nose-radius must be > 0 (m)"),
    (["sweep", "--ballistic-coefficient", "-5"], "--ballistic-coefficient must be > 0"),
    (["sweep", "--rtol", "0"], "--rtol must lie in"),
    (["sweep", "--planet", "earth_1963", "--altitude", "-1"], "--altitude must be > 0 (ft)"),
    (["sweep", "--config", "/nonexistent/sweep.toml"], "--config /nonexistent/sweep.toml"),
    # corridor
    (["corridor", "--speeds", "12000", "10000", "3"], "empty range"),
    (["corridor", "--speeds", "10000", "12000", "2.5"], "--speeds N must be an integer"),
    (["corridor", "--lift-to-drag", "-0.3"], "--lift-to-drag must lie in [0, 10]"),
    (["corridor", "--limit", "heat_rate"], "--limit heat_rate needs --limit-value"),
    (
        ["corridor", "--limit", "dynamic_pressure"],
        "--limit dynamic_pressure needs --limit-value (Pa in SI)",
    ),
    (["corridor", "--limit-value", "0"], "--limit-value must be > 0"),
    (["corridor", "--kind", "aerocapture"], "needs --target-apoapsis"),
    (["corridor", "--kind", "aerocapture", "--target-apoapsis", "-400000"], "--target-apoapsis"),
    (["corridor", "--tol-deg", "0"], "--tol-deg must be > 0 (deg)"),
    # fit
    (["fit", "--n-altitudes", "2"], "--n-altitudes must be >= 3"),
]


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_exits_2_naming_the_flag(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out_flags = [] if argv[0] == "fit" else ["--output", str(tmp_path / "out.csv")]
    rc = main(argv + out_flags)
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_an_unknown_planet_is_refused_by_argparse(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", "--planet", "pluto"])
    assert exc.value.code == 2
    assert "--planet" in capsys.readouterr().err


def test_help_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["corridor", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "(default: load_factor)" in out and "(default: 1e-06)" in out
    assert "ft/s for earth_1963" in out


@pytest.mark.parametrize("command", ["paper", "fit", "sweep", "corridor", "montecarlo"])
def test_every_subcommand_offers_progress_and_documents_its_flags(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--progress, --no-progress" in out
    assert "(default: when stderr is a terminal)" in out and "(default: None)" not in out


def test_paper_rejects_a_table_it_does_not_have(capsys):
    assert main(["paper", "--tables", "1", "5"]) == 2
    err = capsys.readouterr().err
    assert "--tables must be among [1, 2, 3, 4]; got 5" in err and "Traceback" not in err
