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


# --- a worker that dies ---------------------------------------------------------------------
# JAX's persistent-cache write (compilation_cache.put_executable_and_time, serialising an XLA
# CPU executable) has segfaulted at random in each of the last two CI runs (~680 tests),
# taking its xdist worker down, in a different test each time; rerun, the test passed. A test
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


# --- the extended tier ------------------------------------------------------------------------
# The heaviest second cross-checks (a larger configuration of a test that also runs in the slow
# tier, a property checked again through another entry point) are marked ``extended``: they are
# part of the slow tier (``pytest -m slow`` runs them) but .ci/run leaves them out
# (``-m "slow and not extended"``) to stay inside its 90-minute budget on 2 cores. Run them with
# ``pytest -m extended`` before a release.
@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("extended") is not None:
            item.add_marker(pytest.mark.slow)


# --- hypothesis: the same examples on every run ---------------------------------------------
# The property tests run with derandomize=True: the same examples every run. Hypothesis
# (6.131+) also mixes in literals it finds in the local modules loaded at the time (this
# repository's own), so the examples changed with the source and with which modules an xdist
# worker had imported before the test (measured: importing one more jaxentry module changed
# them). That pool is turned off here, so the examples depend on the tests alone.
try:
    from hypothesis.internal.conjecture import providers as _hypothesis_providers

    _hypothesis_providers._get_local_constants = lambda: _hypothesis_providers._local_constants
except (ImportError, AttributeError):  # another hypothesis: nothing to turn off
    pass
