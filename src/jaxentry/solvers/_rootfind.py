"""A bracketing root finder for event location (Chandrupatla's method).

diffrax locates an event by a root find of the triggered event's condition on the dense
interpolant of the step in which its sign changed, passing the step as
``options=dict(lower=t_prev, upper=t_next)``. An unbracketed Newton iteration there can
fail to converge (a root near an extremum of the condition, two roots in one step, a
condition that is flat at the root), and diffrax then fails the whole solve. This root
finder never leaves the bracket and always converges: it keeps a sign-changing interval
and steps by inverse quadratic interpolation when that is safe, by bisection otherwise
(Chandrupatla 1997, "A new hybrid quadratic/bisection algorithm for finding the zero of a
nonlinear function without using derivatives", Adv. Eng. Software 28(3)). It converges
superlinearly on smooth conditions and in at most ~log2(width / tol) steps always.

The function diffrax hands to the root finder returns one value per event (zero for the
events that did not trigger); they are summed, so the root is that of the triggered one.

If the ends of the bracket do not change sign (a condition that jumps, such as an event
disarmed for part of the step), the iteration still ends inside the bracket, at the jump
or at the end with the smaller ``|f|``: the step's best estimate. It reports success in
every case: an event location is never a reason to fail a solve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import optimistix as optx
from jaxtyping import Array, Bool, PyTree, Scalar

__all__ = ["Chandrupatla", "SummedEvents"]


def _scalar(fn, y, args):
    value, aux = fn(y, args)
    leaves = jtu.tree_leaves(value)
    total = sum(jnp.asarray(v, jnp.result_type(y)) for v in leaves)
    return total, aux


class _State(eqx.Module):
    a: Scalar  # the newest point
    b: Scalar  # the other end of the sign-changing interval
    c: Scalar  # the previous a or b (for the quadratic)
    fa: Scalar
    fb: Scalar
    fc: Scalar
    t: Scalar  # where the next point lies in (a, b), as a fraction from a
    done: Bool[Array, ""]


class Chandrupatla(optx.AbstractRootFinder):
    """Bracketing root finder for a scalar function on ``[lower, upper]``.

    Needs ``options=dict(lower=..., upper=...)`` (diffrax passes the step's ends).

    Arguments:
        rtol, atol: the iteration ends when the bracket is narrower than
            ``2 (atol + rtol |t|)``; the root returned is the end with the smaller ``|f|``.
    """

    rtol: float
    atol: float
    norm: ClassVar[Callable[[PyTree], Scalar]] = jnp.abs

    def init(self, fn, y, args, options, f_struct, aux_struct, tags) -> _State:
        del aux_struct, tags
        dtype = jnp.result_type(y)
        lower = jnp.asarray(options["lower"], dtype)
        upper = jnp.asarray(options["upper"], dtype)
        f_lo, _ = _scalar(fn, lower, args)
        f_hi, _ = _scalar(fn, upper, args)
        # start from the whole interval: a = upper, b = c = lower, first point the middle
        return _State(
            a=upper,
            b=lower,
            c=lower,
            fa=f_hi,
            fb=f_lo,
            fc=f_lo,
            t=jnp.asarray(0.5, dtype),
            done=self._converged(upper, lower, f_hi, f_lo),
        )

    def _converged(self, a, b, fa, fb):
        xm = jnp.where(jnp.abs(fa) < jnp.abs(fb), a, b)
        fm = jnp.minimum(jnp.abs(fa), jnp.abs(fb))
        tol = self.atol + self.rtol * jnp.abs(xm)
        return (jnp.abs(b - a) < 2 * tol) | (fm == 0) | (jnp.sign(fa) == jnp.sign(fb))

    def _best(self, state: _State):
        return jnp.where(jnp.abs(state.fa) <= jnp.abs(state.fb), state.a, state.b)

    def step(self, fn, y, args, options, state: _State, tags):
        del y, options, tags
        a, b, fa, fb = state.a, state.b, state.fa, state.fb
        xt = a + state.t * (b - a)
        ft, aux = _scalar(fn, xt, args)
        ft = jnp.where(jnp.isfinite(ft), ft, fa)  # a NaN point: shrink towards b
        same = jnp.sign(ft) == jnp.sign(fa)
        # new bracket (a, b) with f(a) = ft, and c the point dropped
        c = jnp.where(same, a, b)
        fc = jnp.where(same, fa, fb)
        b = jnp.where(same, b, a)
        fb = jnp.where(same, fb, fa)
        a, fa = xt, ft
        tol = self.atol + self.rtol * jnp.abs(jnp.where(jnp.abs(fa) < jnp.abs(fb), a, b))
        width = jnp.abs(b - a)
        tl = jnp.clip(tol / jnp.where(width > 0, width, 1.0), 0.0, 0.5)
        xi = (a - b) / jnp.where(c != b, c - b, 1.0)
        phi = (fa - fb) / jnp.where(fc != fb, fc - fb, 1.0)
        iqi_ok = (phi**2 < xi) & ((1 - phi) ** 2 < 1 - xi)
        den_ab = jnp.where(fb != fa, fb - fa, 1.0)
        den_bc = jnp.where(fb != fc, fb - fc, 1.0)
        den_ca = jnp.where(fc != fa, fc - fa, 1.0)
        den_x = jnp.where(b != a, b - a, 1.0)
        t_iqi = fa / den_ab * fc / den_bc - (c - a) / den_x * fa / den_ca * fb / den_bc
        t = jnp.where(iqi_ok, t_iqi, 0.5)
        t = jnp.clip(jnp.where(jnp.isfinite(t), t, 0.5), tl, 1.0 - tl)
        done = state.done | self._converged(a, b, fa, fb)
        new = _State(a=a, b=b, c=c, fa=fa, fb=fb, fc=fc, t=t, done=done)
        # when already converged, keep the state (the loop may run on for other lanes)
        new = jtu.tree_map(lambda n, o: jnp.where(state.done, o, n), new, state)
        return self._best(new), new, aux

    def terminate(self, fn, y, args, options, state: _State, tags):
        del fn, y, args, options, tags
        return state.done, optx.RESULTS.successful

    def postprocess(self, fn, y, aux, args, options, state: _State, tags, result):
        del fn, y, args, options, tags, result
        return self._best(state), aux, {}


class SummedEvents(optx.AbstractRootFinder):
    """Any scalar optimistix root finder, made to locate diffrax events.

    diffrax hands an event's root finder a function returning one value per event (zero
    for those that did not trigger); scalar root finders such as ``optx.Bisection`` need
    one value. This adapter sums them (the root is then the triggered event's) and
    delegates every call to ``root_finder``. ``SolverOptions`` wraps a user's root finder
    in it, so any optimistix root finder can be passed.
    """

    root_finder: optx.AbstractRootFinder

    @property
    def rtol(self):
        return self.root_finder.rtol

    @property
    def atol(self):
        return self.root_finder.atol

    @property
    def norm(self):
        return self.root_finder.norm

    def init(self, fn, y, args, options, f_struct, aux_struct, tags):
        f_scalar = jax.ShapeDtypeStruct((), jnp.result_type(y))
        return self.root_finder.init(_summed(fn), y, args, options, f_scalar, aux_struct, tags)

    def step(self, fn, y, args, options, state, tags):
        return self.root_finder.step(_summed(fn), y, args, options, state, tags)

    def terminate(self, fn, y, args, options, state, tags):
        return self.root_finder.terminate(_summed(fn), y, args, options, state, tags)

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        return self.root_finder.postprocess(_summed(fn), y, aux, args, options, state, tags, result)


def _summed(fn):
    def scalar_fn(y, args):
        return _scalar(fn, y, args)

    return scalar_fn


def event_root_finder(tolerance: float) -> Chandrupatla:
    """The default event root finder at a relative time tolerance ``tolerance``."""
    return Chandrupatla(rtol=tolerance, atol=1e-2 * tolerance)
