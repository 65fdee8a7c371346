"""The dispersed inputs of a campaign: one random stream per input, one key per sample.

:class:`Dispersions` maps input names (``"entry.speed"``, ``"vehicle.area_over_mass"``,
``"planet.atmosphere"``, ...; the paths of :func:`jaxentry.sensitivities`) to declared
distributions (:mod:`jaxentry.studies._distributions`). The draws are reproducible by
construction:

* input ``name`` draws from its own stream ``fold_in(key, id(name))`` (``id`` a stable
  32-bit hash of the name), so adding, removing or reordering inputs leaves the others'
  draws unchanged;
* sample ``i`` of that input draws from ``fold_in(stream, i)``, so sample ``i`` is the same
  whatever the number of samples, the batch size, the number of devices or processes, and
  whether the campaign was stopped early and continued.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Int, PRNGKeyArray

from ._distributions import AbstractDistribution, DensityProfile
from ._sensitivity import _getter, _parse, get_parameter

__all__ = ["Dispersions", "stream_id"]


def stream_id(name: str) -> int:
    """The stable 32-bit stream number of an input name (BLAKE2b of its UTF-8 bytes)."""
    digest = hashlib.blake2b(name.strip().encode(), digest_size=4).digest()
    return int.from_bytes(digest, "little")


class Dispersions(eqx.Module):
    """Named inputs and the distributions of their perturbations.

    Arguments:
        spec: ``{name: distribution}``: scalar inputs of ``(planet, vehicle, entry,
            bank)`` by path (``"entry.flight_path_angle"``,
            ``"vehicle.aero.cd0"``, ``"planet.atmosphere.rho0"``, an array leaf with an
            index ``"...lift[1,0]"``) with :class:`~jaxentry.dispersions.Normal`,
            :class:`~jaxentry.dispersions.Uniform` or
            :class:`~jaxentry.dispersions.TruncatedNormal`; and ``"planet.atmosphere"``
            with a :class:`~jaxentry.dispersions.DensityProfile`.

    :meth:`draw` gives the perturbations of samples ``indices`` from a key (per input
    stream, per sample key), :meth:`apply` the dispersed problem of one sample.
    """

    names: tuple[str, ...] = eqx.field(static=True)
    distributions: tuple[AbstractDistribution, ...]

    def __init__(self, spec: Mapping[str, AbstractDistribution]):
        if isinstance(spec, Dispersions):
            self.names, self.distributions = spec.names, spec.distributions
            return
        if not isinstance(spec, Mapping) or not spec:
            raise ValueError(
                "dispersions must be a non-empty {name: distribution} mapping, e.g. "
                "{'entry.speed': Normal(5.0)}"
            )
        names, dists = [], []
        for name, dist in spec.items():
            if not isinstance(name, str):
                raise TypeError(f"dispersions: input names must be strings; got {name!r}")
            name = name.strip()
            if not isinstance(dist, AbstractDistribution):
                raise TypeError(
                    f"dispersions[{name!r}] must be a distribution (Normal, Uniform, "
                    f"TruncatedNormal, DensityProfile); got {type(dist).__name__}"
                )
            if isinstance(dist, DensityProfile):
                if name != "planet.atmosphere":
                    raise ValueError(
                        f"dispersions[{name!r}]: a DensityProfile disperses "
                        "'planet.atmosphere' only"
                    )
            elif name == "planet.atmosphere":
                raise ValueError(
                    "dispersions['planet.atmosphere'] must be a DensityProfile; disperse "
                    "a scalar of the model by its path, e.g. 'planet.atmosphere.rho0'"
                )
            else:
                _parse(name)  # the path's syntax, before anything is drawn
            names.append(name)
            dists.append(dist)
        if len(set(names)) != len(names):
            raise ValueError(f"dispersions: an input is named twice in {names}")
        ids = [stream_id(n) for n in names]
        if len(set(ids)) != len(ids):  # pragma: no cover - a 32-bit collision
            raise ValueError(f"dispersions: two names share a stream number: {names}")
        self.names, self.distributions = tuple(names), tuple(dists)

    def check(self, problem: tuple) -> None:
        """Raise ``ValueError`` naming an input that ``problem = (planet, vehicle, entry,
        bank)`` does not have (or that is not a float scalar)."""
        for name, dist in zip(self.names, self.distributions, strict=True):
            if isinstance(dist, DensityProfile):
                dist.apply(problem[0].atmosphere, jnp.zeros(dist.shape))
            else:
                get_parameter(problem, name)

    def draw(self, key: PRNGKeyArray, indices: Int[ArrayLike, " m"]) -> dict[str, Array]:
        """The perturbations of samples ``indices``: name -> array of shape
        ``(m, *distribution.shape)``; sample ``i`` of input ``name`` from
        ``fold_in(fold_in(key, stream_id(name)), i)``."""
        idx = jnp.asarray(indices, jnp.uint32)
        out = {}
        for name, dist in zip(self.names, self.distributions, strict=True):
            stream = jax.random.fold_in(key, stream_id(name))
            out[name] = jax.vmap(lambda i, s=stream, d=dist: d.sample(jax.random.fold_in(s, i)))(
                idx
            )
        return out

    def apply(self, problem: tuple, draws: Mapping[str, Array]) -> tuple:
        """``problem = (planet, vehicle, entry, bank)`` dispersed by one sample's
        ``draws`` (name -> perturbation, no batch axis)."""
        for name, dist in zip(self.names, self.distributions, strict=True):
            get = _getter(name, check=False)
            _, _, index = _parse(name)
            old = get(problem) if isinstance(dist, DensityProfile) else _getter(name)(problem)
            if index is None:
                new = dist.apply(old, draws[name])
            else:
                new = old.at[index].set(dist.apply(old[index], draws[name]))
            if not isinstance(dist, DensityProfile):
                new = jnp.asarray(new, old.dtype)
            problem = eqx.tree_at(get, problem, new)
        return problem

    def columns(self, draws: Mapping[str, Array]) -> tuple[tuple[str, ...], np.ndarray]:
        """The draws as a table: (column names, (m, k) array); a profile's nodes are
        columns ``"planet.atmosphere@H"`` (the log-factor at altitude H)."""
        names, cols = [], []
        for name, dist in zip(self.names, self.distributions, strict=True):
            d = np.asarray(draws[name])
            if isinstance(dist, DensityProfile):
                for k, h in enumerate(np.asarray(dist.altitudes)):
                    names.append(f"{name}@{h:g}")
                    cols.append(d[:, k])
            else:
                names.append(name)
                cols.append(d)
        return tuple(names), np.stack(cols, axis=1)
