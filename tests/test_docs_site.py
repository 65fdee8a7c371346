"""The documentation site (mkdocs.yml, docs/): every Python example on its guide pages runs
as written, each in a fresh module namespace, and ``mkdocs build --strict`` succeeds.

The examples that solve something compile JAX programs: they are marked slow and run only
with ``JAXENTRY_DOCS_EXAMPLES=1`` (.ci/run sets it for the slow tier); the ones that only build
models, and the structural checks, are quick.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest
from test_layers import PUBLIC

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CONFIG = ROOT / "mkdocs.yml"
# the guide pages (the API pages hold no examples; architecture, extending and
# paper-conventions are tested by tests/test_docs.py and the paper tests)
PAGES = (
    "index.md",
    "getting-started.md",
    "physics.md",
    "sweeps.md",
    "corridors.md",
    "fitting.md",
    "sensitivities.md",
    "three-dof.md",
    "guidance.md",
    "cluster.md",
    "benchmarks.md",
)
STUDY_PAGES = ("sweeps.md", "corridors.md", "fitting.md", "sensitivities.md")
# the public namespaces, one API page each: the package's public modules (the one list,
# in tests/test_layers.py) and the plot layer
_NAMESPACES = (*PUBLIC, "plot")
# a block that calls one of these compiles a solve: slow
_SOLVES = re.compile(
    r"\bje\.(solve_exact|solve_series|series_terms|metrics|sweep|corridor|fit_lift_program"
    r"|optimise_program|sensitivities|monte_carlo|fly_guided|tracking_reference)\("
    r"|\.solve\("  # an OptimalEntryProblem of jaxentry.problems: optimise_program
)


def _blocks(page: str) -> list[tuple[str, str]]:
    """(id, code) of every ```python block of ``page``: the id names the section."""
    text = (DOCS / page).read_text()
    out = []
    for k, match in enumerate(re.finditer(r"```python\n(.*?)```", text, flags=re.S)):
        headings = re.findall(r"^#+ (.+)$", text[: match.start()], flags=re.M)
        section = re.sub(r"\W+", "-", headings[-1].lower()).strip("-") if headings else "top"
        out.append((f"{page[:-3]}:{section}:{k + 1}", match.group(1)))
    return out


# The examples that solve compile ~4 minutes of JAX programs between them: .ci/run runs
# them with the slow tier (JAXENTRY_DOCS_EXAMPLES=1), which keeps the README's test command
# inside its 10-minute budget on 2 cores.
_RUN_SOLVING = os.environ.get("JAXENTRY_DOCS_EXAMPLES", "") not in ("", "0")
_SOLVING_MARKS = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not _RUN_SOLVING, reason="a solving docs example: set JAXENTRY_DOCS_EXAMPLES=1"
    ),
]

# The heaviest solving examples whose result another slow test checks against a reference
# (the corridor's gradient against finite differences, the aerocapture corridor's apoapsis,
# the common-random-number campaign gradient, the guided aerocapture campaign): the
# extended tier (tests/conftest.py), which .ci/run leaves out.
_EXTENDED = {
    "corridors:an-aerocapture-corridor:2",
    "corridors:gradients-of-a-corridor:4",
    "sensitivities:differentiable-campaigns:4",
    "guidance:aerocapture-a-numerical-predictor-corrector:3",
}


def _marks(name: str, code: str) -> list:
    if not _SOLVES.search(code):
        return []
    return _SOLVING_MARKS + ([pytest.mark.extended] if name in _EXTENDED else [])


EXAMPLES = [
    pytest.param(code, id=name, marks=_marks(name, code))
    for page in PAGES
    for name, code in _blocks(page)
]


def test_pages_are_in_the_nav():
    nav = CONFIG.read_text()
    for page in PAGES + ("paper-conventions.md", "extending.md", "architecture.md"):
        assert (DOCS / page).is_file(), page
        assert re.search(rf":\s+{re.escape(page)}\s*$", nav, flags=re.M), f"{page} not in nav"
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert f"notebooks/{notebook.name}" in nav, f"{notebook.name} not in nav"
    for module in _NAMESPACES:
        if (ROOT / "src" / "jaxentry" / module).exists() or module != "plot":
            assert f"api/{module}.md" in nav, f"api/{module}.md not in nav"


def test_every_study_page_has_an_example():
    for page in ("index.md", "getting-started.md", *STUDY_PAGES):
        assert _blocks(page), f"{page} has no python example"


@pytest.mark.parametrize("code", [p.values[0] for p in EXAMPLES], ids=[p.id for p in EXAMPLES])
def test_examples_compile(code):
    compile(code, "example", "exec")


@pytest.mark.parametrize("code", EXAMPLES)
def test_example_runs(code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # in case an example writes a file
    # a real module, so that classes and functions defined in the example resolve
    module = types.ModuleType("docs_example")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    exec(compile(code, "docs example", "exec"), module.__dict__)
    assert capsys.readouterr().out.strip(), "the example prints nothing"


# .ci/run builds the site with --strict itself: this test is for a local run (pytest -m extended)
@pytest.mark.extended
def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    for name in ("material", "mkdocstrings", "mkdocstrings_handlers.python", "mkdocs_jupyter"):
        if importlib.util.find_spec(name) is None:
            pytest.skip(f"{name} is not installed (the docs extra)")
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(CONFIG),
         "--site-dir", str(site)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log
    assert "WARNING" not in log, log
    for page in ("index.html", "physics/index.html", "api/solvers/index.html",
                 "notebooks/01_paper_reproduction/index.html"):  # fmt: skip
        assert (site / page).is_file(), page
    # the API reference rendered the docstrings, with the Sphinx roles made into links/code
    solvers = (site / "api/solvers/index.html").read_text()
    assert "solve_exact" in solvers and ":class:" not in solvers
    # every public name has its entry (an anchor) in the API reference
    anchors = set()
    for html in (site / "api").rglob("*.html"):
        anchors |= set(re.findall(r'id="(jaxentry\.[^"]+)"', html.read_text()))
    import jaxentry

    # MetricsOptions is SolverOptions (said in prose); __version__ is not an object
    public = [
        f"jaxentry.{n}" for n in jaxentry.__all__ if n not in ("MetricsOptions", "__version__")
    ]
    for module in _NAMESPACES:
        if importlib.util.find_spec(f"jaxentry.{module}") is not None:
            names = importlib.import_module(f"jaxentry.{module}").__all__
            public += [f"jaxentry.{module}.{n}" for n in names]
    missing = [name for name in public if name not in anchors]
    assert not missing, f"not in the API reference: {missing}"
