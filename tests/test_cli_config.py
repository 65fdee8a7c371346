"""``--config`` files of ``jaxentry sweep`` / ``corridor``: clear errors, no tracebacks."""

from __future__ import annotations

import pytest

from jaxentry.cli import main
from jaxentry.cli._common import load_config


@pytest.mark.parametrize("cmd", ["sweep", "corridor"])
def test_missing_config_file_is_a_one_line_error(tmp_path, capsys, cmd):
    path = tmp_path / "nope.toml"
    assert main([cmd, "--config", str(path), "--output", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert err == f"jaxentry {cmd}: error: --config {path}: no such file\n"


@pytest.mark.parametrize("cmd", ["sweep", "corridor"])
def test_malformed_config_names_the_file(tmp_path, capsys, cmd):
    path = tmp_path / "bad.toml"
    path.write_text('planet = "mars"\nspeeds = [6000.0 7000.0]\n')
    assert main([cmd, "--config", str(path), "--output", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"jaxentry {cmd}: error: --config {path}: not valid TOML")
    assert "line" in err and "Traceback" not in err and err.count("\n") == 1


def test_load_config_reads_toml_and_reports_a_directory(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text('planet = "mars"\nspeeds = [1.0, 2.0, 3]\n')
    assert load_config(str(path)) == {"planet": "mars", "speeds": [1.0, 2.0, 3]}
    assert load_config(None) == {}
    with pytest.raises(ValueError, match=r"--config .*: cannot read it"):
        load_config(str(tmp_path))
