"""Independent reference for closed-loop, sample-and-hold bank-angle entry guidance.

Plain numpy + scipy; it deliberately shares no code with the library under test. The dynamics
are those of the independent 3-DOF reference ``reference_three_dof.py`` (Newton's law for the
inertial Cartesian position and velocity over a rotating, oblate planet, exponential
atmosphere, constant or tabulated ``CL``/``CD``); this module adds a flight-software style
guidance loop on top of it: navigation quantities sampled at the start of each guidance cycle,
a longitudinal law for the bank magnitude, bank-sign reversals on a crossrange deadband and a
rate/acceleration-limited bank actuator, each cycle integrated separately with DOP853.

Conventions
-----------
Time, cycles
    Time starts at ``t = 0`` with the planet-relative state ``state0 = [h, lon, lat, V, gamma,
    psi]`` (SI units, radians; the conventions of ``reference_three_dof``: geocentric latitude,
    planet-relative speed and flight-path angle, heading clockwise from north). Guidance cycle
    ``k`` starts at ``t_k = k * cycle`` (computed as a product, not accumulated).
Navigation (at each ``t_k``, from the current state)
    * altitude ``h = |r| - R``; ``V``, ``gamma``, ``psi``, ``lon``, ``lat`` planet-relative /
      planet-fixed (``reference_three_dof.inertial_to_relative`` at time ``t_k``);
    * altitude rate ``hdot = V sin(gamma)`` [m/s];
    * drag acceleration ``D = rho(h) V**2 CD (A/m) / 2`` [m/s^2], ``rho = rho0 exp(-h / H)``
      (``CD`` as given by ``reference_three_dof.coefficients(CL, CD, t_k, h, V)``);
    * specific energy in the rotating frame ``E = V**2 / 2 - U - (omega r cos(lat))**2 / 2``
      [J/kg], ``U = mu / r (1 - J2 (R / r)**2 P2(sin lat))``, ``r = R + h`` (the Jacobi
      integral's form: only drag changes it);
    * central angle ``d`` between ``(lon, lat)`` and ``target = (lon_t, lat_t)``:
      ``atan2(|u x u_t|, u . u_t)`` of the unit vectors, and ``range_to_go = R d`` [m];
    * bearing to the target, clockwise from north,
      ``beta = atan2(sin(dlon) cos(lat_t), cos(lat) sin(lat_t) - sin(lat) cos(lat_t) cos(dlon))``,
      ``dlon = lon_t - lon``;
    * crossrange to go ``chi = R arcsin(sin(d) sin(beta - psi))`` [m], positive when the target
      is to the right of the heading (the argument of arcsin is clipped to [-1, 1]).
Lateral logic (every cycle, cycle 0 included)
    ``threshold = deadband[0] + deadband[1] * V`` [m]. With the current sign ``s``: if
    ``s == +1`` and ``chi < -threshold`` then ``s = -1``; elif ``s == -1`` and
    ``chi > threshold`` then ``s = +1``. Before cycle 0's check ``s`` is ``initial_sign`` if
    given, else ``+1`` if ``chi(0) >= 0`` else ``-1``. ``reversals`` counts the sign changes made
    by the check (the initial choice is not one).
Longitudinal law
    Either a float, a constant bank magnitude ``|sigma|`` [rad] (open loop), or a dict with the
    arrays ``energy`` (strictly increasing, J/kg), ``u_ref``, ``drag_ref``, ``hdot_ref``,
    ``range_ref``, ``F1``, ``F2``, ``F3`` (same length) and a scalar ``gain``. Each table is
    interpolated linearly in energy at the current ``E`` (``numpy.interp``: constant beyond the
    ends), then::

        R_pred    = range_ref + F1 (D - drag_ref) + F2 (hdot - hdot_ref)
        u_cmd     = u_ref + gain (range_to_go - R_pred) / F3
        |sigma|   = arccos(clip(u_cmd, -1, 1))

    with no correction (``u_cmd = u_ref``) at speeds up to the optional ``cutoff_speed``.

    The commanded bank is ``sigma_cmd = s |sigma|``.
Bank actuator (per cycle)
    State: the bank ``sigma_k`` at ``t_k`` and the previous cycle's rate ``w_prev`` (0 before
    cycle 0). At cycle 0, ``sigma_0 = sigma_cmd`` of cycle 0 (the vehicle starts at its first
    command).

    * ``bank_rate is None`` (and ``bank_acceleration is None``): no limits, pure sample and
      hold: ``sigma_k = sigma_cmd`` is held constant over ``[t_k, t_k + cycle)``; ``w = 0``.
    * otherwise (``bank_rate`` [rad/s], ``bank_acceleration`` ``a`` [rad/s^2] or ``None`` for
      infinite): ``e = sigma_cmd - sigma_k``;
      ``w* = sign(e) min(|e| / cycle, sqrt(2 a |e|))`` (just ``e / cycle`` if ``a`` is None);
      ``w = clip(w*, w_prev - a cycle, w_prev + a cycle)`` (skipped if ``a`` is None);
      ``w = clip(w, -bank_rate, bank_rate)``. Over the cycle the bank is the ramp
      ``sigma(t) = sigma_k + w (t - t_k)``; ``sigma_{k+1} = sigma_k + w cycle``; ``w_prev = w``.
      (At cycle 0, ``e = 0`` so ``w = 0``.) ``bank_rate`` may be ``inf``.
Integration
    Each cycle ``[t_k, min(t_k + cycle, max_time)]`` is a separate ``solve_ivp`` (DOP853,
    ``rtol``, ``atol = rtol [R, R, R, v, v, v]``, ``v = sqrt(mu / R)``) of
    ``r'' = gravity_acceleration + aero_acceleration(sigma(t))`` in the inertial frame of
    ``reference_three_dof`` (planet-fixed = inertial at ``t = 0``), restarted from the previous
    cycle's end state.
Termination
    Status ``"ok"``: the first instant at which the planet-relative speed falls through
    ``final_speed`` (a terminal event, direction -1, located to the solver's root tolerance
    inside the cycle; also if ``V <= final_speed`` already at ``t = 0``, which then ends the
    flight before any cycle starts). Status ``"floor"``: the altitude falls through 0 (terminal
    event). Status ``"max_time"``: ``max_time`` is reached first (the flight is integrated up to
    ``max_time`` exactly and ends there; a cycle starts only if ``t_k < max_time``). If
    ``|gamma|`` exceeds ``max_abs_gamma`` (default 89 deg) first, ``RuntimeError`` is raised:
    in vertical flight the bank's lift direction is undefined and the integration would stall.

Returned dict (:func:`fly_guided_reference`)
    ``status``, ``final_time``, and at the end point ``altitude``, ``speed``,
    ``flight_path_angle``, ``longitude``, ``latitude``, ``heading``, ``range_to_go``,
    ``crossrange_to_go``; ``reversals`` (int); ``state`` (the final ``[h, lon, lat, V, gamma,
    psi]``). ``longitude`` and ``heading`` are *unwrapped*: continuous in time and continuing
    from ``state0``'s branches (as ``reference_three_dof.propagate`` returns them).

    Histories, in ``result["history"]`` (numpy arrays, one entry per cycle that started, the
    last one included even if the flight ended inside it): ``times`` (``t_k``), ``bank``
    (``sigma_k``, the bank applied at ``t_k``), ``bank_command`` (``sigma_cmd``), ``rate``
    (``w``; 0 without limits), ``sign`` (``s`` after the check, int), ``speed``, ``energy``,
    ``drag``, ``hdot``, ``range_to_go``, ``crossrange`` (all at ``t_k``), and ``states``
    (``(n, 6)``, the planet-relative states at ``t_k``, longitude and heading unwrapped). The same
    arrays are also in ``result`` itself under the same names, except that the histories of
    ``speed`` and ``range_to_go`` are ``speed_history`` and ``range_to_go_history`` there (the
    plain names hold the end values).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

try:
    import reference_three_dof as r3
except ImportError:  # pragma: no cover - imported as a package module
    from . import reference_three_dof as r3

__all__ = [
    "fly_guided_reference",
    "make_rhs",
    "navigation",
    "range_and_crossrange",
    "serial_campaign",
]

_LAW_TABLES = ("u_ref", "drag_ref", "hdot_ref", "range_ref", "F1", "F2", "F3")


def make_rhs(params: dict) -> Callable[[float, np.ndarray, float], np.ndarray]:
    """Right-hand side ``f(t, y, sigma)`` of ``y = [x, y, z, vx, vy, vz]`` (inertial, SI).

    ``y' = [v, gravity_acceleration(r) + aero_acceleration(t, r, v, sigma)]``: a scalar
    transcription of ``reference_three_dof.gravity_acceleration`` and
    ``reference_three_dof.aero_acceleration`` (same formulas, written with floats because numpy's
    small-vector calls would dominate the run time of a long guided flight); it agrees with them
    to rounding (checked by ``_check_rhs``).
    """
    R = float(params["R"])
    mu = float(params["mu"])
    omega = float(params["omega"])
    J2 = float(params["J2"])
    rho0 = float(params["rho0"])
    H = float(params["H"])
    am = float(params["area_over_mass"])
    CL, CD = params["CL"], params["CD"]
    constant = not (callable(CL) or callable(CD))
    cl0, cd0 = (float(CL), float(CD)) if constant else (0.0, 0.0)
    j2k = 1.5 * mu * J2 * R * R

    def rhs(t: float, y: np.ndarray, sigma: float) -> np.ndarray:
        x, yy, z, vx, vy, vz = y.tolist()
        r2 = x * x + yy * yy + z * z
        r = math.sqrt(r2)
        s2 = z * z / r2
        central = -mu / (r2 * r)
        k = j2k / (r2 * r2 * r)
        ax = central * x + k * x * (5.0 * s2 - 1.0)
        ay = central * yy + k * yy * (5.0 * s2 - 1.0)
        az = central * z + k * z * (5.0 * s2 - 3.0)
        # air-relative velocity v - omega z_hat x r
        wx, wy, wz = vx + omega * yy, vy - omega * x, vz
        speed = math.sqrt(wx * wx + wy * wy + wz * wz)
        if rho0 != 0.0 and speed != 0.0:
            h = r - R
            cl, cd = (cl0, cd0) if constant else r3.coefficients(CL, CD, t, h, speed)
            q_am = 0.5 * rho0 * math.exp(-h / H) * speed * speed * am
            vhx, vhy, vhz = wx / speed, wy / speed, wz / speed
            ux, uy, uz = x / r, yy / r, z / r
            c = ux * vhx + uy * vhy + uz * vhz
            lx, ly, lz = ux - c * vhx, uy - c * vhy, uz - c * vhz
            n = math.sqrt(lx * lx + ly * ly + lz * lz)
            lx, ly, lz = lx / n, ly / n, lz / n
            # right = v_hat x l0
            rx = vhy * lz - vhz * ly
            ry = vhz * lx - vhx * lz
            rz = vhx * ly - vhy * lx
            cs, sn = math.cos(sigma), math.sin(sigma)
            ax += q_am * (cl * (cs * lx + sn * rx) - cd * vhx)
            ay += q_am * (cl * (cs * ly + sn * ry) - cd * vhy)
            az += q_am * (cl * (cs * lz + sn * rz) - cd * vhz)
        return np.array([vx, vy, vz, ax, ay, az])

    return rhs


def _check_rhs(params: dict, t: float, y: np.ndarray, sigma: float) -> float:
    """Largest relative difference of :func:`make_rhs` from ``reference_three_dof``'s formulas."""
    y = np.asarray(y, dtype=float)
    fast = make_rhs(params)(t, y, sigma)
    slow = np.concatenate(
        [
            y[3:],
            r3.gravity_acceleration(params["mu"], params["R"], params["J2"], y[:3])
            + r3.aero_acceleration(params, t, y[:3], y[3:], sigma),
        ]
    )
    return float(np.max(np.abs(fast - slow)) / np.max(np.abs(slow[3:])))


