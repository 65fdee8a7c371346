"""heyoka baseline for the 3-DOF benchmark (``three_dof.py``): the same physics, Taylor-integrated.

What it integrates: a point mass over a rotating planet with J2 gravity and an exponential
atmosphere that co-rotates with it, constant lift and drag coefficients, a constant bank angle
sigma (0 lift up, positive to the right of the planet-relative velocity) -- the physics of
jaxentry's 3-DOF model for what the benchmark uses (``je.planets.EARTH``, ``je.aero.Constant``).

Formulation: Newton's law ``r'' = grad U + a_aero`` in the inertial Cartesian frame (as
``tests/reference_three_dof.py``), in the paper's scales (length R, time sqrt(R^3/mu), speed
sqrt(mu/R), density (A/m) R rho), so that position and velocity are both of order 1 and heyoka's
single tolerance ``tol`` (relative above norm 1, absolute below it; heyoka has no separate rtol and
atol) controls both alike -- as jaxentry's rtol on its dimensionless state, and scipy's atol
scaled by R and sqrt(mu/R) in the benchmark. With ``w = v - omega z_hat x r`` the air-relative
velocity and ``V = |w|``, the lift direction of the reference (``unit(u_hat - (u_hat . w_hat)
w_hat)`` banked by sigma about ``w``, ``right = unit(w x r)``) is written without unit-vector
divisions other than ``|r x w|``::

    a_aero = rho V / 2 * [CL cos(sigma) (V^2 r - (r . w) w) / |r x w|
                          + CL sin(sigma) V (w x r) / |r x w| - CD w]

The entries go in by ``EntryState3D.to_inertial(planet, 0)`` and the states come out by
``EntryState3D.from_inertial(planet, position, velocity, time)`` (both outside the timed region),
with the longitude and heading unwrapped from the entry's values to be continuous, as
``Trajectory3D`` gives them.

Mode: ``taylor_adaptive_batch`` with ``hy.recommended_simd_size()`` lanes (4 with AVX2), a Python
loop of ``propagate_grid`` over the entries in groups of that many (state and time re-set for
each; the last group padded). On the 2-core machine it was written on, it was about twice as fast
as a loop over one scalar ``taylor_adaptive``, and ``ensemble_propagate_grid(_batch)`` (threads)
was 7-60 times slower than either (it deep-copies the integrator per trajectory, and the 2 cores
leave little to share). ``compact_mode=False`` (the Taylor decomposition unrolled) solves about
2x faster than the default ``True`` for a longer cold LLVM build (0.5-1.7 s against 0.4-0.7 s).
Build times are cold: the memory cache is cleared and heyoka 7's disk cache (``~/.cache/heyoka``,
on by default; a warm build takes ~0.02 s) is off while building.

Ground: a terminal event at zero altitude stops an entry that reaches the surface before the last
time; its later rows are NaN (the benchmark's entries all stay in flight to 200 s).

Checked (``cd benchmarks && python _heyoka_three_dof.py``): 50 of the benchmark's entries at
heyoka tol 1e-10 against jaxentry's ``solve_exact`` at rtol 1e-12, atol 1e-14, max relative
difference per state (angles absolute, rad) below 1e-7; then build and solve times for 2,000.
"""

from __future__ import annotations

import time

import heyoka as hy
import numpy as np

import jaxentry as je

__all__ = ["build", "heyoka_states"]


def _params(planet, vehicle) -> dict:
    atm = planet.atmosphere
    if not isinstance(atm, je.atmosphere.Exponential):
        raise TypeError("this baseline supports an exponential atmosphere only")
    if not isinstance(vehicle.aero, je.aero.Constant):
        raise TypeError("this baseline supports je.aero.Constant only")
    R, mu = float(planet.radius), float(planet.mu)
    T = np.sqrt(R**3 / mu)
    return dict(
        R=R,
        mu=mu,
        T=T,
        V=np.sqrt(mu / R),
        omega=float(planet.rotation_rate) * T,
        j2=float(planet.j2),
        rho0=float(atm.rho0) * float(vehicle.area_over_mass) * R,
        inv_h=R / float(atm.scale_height),
        cl=float(vehicle.aero.lift),
        cd=float(vehicle.aero.drag),
    )


