"""``optimise_program(method="slsqp")``: scipy's SLSQP on the metrics and their Jacobian.

Sequential quadratic programming takes each constraint as a linearised inequality of its
own, so a problem with many (a path constraint's nodes) or strongly active ones (a limit
ridden along an arc) needs no penalty weight to be tuned: the regime where the augmented
Lagrangian's quadratic penalty makes its inner problems ill-conditioned. The values and
their Jacobian come from one jitted forward-mode evaluation (cached on the point, since
SLSQP asks for the objective and the constraints separately).

Stopped short (the iteration limit, or a failed line search) at an infeasible point, it
returns the best feasible iterate it passed through, if there was one: a long run that
crept along the constraints for its last iterations should not end on a point that
misses them by a hair.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.optimize


class SlsqpOutcome(NamedTuple):
    z: np.ndarray  # the scaled parameters at the end
    y: np.ndarray  # (objective, normalised constraints) there
    jacobian: np.ndarray  # dy/dz there
    multipliers: np.ndarray  # >= 0, one per constraint row (NNLS on the active rows)
    history: list  # the objective after each SLSQP iteration
    success: bool
    message: str  # scipy's, and whether an earlier iterate was returned
    kkt: float
    gradient_norm: float


def multipliers_and_kkt(df, dg, g, active_tol):
    """Non-negative multipliers of the active rows minimising |df + dg^T lam| (NNLS), and
    the KKT residual (inf-norm of that stationarity and of the complementarity)."""
    lam = np.zeros(len(g))
    active = g >= -active_tol
    if active.any():
        lam_a, _ = scipy.optimize.nnls(dg[active].T, -df)
        lam[active] = lam_a
    stationarity = df + (lam @ dg if len(g) else 0.0)
    complementarity = float(np.max(np.abs(lam * g))) if len(g) else 0.0
    kkt = max(float(np.max(np.abs(stationarity))), complementarity)
    return lam, kkt, float(np.linalg.norm(stationarity))


def slsqp(evaluate, n_par, n_con, sign, f_scale, max_iterations, ftol, constraint_tol):
    """Run SLSQP from z = 0. ``evaluate(z) -> (y, dy/dz)`` (numpy), y = (objective,
    normalised constraints <= 0)."""
    cache: dict = {}

    def raw(z):
        """The evaluation at z, kept for the last point asked (SLSQP asks for the
        objective, the constraints and their Jacobians separately; the result's point is
        the last one it asked for)."""
        key = np.asarray(z, dtype=float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = evaluate(np.asarray(z, dtype=float))
        return cache[key]

    def ev(z):
        y, J = raw(z)
        if not np.all(np.isfinite(y)):  # a failed flight: a bad point, not a crash
            y = np.where(np.isfinite(y), y, 1e6)
            J = np.where(np.isfinite(J), J, 0.0)
        return y, J

    def feasible(y):
        """A finite point where every normalised constraint holds."""
        return bool(np.all(np.isfinite(y)) and np.max(y[1:], initial=-np.inf) <= constraint_tol)

    history: list = []
    iterates: list = []  # (z, objective, feasible) after each iteration

    def after_iteration(z):
        y = ev(z)[0]
        history.append(float(y[0]))
        iterates.append((np.array(z, dtype=float), sign * float(y[0]), feasible(raw(z)[0])))

    res = scipy.optimize.minimize(
        lambda z: sign * ev(z)[0][0] / f_scale,
        np.zeros(n_par),
        jac=lambda z: sign * ev(z)[1][0] / f_scale,
        constraints=[
            {"type": "ineq", "fun": lambda z: -ev(z)[0][1:], "jac": lambda z: -ev(z)[1][1:]}
        ]
        if n_con
        else [],
        method="SLSQP",
        callback=after_iteration,
        options={"maxiter": int(max_iterations), "ftol": float(ftol)},
    )
    z, message = np.asarray(res.x), str(res.message)
    y, J = raw(z)  # unmasked: a failed flight's NaN stays visible
    if not res.success and not feasible(y):
        best = [(f, k) for k, (_, f, ok) in enumerate(iterates) if ok]
        if best:
            f, k = min(best)  # sign * objective: the smallest is the best
            z = iterates[k][0]
            y, J = raw(z)
            message += (
                f"; the last iterate misses the constraints: the best feasible one is "
                f"returned (iteration {k + 1} of {len(iterates)})"
            )
    df, dg, g = sign * J[0] / f_scale, J[1:], y[1:]
    lam, kkt, gnorm = multipliers_and_kkt(df, dg, g, max(constraint_tol, 1e-8))
    return SlsqpOutcome(z, y, J, lam, history, bool(res.success), message, kkt, gnorm)
