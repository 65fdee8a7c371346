"""What a valid input is: one definition per input, used concretely and traced.

Every public entry point describes its inputs as a list of ``(Rule, value)`` items built
by the functions here. :func:`check` raises ``ValueError`` for the first concrete value
that breaks its rule, naming the argument and the allowed range, before anything is
compiled; :func:`holds` gives the traced bool that the solvers turn into
``Status.INVALID_INPUT`` for that element of a batch (and only that element). Because both
read the same items, a concrete input that raises is exactly a traced input that is
flagged.

Models say what their own parameters must satisfy with a ``validity()`` method (a list of
items, default: every float leaf finite); their constructors check it concretely.
"""

from __future__ import annotations

from collections.abc import Iterable

import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np

from ._validate import Rule, concrete_array

__all__ = [
    "Item",
    "check",
    "holds",
    "entry_items",
    "vehicle_items",
    "planet_items",
    "limit_items",
    "finite_leaves",
    "needs_temperature",
    "check_temperature",
]

Item = tuple[Rule, object]

ENTRY_ALTITUDE = Rule("entry.altitude", 0.0, np.inf)
ENTRY_SPEED = Rule("entry.speed", 0.0, lo_open=True, unit="(length/time)")
ENTRY_ANGLE = Rule(
    "entry.flight_path_angle",
    -np.pi / 2,
    np.pi / 2,
    unit="rad",
    hint="The angle is in radians; for degrees build the state with "
    "EntryState.from_degrees(altitude, speed, flight_path_angle_deg)",
)
FLOOR = Rule("floor_altitude", 0.0, np.inf)
EXIT = Rule("exit_altitude", 0.0, np.inf)
INTERFACE = Rule("interface_altitude", 0.0, np.inf)
SKIP = Rule("skip_altitude", 0.0, np.inf)
MIN_SPEED = Rule("min_speed", 0.0, np.inf)
MAX_TIME = Rule("max_time", 0.0, lo_open=True, unit="(time)")


def finite_leaves(name: str, tree) -> list[Item]:
    """Every inexact array leaf of ``tree`` finite (the default model validity)."""
    leaves = jtu.tree_leaves(eqx.filter(tree, eqx.is_inexact_array))
    return [(Rule(f"{name} parameters"), x) for x in leaves]


def entry_items(entry) -> list[Item]:
    """The entry state: altitude >= 0, speed > 0, flight-path angle in [-pi/2, pi/2];
    and the state's own further rules (``validity()``, e.g. the 3-DOF state's latitude)."""
    extra = getattr(entry, "validity", None)
    return [
        (ENTRY_ALTITUDE, entry.altitude),
        (ENTRY_SPEED, entry.speed),
        (ENTRY_ANGLE, entry.flight_path_angle),
    ] + (list(extra()) if extra is not None else [])


def vehicle_items(vehicle, prefix: str = "vehicle.") -> list[Item]:
    """The vehicle's own rules (area over mass, nose radius) and its aero model's."""
    items = [(r._replace(name=prefix + r.name), v) for r, v in vehicle.validity()]
    return items + list(_model_items(vehicle.aero, prefix + "aero"))


def planet_items(planet, prefix: str = "planet.") -> list[Item]:
    """The planet's rules (radius, mu, g0, Sutton-Graves constant) and its atmosphere's."""
    items = [(r._replace(name=prefix + r.name), v) for r, v in planet.validity()]
    return items + list(_model_items(planet.atmosphere, prefix + "atmosphere"))


def _model_items(model, name: str) -> Iterable[Item]:
    validity = getattr(model, "validity", None)
    if validity is None:
        return finite_leaves(name, model)
    return [(r._replace(name=f"{name}.{r.name}"), v) for r, v in validity()]


def needs_temperature(tree) -> str | None:
    """The class name of the first node of ``tree`` that reads the Mach number (its
    ``needs_temperature`` is True: a Mach table, a schedule in Mach), else ``None``.

    Structural (class attributes and static fields), so it works on traced models too.
    """
    found: list[str] = []

    def mark(node) -> bool:
        if isinstance(node, eqx.Module) and getattr(node, "needs_temperature", False) is True:
            found.append(type(node).__name__)
            return True
        return False

    jtu.tree_leaves(tree, is_leaf=mark)
    return found[0] if found else None


def check_temperature(atmosphere, *models: tuple[str, object]) -> None:
    """Raise ``ValueError`` if one of the ``(name, model)`` pairs reads the Mach number and
    ``atmosphere`` has no temperature (where the Mach number would be NaN)."""
    if getattr(atmosphere, "has_temperature", False):
        return
    for name, model in models:
        which = needs_temperature(model)
        if which is not None:
            raise ValueError(
                f"{name} ({which}) reads the Mach number and needs an atmosphere with "
                "temperature (e.g. planets.EARTH_US76 or Exponential(..., temperature=...)); "
                f"planet.atmosphere is {type(atmosphere).__name__} without temperature"
            )


def limit_items(
    floor=None,
    exit_altitude=None,
    interface=None,
    min_speed=None,
    max_time=None,
    skip_altitude=None,
) -> list[Item]:
    """The flight's limits (each optional): altitudes and speed >= 0, time limit > 0."""
    pairs = [
        (FLOOR, floor),
        (INTERFACE, interface),  # before the exit altitude, which defaults to it
        (EXIT, exit_altitude),
        (SKIP, skip_altitude),
        (MIN_SPEED, min_speed),
        (MAX_TIME, max_time),
    ]
    return [(r, v) for r, v in pairs if v is not None]


def check_one_flight(entry, caller: str) -> None:
    """Raise ``ValueError`` when an entry-state field has a batch axis: ``caller`` flies
    one flight (a batch goes through ``jax.vmap`` or :func:`jaxentry.sweep`). Under
    ``vmap`` the fields are 0-d, so this never fires inside a batched call."""
    for name in type(entry).__dataclass_fields__:
        shape = jnp.shape(getattr(entry, name))
        if shape != ():
            raise ValueError(
                f"{caller} flies one trajectory: entry.{name} must be a scalar; got shape "
                f"{shape}. For a batch, pass the same entry to jaxentry.sweep(planet, "
                f"vehicle, entry) (1-D fields of one length, the others scalars) or "
                f"jax.vmap over {caller}"
            )


def check(items: Iterable[Item]) -> None:
    """Raise ``ValueError`` for the first concrete value that breaks its rule."""
    for rule, value in items:
        rule.check(value)


def holds(items: Iterable[Item]):
    """Traced: True when every value of every item satisfies its rule."""
    ok = jnp.asarray(True)
    for rule, value in items:
        ok = ok & jnp.all(jnp.asarray(rule.holds(value)))
    return ok


def check_below(name: str, value, other_name: str, other) -> None:
    """Raise ``ValueError`` unless concrete ``value < other`` (e.g. floor below entry)."""
    a, b = concrete_array(value), concrete_array(other)
    if a is None or b is None:
        return
    if not np.all(a < b):
        raise ValueError(f"{name} must be below {other_name} ({b.tolist()}); got {a.tolist()}")
