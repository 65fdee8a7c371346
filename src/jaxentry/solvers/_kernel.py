"""The fast kernel: one adaptive Runge-Kutta integration per trajectory, in one while loop.

Where the diffrax path (:mod:`._segments`) restarts a ``diffeqsolve`` at every event, this
kernel takes every step of a flight in a single loop: an embedded pair given as a
:class:`Tableau` (:data:`TSIT5`, Tsitouras' 5(4) pair, the tableau, error estimate and
5th-order dense output of ``diffrax.Tsit5``; or :data:`DOPRI8`, Prince and Dormand's 8(7)
pair with diffrax's ``Dopri8`` tableau and dense output, for tight tolerances), diffrax's integral
step-size controller (safety 0.9, factors 0.2-10, error order p + 1, RMS norm, its initial
step and its fail-fast ``dtmin``), and a ``hook`` the caller gives, called on every
accepted step to watch its events. Nothing is root-found inside the loop: a hook keeps the
:class:`Anchor` (start time, size, start state: seven numbers) of each step it will need,
and after the loop the caller rebuilds those steps (:func:`rebuild`, bit for bit the same
stages) and finds its crossings on their dense output, once per trajectory, with
:func:`crossing`. The loop carries a few numbers per watched event, not the stages.

Under ``vmap`` each lane takes its own steps (per-lane step sizes); a batch costs the
steps of its longest member and nothing per event.

Derivatives: forward mode through ``kind="lax"``, reverse mode through equinox's
checkpointed while loop (``kind="checkpointed"``, treeverse checkpointing); the step-size
choice is not differentiated (as in diffrax), the crossings are (implicit function, one
Newton step on a root found without gradients).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import diffrax
import equinox.internal as eqxi
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..core._status import RUNNING, Status

__all__ = [
    "Anchor",
    "Step",
    "Tableau",
    "TSIT5",
    "DOPRI8",
    "integrate",
    "interpolate",
    "rebuild",
    "crossing",
    "loop_kind",
]

SAFETY, FACTOR_MIN, FACTOR_MAX = 0.9, 0.2, 10.0

# Tsit5 (Tsitouras 2011), as in diffrax.Tsit5: stages 2..7 (the 7th is y1, FSAL).
_C = np.array([0.161, 0.327, 0.9, 0.9800255409045096857298102862870245954942137979563, 1.0, 1.0])
_A = (
    (0.161,),
    (-0.008480655492356988544426874250230774675121177393430, 0.33548065549235698854442687425),
    (
        2.8971530571054934321304325941929387649248872877018,
        -6.3594484899750748431481599123836256259527006474156,
        4.3622954328695814110177273181908868610278133597137,
    ),
    (
        5.3258648284392566044288779208405113178364762530970,
        -11.748883564062827877747170339785772961887441782598,
        7.4955393428898362083046047845643581556586791615181,
        -0.092495066361755249256502079332071916113499834060295,
    ),
    (
        5.8614554429464200286592514869826478903943376661648,
        -12.920969317847109291706118681783359395417807519557,
        8.1593678985761586431804007945392534851819183211350,
        -0.071584973281400997224530542525829738691272131473635,
        -0.028269050394068382909003057212712241467176336268797,
    ),
)
_B = np.array(
    [
        0.096460766818065229518167313165128763337119952381579,
        0.01,
        0.47988965041449957477524953229059651991304046219903,
        1.3790085741037418931922748218568727707564626430913,
        -3.2900695154360806799010475857117963850115683290894,
        2.3247105240997739824153559183987657961090602332229,
    ]
)
_B_HAT = np.array(
    [
        0.094680755765839458074788762557589228561175273577246,
        0.0091835655403432530967763639366453137598137462409840,
        0.48777052842476157078556425996312282415166919597613,
        1.2342975669304789856551096738842376540355399307481,
        -2.7077123499835254548811099750593216706896051669381,
        1.8666284181705870357537193995662114986662555052441,
        1 / 66,
    ]
)
_E = np.concatenate([_B, [0.0]]) - _B_HAT  # b - b_hat, the embedded error weights


@dataclasses.dataclass(frozen=True, eq=False)
class Tableau:
    """An explicit embedded Runge-Kutta pair whose last stage is first-same-as-last.

    With s stages: ``c`` and ``a`` are the nodes and rows of stages 2 to s - 1 (stage s is
    the step's end, ``y1``), ``b`` the s - 1 weights of ``y1``, ``e`` the s weights of the
    error estimate, ``order`` the order of ``y1`` (the controller's error order is
    ``order + 1``, as in diffrax) and ``weights(theta)`` the s dense-output weights of the
    stage increments ``h f``.
    """

    name: str
    c: np.ndarray
    a: tuple
    b: np.ndarray
    e: np.ndarray
    order: int
    weights: Callable[[Any], Array]

    @property
    def stages(self) -> int:
        return len(self.b) + 1

    @property
    def error_order(self) -> float:
        return float(self.order + 1)


class Anchor(NamedTuple):
    """Where a step starts and how long it is: all :func:`rebuild` needs."""

    t0: Float[Array, ""]
    h: Float[Array, ""]
    y0: Float[Array, " n"]


def empty_anchor(y0: Array) -> Anchor:
    z = jnp.zeros_like(y0[0])
    return Anchor(z, z, jnp.zeros_like(y0))


class Step(NamedTuple):
    """One accepted step: enough for its dense output (:func:`interpolate`).

    ``k`` holds the stage increments ``h f(stage)`` (seven for Tsit5, fourteen for Dopri8:
    the number names the tableau), the last at the step's end.
    """

    t0: Float[Array, ""]
    h: Float[Array, ""]
    y0: Float[Array, " n"]
    k: Float[Array, "7 n"]

    @property
    def y1(self) -> Float[Array, " n"]:
        return _combine(self.y0, tableau_of(self.k).b, list(self.k[:-1]))

    @property
    def anchor(self) -> Anchor:
        return Anchor(self.t0, self.h, self.y0)


def rebuild(vf: Callable, anchor: Anchor, tableau: Tableau | None = None) -> Step:
    """The step that starts at ``anchor``: its stages, recomputed (the same arithmetic)."""
    t0, h, y0 = anchor
    _, _, _, ks = rk_step(vf, t0, y0, vf(t0, y0), h, TSIT5 if tableau is None else tableau)
    return Step(t0, h, y0, ks)


def _stage_weights(theta) -> Array:
    """The dense-output weights b_i(theta) of diffrax's Tsit5 interpolation."""
    t = theta
    b1 = (
        -1.0530884977290216
        * t
        * (t - 1.3299890189751412)
        * (t**2 - 1.4364028541716351 * t + 0.7139816917074209)
    )
    b2 = 0.1017 * t**2 * (t**2 - 2.1966568338249754 * t + 1.2949852507374631)
    b3 = 2.490627285651252793 * t**2 * (t**2 - 2.38535645472061657 * t + 1.57803468208092486)
    b4 = -16.54810288924490272 * (t - 1.21712927295533244) * (t - 0.61620406037800089) * t**2
    b5 = 47.37952196281928122 * (t - 1.203071208372362603) * (t - 0.658047292653547382) * t**2
    b6 = -34.87065786149660974 * (t - 1.2) * (t - 0.666666666666666667) * t**2
    b7 = 2.5 * (t - 1) * (t - 0.6) * t**2
    return jnp.stack([b1, b2, b3, b4, b5, b6, b7])


#: Tsitouras' 5(4) pair (diffrax's ``Tsit5``): 7 stages, 5th-order dense output.
TSIT5 = Tableau("Tsit5", _C[:5], _A, _B, _E, 5, _stage_weights)


def _dopri8() -> Tableau:
    tab = diffrax.Dopri8.tableau
    coeffs = np.asarray(diffrax.Dopri8.interpolation_cls.eval_coeffs)

    def weights(theta):
        return theta * jax.vmap(jnp.polyval, in_axes=(0, None))(jnp.asarray(coeffs), theta)

    rows = tuple(tuple(float(x) for x in row) for row in tab.a_lower[:-1])
    return Tableau(
        "Dopri8",
        np.asarray(tab.c[:-1]),
        rows,
        np.asarray(tab.b_sol[:-1]),
        np.asarray(tab.b_error),
        8,
        weights,
    )


#: Prince and Dormand's 8(7) pair with diffrax's ``Dopri8`` tableau and dense output:
#: 14 stages, fewer steps at tight tolerances.
DOPRI8 = _dopri8()
_BY_STAGES = {t.stages: t for t in (TSIT5, DOPRI8)}


#: The diffrax solvers the kernel runs, with their tableaus (the one list of them:
#: ``SolverOptions`` reads its keys).
TABLEAUS = {diffrax.Tsit5: TSIT5, diffrax.Dopri8: DOPRI8}


def tableau_for(solver) -> Tableau:
    """The kernel's tableau of a diffrax solver (``Tsit5`` or ``Dopri8``)."""
    if type(solver) not in TABLEAUS:
        raise ValueError(
            f"the fast kernel runs Tsit5 or Dopri8; got solver={type(solver).__name__}"
        )
    return TABLEAUS[type(solver)]


def tableau_of(k: Array) -> Tableau:
    """The tableau whose stage increments ``k`` (``(..., stages, n)``) are."""
    return _BY_STAGES[k.shape[-2]]


def interpolate(step: Step, theta) -> Float[Array, " n"]:
    """The state at ``t0 + theta h`` (theta in [0, 1]) on the step's dense output."""
    return step.y0 + tableau_of(step.k).weights(theta) @ step.k


def _combine(y, weights, ks):
    """``y + sum_i w_i k_i`` over the nonzero weights, in order (the same arithmetic
    wherever a step is taken or rebuilt)."""
    terms = [w * k for w, k in zip(weights, ks, strict=False) if w != 0]
    return y + sum(terms) if terms else y


def rk_step(vf: Callable, t, y, f0, h, tableau: Tableau | None = None):
    """One step of ``tableau`` (default Tsit5) from (t, y) with f0 = vf(t, y): (y1, f1,
    error estimate, stages)."""
    tab = TSIT5 if tableau is None else tableau
    ks = [h * f0]
    for c, row in zip(tab.c, tab.a, strict=True):
        ks.append(h * vf(t + c * h, _combine(y, row, ks)))
    y1 = _combine(y, tab.b, ks)
    f1 = vf(t + h, y1)
    ks.append(h * f1)
    err = sum(e * k for e, k in zip(tab.e, ks, strict=True) if e != 0)
    return y1, f1, err, jnp.stack(ks)


def _rms(x):
    return jnp.sqrt(jnp.mean(x**2))


def initial_step(vf: Callable, t0, y0, f0, rtol: float, atol: float, error_order: float = 6.0):
    """Hairer's initial step, as diffrax's ``PIDController`` selects it."""
    scale = atol + jnp.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    small = (d0 < 1e-5) | (d1 < 1e-5)
    h0 = jnp.where(small, 1e-6, 0.01 * d0 / jnp.where(small, 1.0, d1))
    f1 = vf(t0 + h0, y0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    max_d = jnp.maximum(d1, d2)
    h1 = jnp.where(
        max_d <= 1e-15,
        jnp.maximum(1e-6, h0 * 1e-3),
        (0.01 / jnp.where(max_d <= 1e-15, 1.0, max_d)) ** (1 / error_order),
    )
    return jnp.minimum(100 * h0, h1)


class _Carry(NamedTuple):
    t: Array
    y: Array
    f: Array
    h: Array  # the controller's next step (before clipping to the end time)
    n: Array  # steps tried, accepted or not
    status: Array
    last: Anchor  # the last accepted step
    watch: Any  # the hook's state


def integrate(
    vf: Callable,
    t0,
    y0: Float[Array, " n"],
    t_end,
    hook: Callable,
    watch0: Any,
    status0,
    *,
    rtol: float,
    atol: float,
    dtmin: float,
    dtmax: float | None,
    dt0: float | None,
    max_steps: int,
    kind: str,
    checkpoints: int | None,
    tableau: Tableau | None = None,
):
    """Integrate ``y' = vf(t, y)`` from ``t0`` until ``hook`` ends it or ``t_end``.

    ``hook(watch, step, y1, f1) -> (watch, status)`` is called on every accepted step
    (``y1, f1``: the state and its derivative at the step's end); a status other than
    ``RUNNING`` ends the integration after that step. Returns (t, y, status, last
    accepted step, watch, steps tried). The status is the hook's, or ``TIME_LIMIT`` at
    ``t_end``, ``MAX_STEPS`` after ``max_steps`` tries, ``SOLVER_FAILED`` when the step
    falls below ``dtmin`` (a non-finite state shrinks the step until it does), or
    ``status0`` unchanged when it is not ``RUNNING`` (nothing is integrated).

    ``kind`` is equinox's while-loop kind: ``"lax"`` (forward mode) or
    ``"checkpointed"`` (reverse mode, ``checkpoints`` as in
    ``diffrax.RecursiveCheckpointAdjoint``). ``tableau``: the pair (default
    :data:`TSIT5`).
    """
    tab = TSIT5 if tableau is None else tableau
    t0 = jnp.asarray(t0, y0.dtype)
    f0 = vf(t0, y0)
    h_init = (
        initial_step(vf, t0, y0, f0, rtol, atol, tab.error_order)
        if dt0 is None
        else jnp.asarray(dt0)
    )
    if dtmax is not None:
        h_init = jnp.minimum(h_init, dtmax)
    h_init = jax.lax.stop_gradient(h_init)
    carry0 = _Carry(
        jnp.asarray(t0, y0.dtype),
        y0,
        f0,
        h_init,
        jnp.asarray(0),
        jnp.asarray(status0),
        empty_anchor(y0),
        watch0,
    )

    def cond(c: _Carry):
        return c.status == RUNNING

    def body(c: _Carry) -> _Carry:
        h = jnp.minimum(c.h, t_end - c.t)
        y1, f1, err, ks = rk_step(vf, c.t, c.y, c.f, h, tab)
        finite = jnp.all(jnp.isfinite(y1)) & jnp.all(jnp.isfinite(f1))
        y_scale = jnp.maximum(jnp.abs(c.y), jnp.abs(jnp.where(finite, y1, c.y)))
        ratio = jax.lax.stop_gradient(_rms(err / (atol + rtol * y_scale)))
        ok = finite & jnp.isfinite(ratio)
        accept = ok & (ratio < 1)
        inv = 1.0 / jnp.where(ok & (ratio > 0), ratio, 1.0)
        raw = jnp.where(ratio > 0, SAFETY * inv ** (1 / tab.error_order), FACTOR_MAX)
        factor = jnp.clip(
            raw,
            jnp.where(accept, 1.0, FACTOR_MIN),
            jnp.where(accept, FACTOR_MAX, SAFETY),
        )
        factor = jnp.where(ok, factor, FACTOR_MIN)
        h_next = jax.lax.stop_gradient(h * factor)
        if dtmax is not None:
            h_next = jnp.minimum(h_next, dtmax)
        step = Step(c.t, h, c.y, ks)
        watch, event = hook(c.watch, step, y1, f1)
        t1 = c.t + h
        status = jnp.where(t1 >= t_end, Status.TIME_LIMIT, RUNNING)
        status = jnp.where(event != RUNNING, event, status)
        status = jnp.where(accept, status, RUNNING)
        status = jnp.where(h_next < dtmin, Status.SOLVER_FAILED, status)
        status = jnp.where(c.n + 1 >= max_steps, Status.MAX_STEPS, status)
        # an accepted last try ends on its own terms, not on the budget
        status = jnp.where(accept & (c.n + 1 >= max_steps) & (event != RUNNING), event, status)

        def pick(new, old):
            return jnp.where(accept, new, old)

        return _Carry(
            pick(t1, c.t),
            pick(y1, c.y),
            pick(f1, c.f),
            h_next,
            c.n + 1,
            status,
            jax.tree.map(pick, step.anchor, c.last),
            jax.tree.map(pick, watch, c.watch),
        )

    out = eqxi.while_loop(
        cond, body, carry0, max_steps=max_steps, kind=kind, checkpoints=checkpoints
    )
    return out.t, out.y, out.status, out.last, out.watch, out.n


def loop_kind(adjoint, segments: int) -> tuple[str, int | None]:
    """The while-loop kind and checkpoints for a diffrax adjoint, on a kernel that does in
    one loop what the diffrax path does in ``segments`` solves: ``ForwardMode`` is a plain
    ``lax`` loop; a ``RecursiveCheckpointAdjoint`` with c checkpoints per solve is a
    checkpointed loop with c * segments in all (None stays None: equinox's choice)."""
    if type(adjoint).__name__ == "ForwardMode":
        return "lax", None
    c = getattr(adjoint, "checkpoints", None)
    return "checkpointed", None if c is None else c * segments


def crossing(g: Callable, data: Any, lo, hi, iterations: int = 24):
    """The root of ``theta -> g(theta, data)`` in [lo, hi], differentiable in ``data``.

    If ``g`` has the same sign at both ends, ``hi`` is returned. The root is found
    without gradients by the Illinois method (regula falsi that halves the value kept at
    an end twice in a row: superlinear, and the bracket shrinks every iteration; no
    derivative, so nothing depends on the accuracy of one), until the bracket is a few
    rounding errors wide (``4 eps`` in theta, typically 8 to 12 iterations) or after
    ``iterations``; under ``vmap`` a batch iterates until its slowest lane has converged
    (the converged lanes keep their bracket). Then one Newton step carries
    the derivative through the implicit function theorem: ``theta* - g(theta*) /
    g'(theta*)`` has the value theta* (``g`` is zero there) and the tangent
    ``-(dg/d data) / g'``.
    """
    frozen = jax.lax.stop_gradient(data)
    lo, hi = jax.lax.stop_gradient(lo), jax.lax.stop_gradient(hi)
    ga, gb = g(lo, frozen), g(hi, frozen)
    bracketed = jnp.sign(ga) * jnp.sign(gb) <= 0

    width = 4 * jnp.finfo(jnp.result_type(lo)).eps

    def unfinished(s):
        i, a, b, *_ = s
        return bracketed & (i < iterations) & (jnp.abs(b - a) > width)

    def body(s):
        i, a, b, fa, fb, side = s
        denom = fb - fa
        x = (a * fb - b * fa) / jnp.where(denom != 0, denom, 1.0)
        x = jnp.where((denom != 0) & jnp.isfinite(x), x, 0.5 * (a + b))
        x = jnp.clip(x, jnp.minimum(a, b), jnp.maximum(a, b))
        fx = g(x, frozen)
        replace_a = jnp.sign(fx) == jnp.sign(fa)
        # Illinois: the end kept for the second time running has its value halved
        fb = jnp.where(replace_a & (side == -1), 0.5 * fb, fb)
        fa = jnp.where(~replace_a & (side == 1), 0.5 * fa, fa)
        a, fa = jnp.where(replace_a, x, a), jnp.where(replace_a, fx, fa)
        b, fb = jnp.where(replace_a, b, x), jnp.where(replace_a, fb, fx)
        # a root hit exactly: the bracket collapses onto it
        a, b = jnp.where(fx == 0, x, a), jnp.where(fx == 0, x, b)
        return i + 1, a, b, fa, fb, jnp.where(replace_a, -1, 1)

    fa0, fb0 = jnp.where(bracketed, ga, 1.0), jnp.where(bracketed, gb, -1.0)
    start = (jnp.asarray(0), lo, hi, fa0, fb0, jnp.asarray(0))
    _, a, b, fa, fb, _ = jax.lax.while_loop(unfinished, body, start)
    root = jnp.where(jnp.abs(fa) <= jnp.abs(fb), a, b)
    root = jax.lax.stop_gradient(jnp.where(bracketed, root, hi))
    value, slope = jax.jvp(lambda th: g(th, data), (root,), (jnp.ones_like(root),))
    slope = jax.lax.stop_gradient(slope)
    safe = bracketed & (slope != 0) & jnp.isfinite(slope)
    newton = root - value / jnp.where(safe, slope, 1.0)
    # the step moves nothing (g is ~0 at the root) but carries the tangent
    return jnp.where(safe, newton - jax.lax.stop_gradient(newton - root), root)


def event_crossing(step: Step, status, events):
    """Where in ``step`` the terminal event that ended the flight happened: (theta, status).

    ``events`` is a sequence of ``(status_code, fired, g)`` with ``g(theta, step)`` the
    event's condition, in priority order: the first listed that fired ends the flight (as
    in diffrax, which keeps the first-listed event of a step), so one root find serves
    whichever it is. With none fired, theta is 1 (the step's end) and ``status`` is kept.
    """
    code, which = jnp.asarray(status), jnp.asarray(-1)
    for i, (st, fired, _) in reversed(list(enumerate(events))):
        code = jnp.where(fired, st, code)
        which = jnp.where(fired, i, which)

    def g(theta, s):
        value = jnp.ones_like(theta)
        for i, (_, _, gi) in enumerate(events):
            value = jnp.where(which == i, gi(theta, s), value)
        return value

    theta = crossing(g, step, jnp.zeros_like(step.h), jnp.ones_like(step.h))
    return jnp.where(which >= 0, theta, jnp.ones_like(theta)), code