def range_and_crossrange(
    R: float, lon: float, lat: float, psi: float, target: Sequence[float]
) -> tuple[float, float]:
    """``(range_to_go, crossrange_to_go)`` [m] from ``(lon, lat)`` heading ``psi`` to ``target``.

    ``range_to_go = R d`` with the central angle ``d = atan2(|u x u_t|, u . u_t)``;
    ``crossrange = R arcsin(sin(d) sin(beta - psi))`` with the bearing ``beta`` of the target
    (clockwise from north), positive when the target lies to the right of the heading.
    """
    lon_t, lat_t = (float(x) for x in target)
    lon, lat, psi = float(lon), float(lat), float(psi)
    ux, uy, uz = math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)
    tx, ty = math.cos(lat_t) * math.cos(lon_t), math.cos(lat_t) * math.sin(lon_t)
    tz = math.sin(lat_t)
    cx, cy, cz = uy * tz - uz * ty, uz * tx - ux * tz, ux * ty - uy * tx
    cross = math.sqrt(cx * cx + cy * cy + cz * cz)
    d = math.atan2(cross, ux * tx + uy * ty + uz * tz)
    dlon = lon_t - lon
    beta = math.atan2(
        math.sin(dlon) * math.cos(lat_t),
        math.cos(lat) * math.sin(lat_t) - math.sin(lat) * math.cos(lat_t) * math.cos(dlon),
    )
    chi = R * math.asin(min(max(math.sin(d) * math.sin(beta - psi), -1.0), 1.0))
    return R * d, chi