def _system(p: dict, bank: float):
    """The dimensionless equations of motion, ``[(var, rhs), ...]`` for x, y, z, vx, vy, vz."""
    x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
    r2 = x * x + y * y + z * z
    r = hy.sqrt(r2)
    # gravity: grad of (1/r) (1 - J2 P2(z/r) / r^2)
    s2 = z * z / r2
    central = -1.0 / (r2 * r)
    k = 1.5 * p["j2"] / (r2 * r2 * r)
    gx = central * x + k * x * (5.0 * s2 - 1.0)
    gy = central * y + k * y * (5.0 * s2 - 1.0)
    gz = central * z + k * z * (5.0 * s2 - 3.0)
    # air-relative velocity w = v - omega z_hat x r
    om = p["omega"]
    wx, wy, wz = vx + om * y, vy - om * x, vz
    v2 = wx * wx + wy * wy + wz * wz
    v = hy.sqrt(v2)
    rw = x * wx + y * wy + z * wz
    cx, cy, cz = wy * z - wz * y, wz * x - wx * z, wx * y - wy * x  # w x r
    c = hy.sqrt(cx * cx + cy * cy + cz * cz)
    half_rho_v = 0.5 * p["rho0"] * hy.exp(p["inv_h"] * (1.0 - r)) * v
    up = p["cl"] * np.cos(bank) / c  # along V^2 r - (r . w) w
    side = p["cl"] * np.sin(bank) * v / c  # along w x r
    ax = half_rho_v * (up * (v2 * x - rw * wx) + side * cx - p["cd"] * wx)
    ay = half_rho_v * (up * (v2 * y - rw * wy) + side * cy - p["cd"] * wy)
    az = half_rho_v * (up * (v2 * z - rw * wz) + side * cz - p["cd"] * wz)
    ground = hy.t_event_batch(r2 - 1.0, direction=hy.event_direction.negative)
    rhs = [vx, vy, vz, gx + ax, gy + ay, gz + az]
    return list(zip((x, y, z, vx, vy, vz), rhs, strict=True)), ground


def build(planet, vehicle, bank, rtol: float, compact_mode: bool = True):
    """The batch integrator (LLVM-compiled once; ``hy.recommended_simd_size()`` lanes) and the
    scales dict."""
    p = _params(planet, vehicle)
    sys_, ground = _system(p, float(bank))
    lanes = hy.recommended_simd_size()
    ta = hy.taylor_adaptive_batch(
        sys_,
        np.tile([[1.1], [0.0], [0.0], [0.0], [1.0], [0.0]], (1, lanes)),
        tol=float(rtol),
        compact_mode=compact_mode,
        t_events=[ground],
    )
    return ta, p


