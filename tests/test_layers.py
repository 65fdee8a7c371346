"""The layers of ``docs/architecture.md``, enforced from the imports.

core < models < equations < solvers < studies < plot < cli: a module may import its own layer
and those below it, never above. ``jaxentry.plot`` (the figures) and ``jaxentry.cli`` are the
top layers, side by side: the command line draws its figures with ``jaxentry.plot``, nothing
else in the library imports either of them. The nevers: models never import solvers;
solvers never import studies; nothing in the library but the command line imports the
command line; nothing but the command line imports ``jaxentry.plot``; matplotlib is imported
only by ``jaxentry.plot`` and the command line; modules inside the layers never import the
public re-export modules (``jaxentry.aero`` and the like) or the package root, only the two
top layers may.
"""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import jaxentry

LAYERS = ("core", "models", "equations", "solvers", "studies", "plot", "cli")
TOP = ("plot", "cli")  # may import the package root and the public modules
RANK = {name: i for i, name in enumerate(LAYERS)}
PUBLIC = (
    "aero",
    "atmosphere",
    "planets",
    "programs",
    "guidance",
    "heating",
    "dispersions",
    "paper",
    "approximations",
    "problems",
)
PLOTTING = ("matplotlib",)
SRC = Path(jaxentry.__file__).parent


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path, root: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in ``path``, lazy ones included."""
    name = _module_name(path, root)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if node.module is None or node.level and not node.module:
                # "from . import x": each name is a module of that package
                out += [(node.lineno, f"{mod}.{a.name}") for a in node.names]
            else:
                out.append((node.lineno, mod))
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if len(parts) >= 2 and parts[0] == "jaxentry" and parts[1] in RANK:
        return parts[1]
    return None


def violations(root: Path) -> list[str]:
    """Every import of the package at ``root`` that breaks the layering."""
    found = []
    for path in sorted(root.rglob("*.py")):
        here = _module_name(path, root)
        layer = _layer(here)
        for line, mod in _imports(path, root):
            where = f"{path.relative_to(root)}:{line} imports {mod}"
            top = mod.split(".")[0]
            if top in PLOTTING and layer not in TOP:
                found.append(f"{where} (plotting outside jaxentry.plot and the command line)")
            if top != "jaxentry":
                continue
            target = _layer(mod)
            if target == "cli" and layer != "cli":
                found.append(f"{where} (the library never imports the command line)")
            if target == "plot" and layer not in TOP:
                found.append(f"{where} (only the command line imports jaxentry.plot)")
            if layer is None:
                continue  # the root and the public re-export modules may import any layer
            if target is None and layer not in TOP and mod != "jaxentry._config":
                found.append(f"{where} (a layer imports the package root or a public module)")
            elif target is not None and RANK[target] > RANK[layer]:
                found.append(f"{where} ({layer} may not import {target}, a higher layer)")
    return found


def test_the_package_keeps_its_layers():
    assert violations(SRC) == []


def test_every_private_module_sits_in_a_layer():
    top = sorted(p.name for p in SRC.glob("*.py"))
    assert top == sorted(["__init__.py", "_config.py"] + [f"{p}.py" for p in PUBLIC])
    for layer in LAYERS:
        assert (SRC / layer / "__init__.py").exists()


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "jaxentry"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__", "data"))
    return root


def _append(path: Path, line: str) -> None:
    path.write_text(path.read_text() + "\n" + line + "\n")


def test_an_upward_import_is_caught(tmp_path):
    root = _copy(tmp_path)
    _append(root / "models" / "_planet.py", "from ..solvers import _exact  # noqa")
    found = violations(root)
    assert len(found) == 1 and "models may not import solvers" in found[0]


def test_solvers_importing_studies_is_caught(tmp_path):
    root = _copy(tmp_path)
    _append(root / "solvers" / "_metrics.py", "def f():\n    from ..studies._sweep import sweep")
    found = violations(root)
    assert len(found) == 1 and "solvers may not import studies" in found[0]


def test_plotting_and_cli_imports_in_the_library_are_caught(tmp_path):
    root = _copy(tmp_path)
    _append(root / "studies" / "_corridor.py", "import matplotlib.pyplot as plt  # noqa")
    _append(root / "solvers" / "_exact.py", "from ..cli import _output  # noqa")
    _append(root / "__init__.py", "from .cli import main  # noqa")
    found = violations(root)
    assert len(found) == 4, found  # the cli import is also an upward one
    assert any("plotting outside jaxentry.plot and the command line" in f for f in found)
    assert sum("never imports the command line" in f for f in found) == 2


def test_plot_is_a_top_layer_beside_the_command_line(tmp_path):
    root = _copy(tmp_path)
    # allowed: plot imports matplotlib, the layers below and the package root; cli imports plot
    _append(root / "plot" / "_sweep.py", "def f():\n    import matplotlib.pyplot  # noqa")
    _append(root / "plot" / "_sweep.py", "from .. import planets  # noqa")
    _append(root / "plot" / "_sweep.py", "import jaxentry  # noqa")
    _append(root / "cli" / "_paper.py", "from ..plot import sweep_map  # noqa")
    assert violations(root) == []
    # refused: the library below it, the root or a public module importing plot; plot
    # importing the command line
    _append(root / "studies" / "_sweep.py", "def f():\n    from ..plot import sweep_map")
    _append(root / "__init__.py", "from . import plot  # noqa")
    _append(root / "planets.py", "import jaxentry.plot  # noqa")
    _append(root / "plot" / "_corridor.py", "from ..cli import _common  # noqa")
    found = violations(root)
    assert sum("only the command line imports jaxentry.plot" in f for f in found) == 3, found
    assert any("studies may not import plot" in f for f in found)
    assert any("plot may not import cli" in f for f in found)
    assert any("plot" in f and "never imports the command line" in f for f in found)
    assert len(found) == 6, found


def test_a_layer_importing_a_public_module_is_caught(tmp_path):
    root = _copy(tmp_path)
    _append(root / "studies" / "_fit.py", "from .. import programs  # noqa")
    _append(root / "solvers" / "_series.py", "import jaxentry.aero  # noqa")
    found = violations(root)
    assert len(found) == 2
    assert all("package root or a public module" in f for f in found)
