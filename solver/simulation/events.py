"""Taut/slack switches: locating them in a step, the states after them.

A switch of cable i is a zero of its switching function: the tension before clipping
``g_i = T0 + k (l_i - l0)`` (:mod:`.cables`) with T0 > 0, or with T0 = 0 and the tip at
(L, v(L)) ``-v(L)`` and ``v(L)`` (both cables are slack exactly at v(L) = 0 and swap there: cable 1,
anchored at +D, is taut for v(L) < 0). Over a step of length tau the integrator knows each
function's values and rates at both ends; the switch is the first root of their cubic Hermite
interpolant (:func:`hermite_root`), the step is cut there (or, T0 = 0 in the hold, taken through).
"""
from __future__ import annotations

from ..parameters import ParameterError, cable_taut


def diverged(t: float) -> ParameterError:
    """The error of a run whose tip went beyond the link's length at time ``t`` [s]: one sentence of cause,
    one of what to do (docs/conventions.md, "Hints and refusals", has the equations)."""
    return ParameterError("cables", f"the simulated motion grows without bound (the tip passes the link's length "
                          f"at t = {t:.3g} s): in this small-deflection model the cables' pull along the link "
                          "(their compression) makes the link buckle or flutter. Try a softer cable (smaller k), "
                          "less pretension T0, a wider bar D or a gentler manoeuvre, or leave the compression out "
                          "(axial_softening off); the equations: docs/conventions.md, \"Hints and refusals\"")


def swap_states(g1, g2, yd):
    """Cable states after a T0 = 0 swap with the tip at (L, v(L)): the cables swap where v(L) = 0,
    both at once, to the side v(L) is heading (cable 1 taut for v(L) < 0); at the step's start
    (``yd`` None) the tensions before clipping at the step's end decide."""
    return [cable_taut(g1), cable_taut(g2)] if yd is None else [yd < 0, yd > 0]


def switched(taut, new, t, events):
    """``new`` cable states, each change at time ``t`` appended to ``events`` as ``(t, cable, taut)``."""
    for j in (0, 1):
        if new[j] != taut[j]:
            events.append((t, j + 1, new[j]))
    return new


def first_switch(ends, taut, tau):
    """``(offset, cable)`` of the earliest taut/slack switch in a step of length ``tau``; ``ends`` per
    cable ``(g_start, g_end, g'_start, g'_end)`` (tension before clipping), ``taut`` the states at the start."""
    best = None
    for i, (ga, gb, va, vb) in enumerate(ends):
        if cable_taut(gb) == taut[i]:
            continue
        root = hermite_root(ga, gb, va, vb, tau) if cable_taut(ga) != cable_taut(gb) else 0.0
        if best is None or root < best[0]:
            best = (root, i)
    return best


def hermite_root(ga, gb, va, vb, tau):
    """First root in [0, tau] of the cubic Hermite interpolant of g (values ga, gb, slopes va, vb).

    With ``u = s/tau``, ``m_a = va tau``, ``m_b = vb tau`` the interpolant is
    ``g(u) = ga + m_a u + (3 (gb - ga) - 2 m_a - m_b) u^2 + (2 (ga - gb) + m_a + m_b) u^3``; its root is
    found by Newton's method kept inside a bracket that halves when a step leaves it (from the
    secant's root), converged to 1e-14 of the step. Returns the offset s [s] (tau for u = 1).
    """
    ma, mb = va * tau, vb * tau
    c0, c1 = ga, ma
    c2 = 3 * (gb - ga) - 2 * ma - mb
    c3 = 2 * (ga - gb) + ma + mb
    lo, hi = 0.0, 1.0                     # g(lo) on ga's side, g(hi) on gb's side
    u = ga / (ga - gb) if ga != gb else 0.5
    for _ in range(30):
        f = ((c3 * u + c2) * u + c1) * u + c0
        if f == 0.0:
            break
        if cable_taut(f) == cable_taut(ga):
            lo = u
        else:
            hi = u
        df = (3 * c3 * u + 2 * c2) * u + c1
        un = u - f / df if df != 0 else 0.5 * (lo + hi)
        # converged first: a Newton step that lands on the bracket's end it just moved is the root,
        # not a reason to bisect away from it (that cost up to 1e-8 tau)
        if abs(un - u) < 1e-14:
            u = min(max(un, lo), hi)
            break
        if not lo < un < hi:
            un = 0.5 * (lo + hi)
        u = un
    return float(min(max(u, 0.0), 1.0) * tau)


def hermite_excursions(ga, gb, va, vb, tau):
    """Steps whose cubic Hermite interpolant of g (arrays: values ga, gb, slopes va, vb, lengths tau)
    leaves the side both ends are on: a double crossing inside the step (a cable slack, or taut, for
    less than a step), which :func:`first_switch` does not see (it looks for a switch only where g's
    sign at the end differs from the state). Boolean array.

    The interpolant of :func:`hermite_root`, ``g(u) = ga + c1 u + c2 u^2 + c3 u^3``, has its extrema in
    (0, 1) at the roots of ``3 c3 u^2 + 2 c2 u + c1``; an excursion is an extremum there of the other
    sign. Only steps with ``|ga| < |c1| + |c2| + |c3|`` can have one (the bound of ``g - ga`` on [0, 1]).
    """
    import numpy as np

    ga, gb, va, vb, tau = np.broadcast_arrays(*(np.asarray(v, float) for v in (ga, gb, va, vb, tau)))
    ma, mb = va * tau, vb * tau
    c2, c3 = 3 * (gb - ga) - 2 * ma - mb, 2 * (ga - gb) + ma + mb
    out = np.zeros(ga.shape, bool)
    maybe = np.flatnonzero((ga * gb > 0) & (np.abs(ga) < np.abs(ma) + np.abs(c2) + np.abs(c3)))
    if maybe.size == 0:
        return out
    g0, c1, c2, c3 = ga.ravel()[maybe], ma.ravel()[maybe], c2.ravel()[maybe], c3.ravel()[maybe]
    A, B = 3 * c3, 2 * c2
    disc = B * B - 4 * A * c1
    hit = np.zeros(maybe.size, bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        for u in ((-B + sq) / (2 * A), (-B - sq) / (2 * A), -c1 / B):     # (the last: A = 0, a quadratic)
            inside = np.isfinite(u) & (u > 0) & (u < 1) & (disc >= 0)
            hit |= inside & ((((c3 * u + c2) * u + c1) * u + g0) * g0 < 0)
    out.ravel()[maybe[hit]] = True
    return out
