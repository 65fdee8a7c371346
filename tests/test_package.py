"""Packaging: one version, py.typed shipped, matplotlib optional (the ``plot`` extra)."""

from __future__ import annotations

import importlib.resources
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import jaxentry
from jaxentry.cli import main

PYPROJECT = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())


def test_version_is_the_pyproject_version():
    assert jaxentry.__version__ == PYPROJECT["project"]["version"]


def test_py_typed_ships():
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["jaxentry"]
    assert importlib.resources.files("jaxentry").joinpath("py.typed").is_file()


def test_matplotlib_is_an_optional_extra():
    deps = PYPROJECT["project"]["dependencies"]
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert not any(d.startswith("matplotlib") for d in deps)
    assert any(d.startswith("matplotlib") for d in extras["plot"])
    assert any(d.startswith("matplotlib") for d in extras["test"])


def test_import_jaxentry_does_not_import_matplotlib():
    code = "import sys, jaxentry, jaxentry.cli; assert 'matplotlib' not in sys.modules"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_figure_without_matplotlib_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if not installed
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    fig = tmp_path / "f.png"
    for cmd in ("sweep", "corridor"):
        out = tmp_path / f"{cmd}.csv"
        assert main([cmd, "--output", str(out), "--figure", str(fig)]) == 2
        err = capsys.readouterr().err
        assert f"jaxentry {cmd}: error: --figure needs matplotlib" in err
        assert 'pip install "jaxentry[plot]"' in err and "Traceback" not in err
        assert not out.exists() and not fig.exists()  # failed before any work
