"""The program store: compiled solves kept on disk and loaded by a later call, unchanged."""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry import paper, solve_exact, solve_series, solve_series_orders
from jaxentry.solvers import _program_store as store


@pytest.fixture
def on(tmp_path):
    store.use_program_store(tmp_path / "programs")
    yield tmp_path / "programs"
    store.use_program_store(None)


def _files(directory):
    return sorted(p.name for p in directory.glob("*.xla"))


def _fresh_process(monkeypatch, directory):
    """Forget what this process loaded, and fail if anything compiles again."""
    store.use_program_store(directory)

    def no_compile(*args):
        raise AssertionError("compiled although the store holds the program")

    monkeypatch.setattr(store, "_compile", no_compile)


def _equal(a, b):
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb, strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def test_exact_solve_saved_then_loaded_without_compiling_equals_the_plain_solve(on, monkeypatch):
    planet, vehicle, entry, alts = paper.case(1)
    plain = solve_exact(planet, vehicle, entry, altitudes=alts)
    store.use_program_store(None)
    assert store.program_store() is None
    store.use_program_store(on)
    first = solve_exact(planet, vehicle, entry, altitudes=alts)
    assert len(_files(on)) == 1
    _fresh_process(monkeypatch, on)
    loaded = solve_exact(planet, vehicle, entry, altitudes=alts)
    assert type(loaded) is type(plain)
    _equal(first, plain)
    _equal(loaded, plain)
    assert int(loaded.status) == int(plain.status)


def test_series_orders_through_the_store_equal_the_plain_series(on, monkeypatch):
    planet, vehicle, entry, alts = paper.case(3)
    plain = solve_series_orders(planet, vehicle, entry, altitudes=alts, orders=(2, 5))
    solve_series_orders(planet, vehicle, entry, altitudes=alts, orders=(2, 5))
    _fresh_process(monkeypatch, on)
    loaded = solve_series_orders(planet, vehicle, entry, altitudes=alts, orders=(2, 5))
    assert isinstance(loaded, tuple) and len(loaded) == 2
    _equal(loaded, plain)


def test_a_different_shape_option_or_order_is_a_different_program(on):
    planet, vehicle, entry, alts = paper.case(2)
    solve_series(planet, vehicle, entry, altitudes=alts, order=2)
    solve_series(planet, vehicle, entry, altitudes=alts[:3], order=2)
    solve_series(planet, vehicle, entry, altitudes=alts, order=3)
    solve_series(planet, vehicle, entry, altitudes=alts, order=2, min_sin_theta=0.05)
    assert len(_files(on)) == 4
    # new values of the same shapes and options: the same program
    solve_series(planet, vehicle, entry, altitudes=alts * 0.999, order=2)
    assert len(_files(on)) == 4


def test_traced_arguments_bypass_the_store(on):
    planet, vehicle, entry, alts = paper.case(1)

    def final_speed(v0):
        e = type(entry)(entry.altitude, v0, entry.flight_path_angle)
        return solve_exact(planet, vehicle, e, altitudes=alts).speed[-1]

    speeds = jax.vmap(final_speed)(jnp.array([29_000.0, 30_000.0]))
    grad = jax.grad(final_speed)(30_000.0)
    assert np.all(np.isfinite(speeds)) and np.isfinite(grad)
    assert _files(on) == []


def test_an_unreadable_program_is_compiled_again_and_replaced(on):
    planet, vehicle, entry, alts = paper.case(1)
    good = solve_series(planet, vehicle, entry, altitudes=alts)
    (name,) = _files(on)
    (on / name).write_bytes(b"not a program")
    store.use_program_store(on)
    again = solve_series(planet, vehicle, entry, altitudes=alts)
    _equal(again, good)
    assert (on / name).stat().st_size > 1000


def test_the_store_is_off_by_default_and_then_never_compiles_its_own(monkeypatch):
    assert store.program_store() is None
    _fresh_process(monkeypatch, None)  # _compile raises: the plain call must not use it
    planet, vehicle, entry, alts = paper.case(1)
    assert bool(solve_series(planet, vehicle, entry, altitudes=alts).reached.all())


def test_a_directory_that_cannot_be_made_turns_the_store_off(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    store.use_program_store(blocker / "programs")
    assert store.program_store() is None


def test_a_call_holding_code_from_outside_jaxentry_bypasses_the_store(on):
    # a user's function is known to the store by its name only: never stored
    planet, vehicle, entry, alts = paper.case(1)
    e = type(entry)(jnp.full(2, entry.altitude), jnp.array([29e3, 30e3]), jnp.full(2, -0.1))
    from jaxentry import sweep

    def final_speed(p, v, en):
        return solve_exact(p, v, en, altitudes=alts).speed[-1]

    out = sweep(planet, vehicle, e, fn=final_speed)
    assert np.all(np.isfinite(np.asarray(out.outputs)))
    assert _files(on) == []
    sweep(planet, vehicle, e)  # jaxentry's own metrics kernel: stored
    assert len(_files(on)) == 1


def test_the_store_keeps_the_most_recently_used_programs(on, monkeypatch):
    monkeypatch.setattr(store, "MAX_PROGRAMS", 2)
    planet, vehicle, entry, alts = paper.case(2)
    for k in (4, 3, 2):  # three shapes, three programs; the oldest goes
        solve_series(planet, vehicle, entry, altitudes=alts[:k], order=1)
    assert len(_files(on)) == 2
    _fresh_process(monkeypatch, on)  # the two newest load without compiling
    for k in (3, 2):
        solve_series(planet, vehicle, entry, altitudes=alts[:k], order=1)


def test_options_holding_a_users_controller_class_bypass_the_store(on):
    # a subclass defined here is known to the store by its name only (its code could change
    # under the same name): the call is traced and compiled as usual, nothing is saved
    import diffrax

    class MyController(diffrax.PIDController):
        pass

    planet, vehicle, entry, alts = paper.case(1)
    opts = je.SolverOptions(stepsize_controller=MyController(rtol=1e-8, atol=1e-10))
    tr = solve_exact(planet, vehicle, entry, altitudes=alts[:3], options=opts)
    assert bool(tr.reached.all()) and _files(on) == []
    plain = je.SolverOptions(stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-10))
    solve_exact(planet, vehicle, entry, altitudes=alts[:3], options=plain)
    assert len(_files(on)) == 1


def test_the_command_line_turns_the_store_on_only_while_it_runs(tmp_path, monkeypatch):
    from jaxentry.cli import main

    monkeypatch.setenv("JAXENTRY_CACHE_DIR", str(tmp_path / "cache"))
    before = store.program_store()
    assert main(["paper", "--tables", "1", "--no-series", "--format", "csv"]) == 0
    assert store.program_store() == before  # restored for the rest of this process
    assert jax.config.jax_compilation_cache_dir  # the suite's own cache (or the CLI's)
    cache = Path(jax.config.jax_compilation_cache_dir)
    assert len(list((cache / "programs").glob("*.xla"))) >= 1