def navigation(params: dict, state: np.ndarray, t: float, target: Sequence[float]) -> dict:
    """Navigation quantities of the planet-relative ``state`` at time ``t`` (module docstring).

    Returns a dict with ``altitude, longitude, latitude, speed, flight_path_angle, heading,
    hdot, drag, energy, range_to_go, crossrange``.
    """
    h, lon, lat, V, gamma, psi = (float(x) for x in state)
    R = float(params["R"])
    mu = float(params["mu"])
    rho = float(params["rho0"]) * np.exp(-h / float(params["H"]))
    _cl, cd = r3.coefficients(params["CL"], params["CD"], t, h, V)
    drag = 0.5 * rho * V * V * cd * float(params["area_over_mass"])
    rtg, chi = range_and_crossrange(R, lon, lat, psi, target)
    r = R + h
    omega = float(params["omega"])
    p2 = 0.5 * (3.0 * np.sin(lat) ** 2 - 1.0)
    potential = mu / r * (1.0 - float(params["J2"]) * (R / r) ** 2 * p2)
    return {
        "altitude": h,
        "longitude": lon,
        "latitude": lat,
        "speed": V,
        "flight_path_angle": gamma,
        "heading": psi,
        "hdot": V * np.sin(gamma),
        "drag": float(drag),
        "energy": 0.5 * V * V - potential - 0.5 * (omega * r * np.cos(lat)) ** 2,
        "range_to_go": rtg,
        "crossrange": chi,
    }


