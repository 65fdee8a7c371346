"""Test set-up: JAX's persistent compilation cache, shared by the xdist workers, the
subprocesses the tests start (notebook kernels, the CLI, the sharded sweep) and repeated runs.

``JAXENTRY_TEST_CACHE`` names the cache directory (default ``<repo>/.cache/jax``, git-ignored
by the ``.cache/.gitignore`` written here); ``JAXENTRY_TEST_CACHE=0`` turns the cache off.
Entries are keyed by the compiled program, the compile options and the jax/jaxlib versions,
so an edited source file only adds entries (``rm -rf .cache/jax`` to reclaim the space).
"""

import os
import sys
from pathlib import Path

import jax
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

_REPO = Path(__file__).resolve().parents[1]
# Every program is written, however fast it compiled: reading a cached program back costs a
# few milliseconds, less than compiling even the small ones.
_MIN_COMPILE_SECS = "0"


def _cache_dir() -> Path | None:
    value = os.environ.get("JAXENTRY_TEST_CACHE", "").strip()
    if value.lower() in ("0", "off", "false", "no", "none"):
        return None
    path = _REPO / ".cache" / "jax" if value in ("", "1") else Path(value).expanduser()
    path = path.resolve()
    path.mkdir(parents=True, exist_ok=True)
    if path.is_relative_to(_REPO / ".cache"):  # keep it out of git (as .pytest_cache does)
        ignore = _REPO / ".cache" / ".gitignore"
        if not ignore.exists():
            ignore.write_text("# created by tests/conftest.py\n*\n")
    return path


_cache = _cache_dir()
if _cache is not None:
    # The environment reaches the subprocesses (they read JAX_* at import); the config
    # update covers this process, whose jax is already imported.
    os.environ["JAX_COMPILATION_CACHE_DIR"] = str(_cache)
    os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = _MIN_COMPILE_SECS
    jax.config.update("jax_compilation_cache_dir", str(_cache))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(_MIN_COMPILE_SECS))
else:
    # the CLI's own persistent cache (in the user's cache directory) stays off too
    os.environ["JAXENTRY_CACHE_DIR"] = "0"


# --- scheduling the slow tier on few cores -------------------------------------------------
# The slow tier is a few dozen tests of one to five minutes among ~150 shorter ones. Started
# first and handed out one at a time (.ci/run passes --maxschedchunk 1), the long ones do not
# end up queued behind each other on one worker at the end of the run. The list names the
# tests measured above ~90 s on 2 cores (--durations); order matters only for speed.
_LONG_FIRST = (
    "test_notebooks.py::test_notebook_runs",
    "test_distributed.py",
    "test_cli_montecarlo_guided.py",
    "test_annotations.py",
    "test_corridor.py::test_width_gradient",
    "test_corridor.py::test_entry_bounds_satisfy",
    "test_fast_kernel.py",
    "test_cli_three_dof.py",
    "test_equilibrium_glide.py::test_glide_aerocapture",
    "test_predictor_corrector.py",
    "test_docs.py::test_extending_example_runs",
    "test_readme.py",
    "test_optimise.py::test_maximum_crossrange",
    "test_options.py",
    "test_fit.py::test_vmapped_fit_core",
    "test_guidance.py::test_campaign_gradient",
    "test_sensitivity.py",
)


def _rank(item) -> int:
    if item.get_closest_marker("slow") is None:  # the default tier keeps its order
        return len(_LONG_FIRST)
    nodeid = item.nodeid.split("/")[-1]
    for rank, prefix in enumerate(_LONG_FIRST):
        if nodeid.startswith(prefix):
            return rank
    return len(_LONG_FIRST)


def pytest_collection_modifyitems(session, config, items):
    items.sort(key=_rank)  # stable: within a rank, the collection order


# --- a worker that dies ---------------------------------------------------------------------
# JAX's persistent-cache write (compilation_cache.put_executable_and_time, serialising an XLA
# CPU executable) has been seen to segfault at random, once in two CI runs of ~650 tests,
# taking its xdist worker down; the same test then passed alone on the same cache. A test
# whose worker crashed is run once more on a fresh worker; a second crash fails it. A test
# that fails (rather than kills its process) is never rerun.
_CRASH_RERUNS = 1
_crashes: dict[str, int] = {}


@pytest.hookimpl(optionalhook=True)
def pytest_handlecrashitem(crashitem, report, sched):
    if _crashes.get(crashitem, 0) >= _CRASH_RERUNS:
        return
    _crashes[crashitem] = _crashes.get(crashitem, 0) + 1
    sched.mark_test_pending(crashitem)
    report.outcome = "rerun"
    report.longrepr = f"{report.longrepr}; rerunning it once on a new worker"
