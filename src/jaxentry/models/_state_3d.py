"""The 3-DOF entry state over a rotating planet, and its conversions.

Planet-relative spherical state (the one the 3-DOF equations integrate): altitude,
longitude (east positive, in the planet-fixed frame), geocentric latitude, speed relative
to the planet (and to its co-rotating atmosphere), flight-path angle (negative below the
local horizontal, as in the planar model) and heading (azimuth of the horizontal part of
the planet-relative velocity, clockwise from north: 0 north, pi/2 east).

Inertial frame: planet-centred, z along the rotation axis (north), coinciding with the
planet-fixed frame at time 0 and rotating from it at ``planet.rotation_rate`` about z.
Inertial velocity = planet-relative velocity + omega x r.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float, concrete_array
from ._planet import Planet
from ._state import EntryState

__all__ = ["EntryState3D", "local_basis"]


def local_basis(longitude, latitude):
    """The planet-fixed Cartesian components of the local (up, east, north) unit vectors.

    Returns three arrays of shape (*batch, 3).
    """
    so, co = jnp.sin(longitude), jnp.cos(longitude)
    sa, ca = jnp.sin(latitude), jnp.cos(latitude)
    up = jnp.stack([ca * co, ca * so, sa], axis=-1)
    east = jnp.stack([-so, co, jnp.zeros_like(so)], axis=-1)
    north = jnp.stack([-sa * co, -sa * so, ca], axis=-1)
    return up, east, north


def _rotate_z(vec, angle):
    c, s = jnp.cos(angle), jnp.sin(angle)
    x, y, z = vec[..., 0], vec[..., 1], vec[..., 2]
    return jnp.stack([c * x - s * y, s * x + c * y, z], axis=-1)


class EntryState3D(eqx.Module):
    """A planet-relative entry state for the 3-DOF model (rotating, oblate planet).

    Arguments:
        altitude: altitude above the spherical surface, radius minus ``planet.radius``
            [length], >= 0.
        speed: speed relative to the planet [length/time], > 0.
        flight_path_angle: angle of the planet-relative velocity to the local horizontal
            [rad], negative below it.
        longitude: planet-fixed longitude [rad], east positive. Default 0.
        latitude: geocentric latitude [rad], in (-pi/2, pi/2). Default 0.
        heading: azimuth of the planet-relative velocity [rad], clockwise from north
            (pi/2: due east, the default).

    With ``latitude = 0`` and ``heading = pi/2`` over a non-rotating spherical planet
    with zero bank, the 3-DOF solve is the planar one (``EntryState`` with the first
    three fields). Values are checked by the solvers, as for :class:`EntryState`.
    """

    altitude: Float[Array, "*batch"] = eqx.field(converter=as_float)
    speed: Float[Array, "*batch"] = eqx.field(converter=as_float)
    flight_path_angle: Float[Array, "*batch"] = eqx.field(converter=as_float)
    longitude: Float[Array, "*batch"] = eqx.field(converter=as_float, default=0.0)
    latitude: Float[Array, "*batch"] = eqx.field(converter=as_float, default=0.0)
    heading: Float[Array, "*batch"] = eqx.field(converter=as_float, default=np.pi / 2)

    @classmethod
    def from_degrees(
        cls,
        altitude: Float[ArrayLike, "*batch"],
        speed: Float[ArrayLike, "*batch"],
        flight_path_angle_deg: Float[ArrayLike, "*batch"],
        longitude_deg: Float[ArrayLike, "*batch"] = 0.0,
        latitude_deg: Float[ArrayLike, "*batch"] = 0.0,
        heading_deg: Float[ArrayLike, "*batch"] = 90.0,
    ) -> EntryState3D:
        """Build with the angles in degrees (heading clockwise from north)."""
        rad = lambda x: jnp.deg2rad(as_float(x))  # noqa: E731
        return cls(
            altitude,
            speed,
            rad(flight_path_angle_deg),
            rad(longitude_deg),
            rad(latitude_deg),
            rad(heading_deg),
        )

    def validity(self) -> list:
        """The rules of the fields beyond the planar ones: latitude inside (-pi/2, pi/2)
        (the spherical equations are singular at the poles), longitude and heading
        finite."""
        return [
            (
                Rule("entry.latitude", -np.pi / 2, np.pi / 2, True, True, unit="rad"),
                self.latitude,
            ),
            (Rule("entry.longitude", unit="rad"), self.longitude),
            (Rule("entry.heading", unit="rad"), self.heading),
        ]

    @property
    def flight_path_angle_deg(self) -> Float[Array, "*batch"]:
        """Flight-path angle in degrees, negative below the horizontal."""
        return jnp.rad2deg(self.flight_path_angle)

    @property
    def heading_deg(self) -> Float[Array, "*batch"]:
        """Heading in degrees, clockwise from north."""
        return jnp.rad2deg(self.heading)

    @property
    def planar(self) -> EntryState:
        """The planar entry state of the same altitude, speed and flight-path angle."""
        return EntryState(self.altitude, self.speed, self.flight_path_angle)

    # -- frames ---------------------------------------------------------------------------
    def to_inertial(
        self, planet: Planet, time: Float[ArrayLike, ""] = 0.0
    ) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch 3"]]:
        """Inertial position [length] and velocity [length/time] at ``time`` [time].

        The velocity is the planet-relative one plus omega x r.
        """
        up, east, north = local_basis(self.longitude, self.latitude)
        r = planet.radius + self.altitude
        sg, cg = jnp.sin(self.flight_path_angle), jnp.cos(self.flight_path_angle)
        sh, ch = jnp.sin(self.heading), jnp.cos(self.heading)
        v_up, v_east, v_north = self.speed * sg, self.speed * cg * sh, self.speed * cg * ch
        v_east = v_east + planet.rotation_rate * r * jnp.cos(self.latitude)
        pos = r[..., None] * up
        vel = v_up[..., None] * up + v_east[..., None] * east + v_north[..., None] * north
        angle = planet.rotation_rate * as_float(time)
        return _rotate_z(pos, angle), _rotate_z(vel, angle)

    @classmethod
    def from_inertial(
        cls,
        planet: Planet,
        position: Float[ArrayLike, "*batch 3"],
        velocity: Float[ArrayLike, "*batch 3"],
        time: Float[ArrayLike, ""] = 0.0,
    ) -> EntryState3D:
        """The planet-relative state of an inertial position [length] and velocity
        [length/time] at ``time`` [time]; heading in (-pi, pi], longitude in (-pi, pi]."""
        angle = -planet.rotation_rate * as_float(time)
        pos = _rotate_z(as_float(position), angle)
        vel = _rotate_z(as_float(velocity), angle)
        r = jnp.linalg.norm(pos, axis=-1)
        lat = jnp.arcsin(pos[..., 2] / r)
        lon = jnp.arctan2(pos[..., 1], pos[..., 0])
        omega = planet.rotation_rate
        # planet-relative velocity: v - omega x r, omega = (0, 0, omega)
        rel = vel - omega * jnp.stack([-pos[..., 1], pos[..., 0], jnp.zeros_like(r)], axis=-1)
        up, east, north = local_basis(lon, lat)
        vu, ve, vn = (jnp.sum(rel * e, axis=-1) for e in (up, east, north))
        speed = jnp.linalg.norm(rel, axis=-1)
        gamma = jnp.arctan2(vu, jnp.hypot(ve, vn))
        heading = jnp.arctan2(ve, vn)
        return cls(r - planet.radius, speed, gamma, lon, lat, heading)

    @classmethod
    def from_hyperbolic(
        cls,
        planet: Planet,
        v_infinity: Float[ArrayLike, "*batch"],
        periapsis_altitude: Float[ArrayLike, "*batch"],
        interface_altitude: Float[ArrayLike, "*batch"],
        *,
        longitude: Float[ArrayLike, "*batch"] = 0.0,
        latitude: Float[ArrayLike, "*batch"] = 0.0,
        heading: Float[ArrayLike, "*batch"] = np.pi / 2,
    ) -> EntryState3D:
        """The planet-relative state at the entry interface of a hyperbolic arrival.

        The two-body (Keplerian, J2-free) approach hyperbola of excess speed
        ``v_infinity`` [length/time] and periapsis altitude ``periapsis_altitude``
        [length] (the vacuum periapsis, below the interface for an entry) is followed
        inbound to ``interface_altitude`` [length]: inertial speed
        sqrt(v_inf^2 + 2 mu / r) by energy, inertial flight-path angle from the angular
        momentum r_p v_p. ``longitude``, ``latitude`` [rad] place the interface point and
        ``heading`` [rad, clockwise from north] is the **inertial** azimuth there; the
        result is planet-relative (omega x r taken off).
        """
        rp_c, ri_c = concrete_array(periapsis_altitude), concrete_array(interface_altitude)
        if rp_c is not None and ri_c is not None and np.any(rp_c > ri_c):
            raise ValueError(
                "periapsis_altitude must be <= interface_altitude (an arrival whose vacuum "
                f"periapsis lies above the interface never enters); got {rp_c} > {ri_c}"
            )
        mu = planet.mu
        v_inf = as_float(v_infinity)
        r_p = planet.radius + as_float(periapsis_altitude)
        r_i = planet.radius + as_float(interface_altitude)
        v_p = jnp.sqrt(v_inf**2 + 2.0 * mu / r_p)
        v_i = jnp.sqrt(v_inf**2 + 2.0 * mu / r_i)
        gamma_i = -jnp.arccos(jnp.clip(r_p * v_p / (r_i * v_i), -1.0, 1.0))
        lon, lat, head = as_float(longitude), as_float(latitude), as_float(heading)
        sg, cg = jnp.sin(gamma_i), jnp.cos(gamma_i)
        v_up = v_i * sg
        v_east = v_i * cg * jnp.sin(head) - planet.rotation_rate * r_i * jnp.cos(lat)
        v_north = v_i * cg * jnp.cos(head)
        speed = jnp.sqrt(v_up**2 + v_east**2 + v_north**2)
        gamma = jnp.arctan2(v_up, jnp.hypot(v_east, v_north))
        return cls(r_i - planet.radius, speed, gamma, lon, lat, jnp.arctan2(v_east, v_north))

    @classmethod
    def from_b_plane(
        cls,
        planet: Planet,
        v_infinity: Float[ArrayLike, "*batch 3"],
        b_dot_t: Float[ArrayLike, "*batch"],
        b_dot_r: Float[ArrayLike, "*batch"],
        interface_altitude: Float[ArrayLike, "*batch"],
        *,
        time: Float[ArrayLike, ""] = 0.0,
    ) -> EntryState3D:
        """The planet-relative state at the entry interface of an arrival given by its
        excess-velocity vector and B-plane aim point.

        ``v_infinity`` [length/time] is the incoming asymptote's velocity in the planet's
        inertial equatorial frame (z along the spin axis, x the prime meridian at time
        0); the B-plane is spanned by ``T = S x z / |S x z|`` and ``R = S x T`` with
        ``S = v_infinity / |v_infinity|``, and ``b_dot_t``, ``b_dot_r`` [length] place the
        aim point in it (the usual convention with the planet's equator as the reference
        plane; |B| is the impact parameter). The two-body (Keplerian, J2-free) hyperbola
        through that aim point is followed inbound to ``interface_altitude`` [length],
        reached at ``time`` [time] (which sets the planet's rotation angle), and the state
        is made planet-relative with :meth:`from_inertial`. Its vacuum periapsis radius
        is ``(mu / v_inf^2) (sqrt(1 + |B|^2 v_inf^4 / mu^2) - 1)``.
        """
        vinf = as_float(v_infinity)
        bt, br = as_float(b_dot_t), as_float(b_dot_r)
        if vinf.shape[-1:] != (3,):
            raise ValueError(f"v_infinity must have a last axis of 3; got shape {vinf.shape}")
        vc = concrete_array(vinf)
        if vc is not None:
            norm = np.linalg.norm(vc, axis=-1)
            if not np.all(np.isfinite(vc)) or np.any(norm <= 0):
                raise ValueError("v_infinity must be a finite, non-zero vector")
            if np.any(np.hypot(vc[..., 0], vc[..., 1]) <= 1e-12 * norm):
                raise ValueError(
                    "v_infinity is along the planet's spin axis: the B-plane's T axis "
                    "(S x z) is undefined"
                )
        btc, brc = concrete_array(bt), concrete_array(br)
        mu = planet.mu
        speed_inf = jnp.linalg.norm(vinf, axis=-1)
        a = mu / speed_inf**2  # |semi-major axis|
        if btc is not None and brc is not None and vc is not None:
            b_c = np.hypot(btc, brc)
            if np.any(b_c <= 0):
                raise ValueError("the aim point |B| = hypot(b_dot_t, b_dot_r) must be > 0")
            a_c = float(planet.mu) / np.linalg.norm(vc, axis=-1) ** 2
            rp_c = a_c * (np.sqrt(1.0 + (b_c / a_c) ** 2) - 1.0)
            ri_c = concrete_array(planet.radius + as_float(interface_altitude))
            if ri_c is not None and np.any(rp_c > ri_c):
                raise ValueError(
                    "the aim point's vacuum periapsis lies above the interface (the arrival "
                    f"never enters): periapsis radius {rp_c} > interface radius {ri_c}"
                )
        s_hat = vinf / speed_inf[..., None]
        z = jnp.zeros_like(s_hat).at[..., 2].set(1.0)
        t_hat = jnp.cross(s_hat, z)
        t_hat = t_hat / jnp.linalg.norm(t_hat, axis=-1, keepdims=True)
        r_hat = jnp.cross(s_hat, t_hat)
        b_vec = bt[..., None] * t_hat + br[..., None] * r_hat
        b = jnp.linalg.norm(b_vec, axis=-1)
        b_hat = b_vec / b[..., None]
        e = jnp.sqrt(1.0 + (b / a) ** 2)
        sq = jnp.sqrt(e**2 - 1.0)
        h_hat = jnp.cross(b_hat, s_hat)  # the orbit normal: r x v -> v_inf (B x S)
        p_hat = s_hat / e[..., None] + (sq / e)[..., None] * b_hat  # towards periapsis
        q_hat = jnp.cross(h_hat, p_hat)
        semi_latus = a * (e**2 - 1.0)
        r_i = planet.radius + as_float(interface_altitude)
        cos_f = jnp.clip((semi_latus / r_i - 1.0) / e, -1.0, 1.0)
        f = -jnp.arccos(cos_f)  # inbound: before periapsis
        cf, sf = jnp.cos(f)[..., None], jnp.sin(f)[..., None]
        pos = r_i[..., None] * (cf * p_hat + sf * q_hat)
        vel = jnp.sqrt(mu / semi_latus)[..., None] * (-sf * p_hat + (e[..., None] + cf) * q_hat)
        return cls.from_inertial(planet, pos, vel, time)