def _unwrap_from(start: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``angles`` (n, m) shifted by 2 pi multiples to be continuous from ``start`` (n,)."""
    out = np.empty_like(angles)
    prev = start
    for j in range(angles.shape[1]):
        prev = angles[:, j] - 2 * np.pi * np.round((angles[:, j] - prev) / (2 * np.pi))
        out[:, j] = prev
    return out


def heyoka_states(
    planet, vehicle, entries, bank, times, rtol, compact_mode=True
) -> tuple[np.ndarray, float, float]:
    """States at ``times`` for every entry in the batch ``entries`` (an EntryState3D with 1-D
    fields), integrated by heyoka's Taylor integrator (tol = ``rtol``, float64).

    Returns ``(states, build_seconds, solve_seconds)``: ``states`` shaped (n, len(times), 6) =
    (altitude [m], speed [m/s], flight-path angle [rad], longitude [rad], latitude [rad],
    heading [rad]), planet-relative, longitude and heading continuous from the entry's (as
    ``Trajectory3D``); NaN rows after an entry reaches the ground. ``build_seconds``: constructing
    the integrator (LLVM JIT, once); ``solve_seconds``: propagating all n entries.
    """
    # time a real compilation: not heyoka's in-memory cache, nor its disk cache (~/.cache/heyoka,
    # on by default in heyoka 7, which makes a second process's build ~0.02 s)
    disk = hy.llvm_state.get_diskcache_enabled()
    hy.llvm_state.set_diskcache_enabled(False)
    hy.llvm_state.clear_memcache()
    try:
        t0 = time.perf_counter()
        ta, p = build(planet, vehicle, bank, rtol, compact_mode)
        build_s = time.perf_counter() - t0
    finally:
        hy.llvm_state.set_diskcache_enabled(disk)

    pos, vel = entries.to_inertial(planet, 0.0)
    y0 = np.concatenate([np.asarray(pos) / p["R"], np.asarray(vel) / p["V"]], axis=1)
    times = np.asarray(times, dtype=float)
    grid = np.concatenate([[0.0], times / p["T"]])  # propagate_grid starts at the current time
    n, m, lanes = y0.shape[0], times.size, ta.batch_size
    y0 = np.concatenate([y0, np.repeat(y0[-1:], -n % lanes, axis=0)])  # whole batches
    grid = np.repeat(grid[:, None], lanes, axis=1)
    out = np.empty((y0.shape[0], m, 6))

    t0 = time.perf_counter()
    for i in range(0, y0.shape[0], lanes):
        ta.state[:] = y0[i : i + lanes].T
        ta.set_time(0.0)
        ta.reset_cooldowns()  # a previous batch's ground event must not mute this one's
        # (len(grid), 6, lanes); a lane stopped by the ground event has NaN rows after it
        out[i : i + lanes] = ta.propagate_grid(grid)[-1][1:].transpose(2, 0, 1)
    solve_s = time.perf_counter() - t0

    out = out[:n]
    ok = ~np.isnan(out[..., 0])
    st = je.EntryState3D.from_inertial(
        planet,
        np.where(ok[..., None], out[..., :3], 1.0) * p["R"],
        np.where(ok[..., None], out[..., 3:], 1.0) * p["V"],
        times[None, :],
    )
    states = np.stack(
        [
            np.asarray(st.altitude),
            np.asarray(st.speed),
            np.asarray(st.flight_path_angle),
            _unwrap_from(np.asarray(entries.longitude), np.asarray(st.longitude)),
            np.asarray(st.latitude),
            _unwrap_from(np.asarray(entries.heading), np.asarray(st.heading)),
        ],
        axis=-1,
    )
    states[~ok] = np.nan
    return states, build_s, solve_s


def _check() -> None:
    import jax
    from three_dof import BANK, PLANET, TIMES, VEHICLE, entries

    names = ("altitude", "speed", "flight_path_angle", "longitude", "latitude", "heading")
    batch = entries(50)
    states, build_s, _ = heyoka_states(PLANET, VEHICLE, batch, BANK, TIMES, 1e-10)
    ref = jax.jit(
        jax.vmap(
            lambda e: je.solve_exact(
                PLANET, VEHICLE, e, bank=BANK, times=TIMES, rtol=1e-12, atol=1e-14
            )
        )
    )(batch)
    assert bool(np.all(np.asarray(ref.reached)))
    assert np.nanmin(states[..., 0]) > 0.0, "an entry reached the ground"
    print(f"n = 50, heyoka tol 1e-10 vs jaxentry rtol 1e-12 (min altitude "
          f"{np.min(states[..., 0]) / 1e3:.1f} km):")  # fmt: skip
    worst = 0.0
    for k, name in enumerate(names):
        mine, theirs = states[..., k], np.asarray(getattr(ref, name))
        diff = np.abs(mine - theirs)
        if k in (0, 1):
            diff = diff / np.abs(theirs)
        worst = max(worst, float(diff.max()))
        kind = "rel" if k in (0, 1) else "abs rad"
        print(f"  {name:18s} max diff {diff.max():.2e} ({kind})")
    assert worst < 1e-7, worst

    two = np.ones(2)
    steep = je.EntryState3D.from_degrees(
        120e3 * two, 7000 * two, [-40.0, -2.0], 0 * two, 0 * two, 0 * two
    )
    states, _, _ = heyoka_states(PLANET, VEHICLE, steep, BANK, np.array([100.0, 400.0]), 1e-10)
    assert np.isnan(states[0, 1]).all() and np.isfinite(states[:, 0]).all()  # -40 deg: landed
    assert np.isfinite(states[1]).all()
    print(f"ground: a -40 deg entry stops by the event, NaN after (a -2 deg one flies on to "
          f"{states[1, 1, 0] / 1e3:.1f} km at 400 s)")  # fmt: skip

    big = entries(2000)
    for rtol in (1e-8, 1e-10):
        for compact in (True, False):
            states, build_s, solve_s = heyoka_states(
                PLANET, VEHICLE, big, BANK, TIMES, rtol, compact_mode=compact
            )
            assert np.all(states[..., 0] > 0.0)
            print(f"n = 2000, tol {rtol:g}, compact_mode={compact}: build {build_s:.2f} s, "
                  f"solve {1e6 * solve_s / 2000:.1f} us/trajectory")  # fmt: skip


if __name__ == "__main__":
    _check()
