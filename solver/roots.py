"""Brent's bracketed root finder, without scipy (the command line starts without ``scipy.optimize``).

``cablelink freq`` needs one root per answer, the buckling pretension (solver/buckling.py);
importing ``scipy.optimize`` for it costs about 0.35 s, longer than the rest of the command. This
module is the same algorithm as ``scipy.optimize.brentq`` (R. P. Brent, *Algorithms for
Minimization without Derivatives*, 1973, ch. 4, in the form of scipy's ``brentq``): the same
arithmetic in the same order, so the same iterates and the same root to the last bit
(tests/test_roots.py checks it against scipy on the buckling determinants and other functions).

Each step keeps a bracket ``[x, x_blk]`` with ``|f(x)| <= |f(x_blk)|`` and tries, in turn, inverse
quadratic interpolation (three distinct points) or the secant (two); the trial step is accepted
when it is shorter than half the previous step and stays well inside the bracket, otherwise the
step bisects. It stops when half the bracket is below ``(xtol + rtol |x|) / 2``.
"""
from __future__ import annotations

import math
from typing import Callable

#: the smallest relative tolerance brentq accepts (4 eps): finer is below the spacing of doubles
RTOL_MIN = 4.0 * 2.220446049250313e-16


def brent_root(f: Callable[[float], float], a: float, b: float, *, xtol: float = 2e-12,
               rtol: float = RTOL_MIN, maxiter: int = 100) -> float:
    """The root of ``f`` in the bracket ``[a, b]`` (``f(a) f(b) <= 0``), as ``scipy.optimize.brentq``.

    Parameters
    ----------
    f : callable
        A real function of one float; a NaN value stops the search.
    a, b : float
        The bracket's ends (either order).
    xtol, rtol : float
        Absolute and relative tolerance: the root is known to within ``xtol + rtol |x|``.
    maxiter : int
        At most this many steps.

    Returns
    -------
    float
        The root.

    Raises
    ------
    ValueError
        ``f(a)`` and ``f(b)`` have the same sign, ``f`` gave NaN, or a tolerance is too small.
    RuntimeError
        Not converged in ``maxiter`` steps.
    """
    if xtol <= 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < RTOL_MIN:
        raise ValueError(f"rtol too small ({rtol:g} < {RTOL_MIN:g})")

    def value(x):
        fx = float(f(x))
        if fx != fx:
            raise ValueError(f"the function value at x={x} is NaN; the root search cannot continue")
        return fx

    x_prev, x = float(a), float(b)
    f_prev, fx = value(x_prev), value(x)
    if f_prev * fx > 0:
        raise ValueError("f(a) and f(b) must have different signs")
    if f_prev == 0:
        return x_prev
    if fx == 0:
        return x
    x_blk = f_blk = 0.0                  # the bracket's other end and its value
    step_prev = step = 0.0               # the step before the last and the last
    for _ in range(maxiter):
        if f_prev != 0 and fx != 0 and math.copysign(1.0, f_prev) != math.copysign(1.0, fx):
            x_blk, f_blk = x_prev, f_prev            # the root lies between x_prev and x
            step_prev = step = x - x_prev
        if abs(f_blk) < abs(fx):                     # keep x the better end
            x_prev, x, x_blk = x, x_blk, x
            f_prev, fx, f_blk = fx, f_blk, fx
        delta = (xtol + rtol * abs(x)) / 2
        half = (x_blk - x) / 2
        if fx == 0 or abs(half) < delta:
            return x
        if abs(step_prev) > delta and abs(fx) < abs(f_prev):
            if x_prev == x_blk:                      # two points: the secant
                trial = -fx * (x - x_prev) / (fx - f_prev)
            else:                                    # three: inverse quadratic interpolation
                slope_prev = (f_prev - fx) / (x_prev - x)
                slope_blk = (f_blk - fx) / (x_blk - x)
                trial = -fx * (f_blk * slope_blk - f_prev * slope_prev) / (slope_blk * slope_prev * (f_blk - f_prev))
            if 2 * abs(trial) < min(abs(step_prev), 3 * abs(half) - delta):
                step_prev, step = step, trial        # a short step: the interpolation is trusted
            else:
                step_prev = step = half
        else:
            step_prev = step = half
        x_prev, f_prev = x, fx
        x += step if abs(step) > delta else (delta if half > 0 else -delta)
        fx = value(x)
    raise RuntimeError(f"no convergence in {maxiter} steps (last x = {x!r})")