def _bank_magnitude(law: Any, nav: dict) -> float:
    """``|sigma|_cmd`` [rad] of the longitudinal ``law`` (a float or the table dict)."""
    if not isinstance(law, dict):
        return float(law)
    energy = np.asarray(law["energy"], dtype=float)
    E = nav["energy"]
    tab = {
        name: float(np.interp(E, energy, np.asarray(law[name], dtype=float)))
        for name in _LAW_TABLES
    }
    r_pred = (
        tab["range_ref"]
        + tab["F1"] * (nav["drag"] - tab["drag_ref"])
        + tab["F2"] * (nav["hdot"] - tab["hdot_ref"])
    )
    u_cmd = tab["u_ref"]
    if nav["speed"] > float(law.get("cutoff_speed", 0.0)):  # no correction below the cutoff
        u_cmd += float(law["gain"]) * (nav["range_to_go"] - r_pred) / tab["F3"]
    return float(np.arccos(np.clip(u_cmd, -1.0, 1.0)))


def _actuator_rate(
    error: float,
    w_prev: float,
    cycle: float,
    bank_rate: float,
    bank_acceleration: float | None,
) -> float:
    """Rate ``w`` [rad/s] held over one cycle to close ``error`` (module docstring)."""
    mag = abs(error) / cycle
    if bank_acceleration is not None:
        mag = min(mag, float(np.sqrt(2.0 * bank_acceleration * abs(error))))
    w = float(np.sign(error)) * mag
    if bank_acceleration is not None:
        dw = bank_acceleration * cycle
        w = min(max(w, w_prev - dw), w_prev + dw)
    return min(max(w, -bank_rate), bank_rate)


def _continue_angle(previous: float, angle: float) -> float:
    """``angle`` shifted by a multiple of 2 pi to lie within pi of ``previous``."""
    return previous + float(np.remainder(angle - previous + np.pi, 2.0 * np.pi) - np.pi)


def fly_guided_reference(
    params: dict,
    state0: Sequence[float],
    law: float | dict,
    *,
    cycle: float,
    final_speed: float,
    target: Sequence[float],
    deadband: Sequence[float],
    initial_sign: int | None = None,
    bank_rate: float | None = None,
    bank_acceleration: float | None = None,
    max_time: float = 2000.0,
    rtol: float = 1e-11,
    max_abs_gamma: float | None = np.radians(89.0),
) -> dict:
    """Fly one closed-loop guided entry from ``state0`` at ``t = 0`` (conventions: module doc).

    Parameters
    ----------
    params
        ``R, mu, omega, J2, rho0, H, area_over_mass, CL, CD`` as in ``reference_three_dof``.
    state0
        Planet-relative ``[h, lon, lat, V, gamma, psi]`` [m, rad, rad, m/s, rad, rad].
    law
        Constant bank magnitude [rad] or the table dict of the predictor-corrector law.
    cycle
        Guidance period [s].
    final_speed
        Planet-relative speed [m/s] at which the flight ends (status ``"ok"``).
    target
        ``(lon_t, lat_t)`` [rad], planet-fixed geocentric.
    deadband
        ``(c0, c1)``: reversal threshold ``c0 + c1 V`` [m].
    initial_sign
        +1 or -1, the bank sign before cycle 0's reversal check; ``None``: the sign of ``chi(0)``
        (``+1`` when ``chi(0) >= 0``).
    bank_rate, bank_acceleration
        Actuator limits [rad/s], [rad/s^2]; ``bank_rate=None`` is pure sample and hold (then
        ``bank_acceleration`` must be ``None`` too); ``bank_acceleration=None`` is infinite.
    max_time
        Time [s] at which the flight is stopped with status ``"max_time"``.
    rtol
        DOP853 relative tolerance; ``atol = rtol [R, R, R, v, v, v]``, ``v = sqrt(mu / R)``.
    max_abs_gamma
        Raise ``RuntimeError`` if ``|gamma|`` exceeds this [rad] (as
        ``reference_three_dof.propagate`` does): in vertical flight the lift direction of a bank
        angle is undefined and the integration would stall (a slow, steep fall at the end of a
        dense-air dive gets there). ``None`` disables the check.

    Returns
    -------
    dict described in the module docstring.
    """
    if cycle <= 0.0:
        raise ValueError("cycle must be positive")
    if bank_rate is None and bank_acceleration is not None:
        raise ValueError("bank_acceleration needs a bank_rate (use bank_rate=np.inf)")
    if initial_sign is not None and initial_sign not in (1, -1):
        raise ValueError("initial_sign must be +1, -1 or None")
    if isinstance(law, dict):
        energy = np.asarray(law["energy"], dtype=float)
        if energy.ndim != 1 or np.any(np.diff(energy) <= 0.0):
            raise ValueError("law['energy'] must be 1-D and strictly increasing")
        for name in _LAW_TABLES:
            if np.shape(law[name]) != energy.shape:
                raise ValueError(f"law[{name!r}] must have the shape of law['energy']")

    state0 = np.asarray(state0, dtype=float)
    R = float(params["R"])
    mu = float(params["mu"])
    omega = float(params["omega"])
    final_speed = float(final_speed)
    cycle = float(cycle)
    max_time = float(max_time)
    c0, c1 = (float(x) for x in deadband)
    v_scale = np.sqrt(mu / R)
    atol = rtol * np.array([R, R, R, v_scale, v_scale, v_scale])
    _inertial_rhs = make_rhs(params)

    def speed_event(t: float, y: np.ndarray) -> float:
        x, yy, _z, vx, vy, vz = y.tolist()
        return math.sqrt((vx + omega * yy) ** 2 + (vy - omega * x) ** 2 + vz * vz) - final_speed

    speed_event.terminal = True  # type: ignore[attr-defined]
    speed_event.direction = -1.0  # type: ignore[attr-defined]

    def floor_event(t: float, y: np.ndarray) -> float:
        x, yy, z = y[:3].tolist()
        return math.sqrt(x * x + yy * yy + z * z) - R

    floor_event.terminal = True  # type: ignore[attr-defined]
    floor_event.direction = -1.0  # type: ignore[attr-defined]
    events = [speed_event, floor_event]

    if max_abs_gamma is not None:
        cos_limit = math.cos(max_abs_gamma)

        def steep_event(t: float, y: np.ndarray) -> float:
            # cos(gamma) = |V_rel x r| / (|V_rel| |r|)
            x, yy, z, vx, vy, vz = y.tolist()
            wx, wy, wz = vx + omega * yy, vy - omega * x, vz
            cx, cy, cz = wy * z - wz * yy, wz * x - wx * z, wx * yy - wy * x
            cross = math.sqrt(cx * cx + cy * cy + cz * cz)
            denom = math.sqrt((wx * wx + wy * wy + wz * wz) * (x * x + yy * yy + z * z))
            return cross / denom - cos_limit

        steep_event.terminal = True  # type: ignore[attr-defined]
        steep_event.direction = -1.0  # type: ignore[attr-defined]
        events.append(steep_event)

    pos, vel = r3.relative_to_inertial(R, omega, state0, 0.0)
    y = np.concatenate([pos, vel])
    rel = state0.copy()  # current planet-relative state, lon and psi unwrapped

    def to_relative(t: float, yy: np.ndarray, previous: np.ndarray) -> np.ndarray:
        out = r3.inertial_to_relative(R, omega, yy[:3], yy[3:], t)
        out[1] = _continue_angle(previous[1], out[1])
        out[5] = _continue_angle(previous[5], out[5])
        return out

    names = (
        "times", "bank", "bank_command", "rate", "sign", "speed", "energy", "drag", "hdot",
        "range_to_go", "crossrange",
    )  # fmt: skip
    hist: dict[str, list] = {name: [] for name in names}
    states: list[np.ndarray] = []

    sign = 0
    reversals = 0
    sigma_k = 0.0
    w_prev = 0.0
    status = None
    t_now = 0.0
    k = 0
    if rel[3] <= final_speed:
        status = "ok"
    while status is None:
        t_k = k * cycle
        if t_k >= max_time:  # only reachable when max_time is a multiple of the cycle
            status = "max_time"
            break
        nav = navigation(params, rel, t_k, target)
        chi = nav["crossrange"]
        if k == 0:
            sign = initial_sign if initial_sign is not None else (1 if chi >= 0.0 else -1)
        threshold = c0 + c1 * nav["speed"]
        if sign == 1 and chi < -threshold:
            sign, reversals = -1, reversals + 1
        elif sign == -1 and chi > threshold:
            sign, reversals = 1, reversals + 1
        sigma_cmd = sign * _bank_magnitude(law, nav)

        if bank_rate is None:  # pure sample and hold
            sigma_k, w = sigma_cmd, 0.0
        else:
            if k == 0:  # the vehicle starts at its first command (so e = 0, w = 0)
                sigma_k = sigma_cmd
            w = _actuator_rate(
                sigma_cmd - sigma_k, w_prev, cycle, float(bank_rate), bank_acceleration
            )

        hist["times"].append(t_k)
        hist["bank"].append(sigma_k)
        hist["bank_command"].append(sigma_cmd)
        hist["rate"].append(w)
        hist["sign"].append(sign)
        for name in ("speed", "energy", "drag", "hdot", "range_to_go", "crossrange"):
            hist[name].append(nav[name])
        states.append(rel.copy())

        s0, w0, tk0 = sigma_k, w, t_k

        def rhs(t: float, yy: np.ndarray, s0=s0, w0=w0, tk0=tk0) -> np.ndarray:
            return _inertial_rhs(t, yy, s0 + w0 * (t - tk0))

        t_end = min((k + 1) * cycle, max_time)
        sol = solve_ivp(
            rhs,
            (t_k, t_end),
            y,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=events,
        )
        if sol.status == -1:
            raise RuntimeError(f"integration failed at t={sol.t[-1]:.6g} s: {sol.message}")
        # Unwrap longitude and heading from the cycle start to its end; should either have moved
        # by more than pi / 4 (near a pole, a spin), unwrap over every solver step instead.
        end = to_relative(float(sol.t[-1]), sol.y[:, -1], rel)
        if max(abs(end[1] - rel[1]), abs(end[5] - rel[5])) > 0.25 * np.pi:
            for t_step, y_step in zip(sol.t[1:], sol.y[:, 1:].T, strict=True):
                rel = to_relative(float(t_step), y_step, rel)
        else:
            rel = end
        if sol.status == 1:
            times_hit = [ev[0] if ev.size else np.inf for ev in sol.t_events]
            hit = int(np.argmin(times_hit))
            if hit == 2:
                raise RuntimeError(
                    f"|gamma| exceeded max_abs_gamma={max_abs_gamma} rad at"
                    f" t={times_hit[2]:.6g} s (vertical flight; the bank is undefined there)"
                )
            t_now = float(sol.t_events[hit][0])
            y = sol.y_events[hit][0]
            status = "ok" if hit == 0 else "floor"
            break
        t_now = float(sol.t[-1])
        y = sol.y[:, -1]
        if t_end >= max_time:
            status = "max_time"
            break
        sigma_k = sigma_k + w * cycle
        w_prev = w
        k += 1

    final = navigation(params, rel, t_now, target)
    result: dict[str, Any] = {
        "status": status,
        "final_time": t_now,
        "altitude": final["altitude"],
        "speed": final["speed"],
        "flight_path_angle": final["flight_path_angle"],
        "longitude": final["longitude"],
        "latitude": final["latitude"],
        "heading": final["heading"],
        "range_to_go": final["range_to_go"],
        "crossrange_to_go": final["crossrange"],
        "reversals": int(reversals),
        "state": rel.copy(),
    }
    history = {
        name: np.asarray(hist[name], dtype=int if name == "sign" else float) for name in names
    }
    history["states"] = np.asarray(states, dtype=float).reshape(-1, 6)
    result["history"] = history
    for name, values in history.items():  # flat aliases; two names are taken by end values
        result[name + "_history" if name in ("speed", "range_to_go") else name] = values
    return result


def serial_campaign(
    params_list: Sequence[dict], state0_list: Sequence[Sequence[float]], law: float | dict, **kw
) -> list[dict]:
    """Fly each ``(params, state0)`` pair in turn with :func:`fly_guided_reference`.

    A plain Python loop, one flight after another, the way serial Monte Carlo tools run (used as
    a timing baseline); ``kw`` are the keyword arguments of :func:`fly_guided_reference`.
    """
    if len(params_list) != len(state0_list):
        raise ValueError("params_list and state0_list must have the same length")
    return [
        fly_guided_reference(p, s, law, **kw) for p, s in zip(params_list, state0_list, strict=True)
    ]
