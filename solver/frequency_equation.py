r"""The exact frequency equation of the link (Eqs. 26-35) and its effects.

Derivation (paper's notation, motor locked, ``v(s, t) = Psi(s) sin(w t)``)
--------------------------------------------------------------------------
With the cables' compression ``P`` (``cable_pretension``; 0 in the paper),
Eq. 22 becomes the beam-column equation ``EI Psi'''' + P Psi'' - rho w^2 Psi = 0``.
In ``xi = s/L`` with ``lam = beta L``, ``beta^4 = rho w^2/EI`` (Eq. 29) and
``p = P L^2/EI``::

    psi'''' + p psi'' - lam^4 psi = 0,
    psi = A sin(a xi) + B cos(a xi) + C exp(-g xi) + D' 2 exp(-g) sinh(g xi)/g,
    a^2 = (sqrt(p^2 + 4 lam^4) + p)/2,   g^2 = (sqrt(p^2 + 4 lam^4) - p)/2.

For p = 0, a = g = lam and this is Eq. 30 rewritten in a basis that neither
overflows nor cancels (the paper's sinh/cosh reach 1e27 by mode 20 and their
difference is what matters); the last function tends to 2 xi as g -> 0, so
the basis stays independent down to the static case under compression.

Boundary conditions (the paper's Eqs. 23-25 at zero effects):

* root, Eq. 25 / ``hub_compliance``: ``psi(0) = 0``, ``psi''(0) = kh psi'(0)``
  with ``kh = k_hub L/EI`` (``kh = inf``: ``psi'(0) = 0``);
* tip moment, Eq. 23 / ``payload_offset`` (``eps = e/L``):
  ``T2 = psi'' - lam^4 (Mp eps psi + (Mp eps^2 + Gamma) psi') = 0``;
* tip shear, Eq. 24 / ``cable_pretension``:
  ``T1 = psi''' + p psi' + lam^4 Mp (psi + eps psi') - Kt psi = 0``
  with ``Mp = mp/(rho L)``, ``Gamma = Jp/(rho L^3)``, ``Kt = K_tip L^3/EI``.

Two combinations ``phi1, phi2`` of the basis satisfy the root conditions
exactly (the paper's Eqs. 33-34 do the same for the clamped root); the tip
conditions on them give the 2x2 determinant of Eq. 35, whose simple zeros
are the natural frequencies. Every root is bracketed and *counted* with the
Wittrick-Williams algorithm (:func:`eigen_count`), so none is missed or
doubled, then refined to machine precision by Anderson-Bjorck's method
(:func:`refine_roots`: one transcription for a single configuration's floats
and for arrays over configurations and modes).

The formulas have one owner each, imported here (and re-exported under
their names of before): the groups, wavenumbers, basis, tip conditions and
determinant in :mod:`solver.beam_column`, the count in
:mod:`solver.wittrick_williams`; this module brackets and refines the roots.
A link with located effects (a point mass, a hinge, segments of their own
EI and rho; issue 11) is solved by :mod:`solver.segmented`, which reuses the
basis, root pair, the tip terms (:func:`solver.beam_column.tip_determinant`), sub-element stiffness and this
module's bracketing; rigs without them never leave this module.
"""
from __future__ import annotations

import math

import numpy as np

# the owners of the formulas; the names they had here stay importable from here (solver.segmented,
# solver.mode_shapes, solver.buckling and scripts import them so), hence the names not used below
from .beam_column import (Groups, _basis, _basis_table, _hub_weights, _root_coefficients,  # noqa: F401
                          beam_column_wavenumbers, determinant, determinant_function, determinant_scalar, groups_of,
                          scalar_groups, tip_conditions, wavenumbers)
from .limits import LIMITS
from .errors import SolverError
from .parameters import ParameterError
from .wittrick_williams import (_EPS, _LAM_H_MAX, _P_H2_MAX, P_CLAMPED_PINNED, _count_point,  # noqa: F401
                                _element_rows, _element_stiffness, _element_stiffness_scalar, _eliminate,
                                _negatives_2x2, _nonzero, _sub_elements, _tip_block, _COUNT_FIELDS, eigen_count)

__all__ = [
    "Groups", "BucklingError", "groups_of", "wavenumbers", "determinant", "eigen_count",
    "eigenvalues", "eigenvalues_scalar", "scalar_groups", "SolverError", "EIGEN_MODES_MAX",
    # (from solver.beam_column and solver.wittrick_williams)
    "beam_column_wavenumbers", "determinant_function", "determinant_scalar", "tip_conditions", "P_CLAMPED_PINNED",
]

EIGEN_MODES_MAX = LIMITS.frequency_modes     # (solver.limits: also `cablelink freq --modes`)


class BucklingError(ParameterError):
    """The cables' compression is at or past the link's buckling load."""


# --------------------------------------------------------------------------
# roots


_NO_DIGITS = ("the frequency equation cannot be solved to full precision for these values "
              "(a root below lam = 1e-4 or an extreme ratio of parameters)")


def refine_roots(det, lo, f_lo, hi, f_hi, xp=np, maxiter=100):
    """The root of ``det`` in each bracket ``lo < hi`` (``f_lo f_hi < 0``), to a bracket ``4 eps lam`` wide.

    The one root refinement of the frequency solver, written once for one bracket in floats (``xp = math``:
    ``det(lam)``; the single configuration, uniform or segmented) and for arrays of brackets (``xp = numpy``:
    ``det(lam, index)`` evaluates the rows ``index`` still open; sweeps, batches): the same steps, tolerances
    and stopping rule, only the selections spelled as ``if`` for a float (numpy's calls cost more than the
    arithmetic on one number) and as ``np.where`` on arrays.

    Anderson-Bjorck (regula falsi, the retained end's value scaled by ``m = 1 - f_c/f_b`` when the same end
    is kept twice, by 1/2 when ``m <= 0``: superlinear, and a bracket at every step) on ``det(lam)/lam^6``:
    the same zeros and signs, but the polynomial growth of the determinant (its tip terms, up to ``lam^10``)
    is mostly divided out, which leaves a nearly sinusoidal function (6.4 steps per root instead of 8.0 on
    random rigs). Each point is kept ``tol = 2 eps lam`` inside the bracket, so the bracket closes on the
    root: the same stopping rule as brentq (``rtol = 4 eps``). A bracket without a sign change or a NaN
    value (the determinant lost its digits) is a :class:`SolverError`; a bracket not closed in ``maxiter``
    steps (values near overflow) is finished by Brent's method (:func:`solver.roots.brent_root`).

    Returns the root (a float) or the roots (an array shaped as ``lo``).
    """
    floats = xp is math
    eps2 = 2.0 * _EPS
    # a sign change to refine, or a root at an end, or a bracket already closed; else (also a NaN) the
    # determinant lost its digits
    if floats:
        if f_lo == 0 or f_hi == 0:
            return lo if f_lo == 0 else hi
        if not (f_lo < 0 < f_hi or f_hi < 0 < f_lo):
            raise SolverError("params", _NO_DIGITS)
        a, b = lo, hi
        a3, b3 = a * a * a, b * b * b
        fa, fb = f_lo / (a3 * a3), f_hi / (b3 * b3)
        if b - a <= 2.0 * eps2 * b:
            return b if abs(fb) <= abs(fa) else a
    else:
        a, b, f_lo, f_hi = (np.asarray(v, float) for v in (lo, hi, f_lo, f_hi))
        at_end = (f_lo == 0) | (f_hi == 0)
        if not np.all(at_end | (f_lo < 0) & (0 < f_hi) | (f_hi < 0) & (0 < f_lo)):
            raise SolverError("params", _NO_DIGITS)
        a3, b3 = a * a * a, b * b * b
        fa, fb = f_lo / (a3 * a3), f_hi / (b3 * b3)
        roots = np.where(np.abs(fb) <= np.abs(fa), b, a)
        index = np.flatnonzero(~at_end & (b - a > 2.0 * eps2 * b))
        a, b, fa, fb = a[index], b[index], fa[index], fb[index]
    for _ in range(maxiter):
        c = b - fb * (b - a) / (fb - fa)                  # regula falsi, then kept tol inside the bracket
        tol = eps2 * abs(c)
        if floats:
            if a < b:
                if not c >= a + tol:                      # (also a NaN)
                    c = a + tol
                elif c > b - tol:
                    c = b - tol
            elif not c >= b + tol:
                c = b + tol
            elif c > a - tol:
                c = a - tol
            value = det(c)
            if value != value:
                raise SolverError("params", _NO_DIGITS)
        else:
            low = np.minimum(a, b) + tol
            c = np.where(c >= low, np.minimum(c, np.maximum(a, b) - tol), low)
            # (the determinant's value is held until the next one is made: the array at the top of the heap
            # keeps glibc from returning the determinant's temporaries to the system after each pass, which
            # then page-faulted back at 40 instead of 9 ms per pass of 100 000 points)
            value = det(c, index)
            if np.isnan(value).any():
                raise SolverError("params", _NO_DIGITS)
        c3 = c * c * c
        fc = value / (c3 * c3)
        same = (fc < 0) == (fb < 0)                       # the same end kept: its value scaled by m
        if floats:
            if same:
                m = 1.0 - fc / fb
                fa *= m if m > 0 else 0.5
            else:
                a, fa = b, fb
            b, fb = c, fc
            if fc == 0 or abs(b - a) <= 2.0 * tol:
                return b if abs(fb) <= abs(fa) else a
        else:
            m = 1.0 - fc / fb
            fa = np.where(same, fa * np.where(m > 0, m, 0.5), fb)
            a = np.where(same, a, b)
            b, fb = c, fc
            done = (fc == 0) | (np.abs(b - a) <= 2.0 * tol)
            if done.any():
                roots[index[done]] = np.where(np.abs(fb) <= np.abs(fa), b, a)[done]
                keep = ~done
                index, a, b, fa, fb = index[keep], a[keep], b[keep], fa[keep], fb[keep]
                if index.size == 0:
                    return roots
    # not converged (values near overflow): Brent's method on what is left of each bracket
    from .roots import brent_root

    try:
        if floats:
            return brent_root(det, min(a, b), max(a, b), xtol=1e-300, rtol=4.0 * _EPS, maxiter=200)
        for row, end_a, end_b in zip(index.tolist(), a.tolist(), b.tolist()):
            roots[row] = brent_root(lambda x: float(det(np.array([x]), np.array([row]))[0]), min(end_a, end_b),
                                    max(end_a, end_b), xtol=1e-300, rtol=4.0 * _EPS, maxiter=200)
    except (ValueError, RuntimeError):
        raise SolverError("params", _NO_DIGITS) from None
    return roots


def _upper_bound(n):
    """lam_n never exceeds the n-th clamped-clamped root (constraint theorem)."""
    return (np.asarray(n, float) + 0.5) * math.pi + 0.05


def check_stable(G: Groups) -> np.ndarray:
    """True where the static stiffness is positive definite (below buckling): :func:`_stable` on arrays."""
    return _stable(G.p, lambda loaded: (eigen_count(np.zeros(loaded.size), G.take(loaded)),
                                        determinant(np.zeros(loaded.size), G.take(loaded))), G.kh)


#: a compression P L^2/EI below which the count at lam = 0 loses every digit (its sub-element's elimination meets
#: a pivot of exactly 0 from about p = 1e-15 down: T0 = 1e-20 N on Table 1's rig was a ZeroDivisionError, found by
#: the API's fuzzing once only ParameterError was a 422). Below it the link is stable without a count when its
#: hub group kh is above P_NEGLIGIBLE_HUB: the buckling load of a free-topped column on a root spring is about kh
#: for a small kh (sqrt(p) tan sqrt(p) = kh), and the cables' tip spring only raises it
P_NEGLIGIBLE = 1e-12
P_NEGLIGIBLE_HUB = 1e3 * P_NEGLIGIBLE


def _stable(p, at_rest, kh):
    """The stability rule, one for the single configuration's floats (``p`` a number) and a sweep's arrays:
    below the clamped-pinned load, and if compressed, no frequency below ``lam = 0+`` (the count) and a
    determinant at 0 that is not exactly zero (at buckling). ``at_rest(loaded)`` gives the count and the
    determinant at ``lam = 0`` of the compressed configurations ``loaded`` (indices; ignored for a number),
    evaluated only for those."""
    if not isinstance(p, np.ndarray):       # (the single configuration: no array operations)
        if p >= P_CLAMPED_PINNED:
            return False
        if p <= 0 or (p <= P_NEGLIGIBLE and kh > P_NEGLIGIBLE_HUB):
            return True
        try:
            return bool(_stable_at_rest(*at_rest(None)))
        except (ZeroDivisionError, SolverError):    # the count at rest lost every digit (a tiny p, a free-like hub)
            raise SolverError("T0", f"the cables' compression P L^2/EI = {p:.3g} on a hub group kh = {kh:.3g} is "
                                    "too small for the buckling check to resolve; give T0 = 0 or a stiffer hub "
                                    "(k_hub)") from None
    stable = p < P_CLAMPED_PINNED
    index = np.flatnonzero((p > 0) & ~((p <= P_NEGLIGIBLE) & (kh > P_NEGLIGIBLE_HUB)) & stable)
    if index.size:
        stable[index] = _stable_at_rest(*at_rest(index))
    return stable


def _stable_at_rest(count, det):
    """A compressed link is stable when nothing counts below ``lam = 0+`` and the determinant at 0 is not zero."""
    return (count == 0) & (det != 0)


# a step incommensurate with pi: asymptotic roots such as (n - 1/2) pi must not fall on the grid
_GRID_STEP = 0.7707
_GRID_FIRST = _GRID_STEP * 0.5 ** np.arange(3, 0, -1)


#: the grids tried before the count alone brackets the roots: close roots (a heavy payload's pair,
#: steel with cables near k = 1000 N/m) share a cell of the coarse grid and need the 4x finer one
_GRID_REFINEMENTS = (1, 4)


def _grid(modes: int, refine: int = 1) -> np.ndarray:
    top = float(_upper_bound(modes))
    step = _GRID_STEP / refine
    return np.concatenate([_GRID_FIRST / refine, np.arange(1, int(np.ceil(top / step)) + 1) * step])


def _grid_brackets(G: Groups, modes: int, grid: np.ndarray, verify: bool, det=None, count=None):
    """The first ``modes`` sign changes of the determinant on ``grid``; ``found`` where they are
    proven to isolate every root (the count at the top of the last one is ``modes``).
    Returns ``found, lo, hi, f_lo, f_hi`` (the determinant at the ends, for the refinement).
    ``det(lam, G)`` and ``count(lam, G)`` default to :func:`determinant` and :func:`eigen_count`
    (the segmented link, :mod:`solver.segmented`, passes its own)."""
    det = determinant if det is None else det
    eigen_count_ = eigen_count if count is None else count
    n_cfg = G.size
    values = det(grid[None, :], G.take((slice(None), None)))   # (n_cfg, n_grid)
    change = np.signbit(values[:, :-1]) != np.signbit(values[:, 1:])
    change &= (values[:, :-1] != 0) & (values[:, 1:] != 0)
    csum = np.cumsum(change, axis=1)
    found = csum[:, -1] >= modes
    rows, cols = np.nonzero(change & (csum <= modes))
    lo = np.zeros((n_cfg, modes))
    hi = np.zeros((n_cfg, modes))
    which = csum[rows, cols] - 1
    lo[rows, which] = grid[cols]
    hi[rows, which] = grid[cols + 1]
    f_lo = np.zeros((n_cfg, modes))
    f_hi = np.zeros((n_cfg, modes))
    f_lo[rows, which] = values[rows, cols]
    f_hi[rows, which] = values[rows, cols + 1]
    if verify:
        idx = np.flatnonzero(found)
        if idx.size:
            found[idx] = eigen_count_(hi[idx, -1], G.take(idx)) == modes
    return found, lo, hi, f_lo, f_hi


def _raise_if_buckled(G: Groups):
    stable = check_stable(G)
    if not stable.all():
        i = int(np.flatnonzero(~stable)[0])
        raise BucklingError("T0", f"the cables' compression P L^2/EI = {G.p[i]:.6g} buckles the link")


def eigenvalues(G: Groups, modes: int, *, verify: bool = True) -> np.ndarray:
    """The first ``modes`` roots ``lam = beta L`` of every configuration in ``G``.

    Returns an array ``(G.size, modes)``. Brackets are the first ``modes``
    sign changes of :func:`determinant` on a grid in (0, lam_max); the
    Wittrick-Williams count at the top of the last bracket must be exactly
    ``modes``: the brackets are disjoint and each holds at least one root, so
    each then holds exactly one and no root lies outside them (none missed or
    doubled). Configurations that fail are bracketed by bisection on the count
    itself. Raises :class:`BucklingError` for a configuration past buckling.
    """
    _check_modes(modes)
    _raise_if_buckled(G)
    return _isolated_roots(G, modes, verify)


def _isolated_roots(G, modes: int, verify: bool, *, det=None, count=None, scale=None,
                    subject: str = "the frequency equation",
                    hint: str = " (a root below lam = 1e-4 or an extreme ratio of parameters)") -> np.ndarray:
    """The first ``modes`` roots of every configuration of ``G``, the guarantee of :func:`eigenvalues`:
    grid brackets proven by the count at the top of the last one, else bracketing by the count alone,
    then :func:`refine_roots`. ``det(lam, G)`` and ``count(lam, G)`` default to :func:`determinant` and
    :func:`eigen_count`; ``scale`` (per configuration) stretches the grid and the count's upper bound
    (the segmented link, :mod:`solver.segmented`, passes its own three); ``subject`` and ``hint`` word
    the error of a determinant that lost its digits."""
    det_at = determinant if det is None else det
    n_cfg = G.size
    lo, hi = np.zeros((n_cfg, modes)), np.zeros((n_cfg, modes))
    f_lo, f_hi = np.zeros((n_cfg, modes)), np.zeros((n_cfg, modes))
    todo = np.arange(n_cfg)
    for refine in _GRID_REFINEMENTS:
        grid = _grid(modes, refine) if scale is None else _grid(modes, refine) * float(np.max(scale))
        found, *ends = _grid_brackets(G.take(todo), modes, grid, verify, det=det, count=count)
        done = todo[found]
        lo[done], hi[done], f_lo[done], f_hi[done] = (e[found] for e in ends)
        todo = todo[~found]
        if todo.size == 0:
            break
    pair = G.take(np.repeat(np.arange(n_cfg), modes))
    x1, x2 = lo.ravel(), hi.ravel()

    def f(x, index):
        return det_at(x, pair.take(index) if index.size != x1.size else pair)

    f1, f2 = f_lo.ravel(), f_hi.ravel()        # the grid's values: its sign changes are the brackets
    if todo.size:
        lo[todo], hi[todo] = _bracket_by_count(G.take(todo), modes, count=count,
                                               scale=None if scale is None else scale[todo])
        rows = (todo[:, None] * modes + np.arange(modes)).ravel()
        f1[rows], f2[rows] = f(x1[rows], rows), f(x2[rows], rows)
        lost = rows[np.signbit(f1[rows]) == np.signbit(f2[rows])]
        if lost.size:                          # the determinant lost its digits (extreme values)
            raise SolverError("params", f"{subject} cannot be solved to full precision for "
                                        f"configuration {int(lost[0]) // modes}{hint}")
    return refine_roots(f, x1, f1, x2, f2).reshape(n_cfg, modes)


def eigenvalues_scalar(p: float, Kt: float, kh: float, Mp: float, Gamma: float, eps: float, modes: int, *,
                       verify: bool = True) -> list:
    """The first ``modes`` roots of one configuration given by its groups (floats), as a list.

    The same guarantee as :func:`eigenvalues`: sign changes of the determinant on the grid, the
    Wittrick-Williams count at the top of the last bracket equal to ``modes`` (else bracketing by
    the count alone), each root refined inside its bracket until the bracket is ``4 eps lam`` wide.
    """
    _check_modes(modes)
    c1, c2 = _hub_weights(kh)
    det = determinant_function(p, Kt, c1, c2, Mp, Gamma, eps, math)
    if not _stable(p, lambda _: (_count_point(0.0, p, Kt, kh, Mp, Gamma, eps), det(0.0)), kh):
        raise BucklingError("T0", f"the cables' compression P L^2/EI = {p:.6g} buckles the link")
    for refine in _GRID_REFINEMENTS:
        brackets = _sign_changes(det, _grid_list(modes, refine), modes)
        if len(brackets) == modes and (not verify or _count_point(brackets[-1][2], p, Kt, kh, Mp, Gamma, eps) == modes):
            break
    else:
        G = Groups(*(np.array([v], dtype=float) for v in (p, Kt, kh, Mp, Gamma, eps, 1.0)))
        lo, hi = _bracket_by_count(G, modes)
        brackets = [(a, det(a), b, det(b)) for a, b in zip(lo[0].tolist(), hi[0].tolist())]
    return [refine_roots(det, lo, f_lo, hi, f_hi, math) for lo, f_lo, hi, f_hi in brackets]


def _sign_changes(det, grid: list, modes: int) -> list:
    """The first ``modes`` sign changes of ``det`` on ``grid``: ``(lo, det(lo), hi, det(hi))``."""
    brackets = []
    x_prev, f_prev = grid[0], det(grid[0])
    for x in grid[1:]:
        fx = det(x)
        if fx != 0 and f_prev != 0 and (fx < 0) != (f_prev < 0):
            brackets.append((x_prev, f_prev, x, fx))
            if len(brackets) == modes:
                break
        x_prev, f_prev = x, fx
    return brackets


_GRID_LISTS: dict = {}


def _grid_list(modes: int, refine: int = 1) -> list:
    grid = _GRID_LISTS.get((modes, refine))
    if grid is None:
        grid = _GRID_LISTS[modes, refine] = _grid(modes, refine).tolist()
    return grid


def _check_modes(modes):
    if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or not 1 <= modes <= EIGEN_MODES_MAX:
        raise ParameterError("modes", f"must be a whole number from 1 to {EIGEN_MODES_MAX}, got {modes!r}")


def _bracket_by_count(G: Groups, modes: int, count=None, scale=None):
    """Brackets isolating each root by bisection on the Wittrick-Williams count.

    ``count(lam, G)`` defaults to :func:`eigen_count`; ``scale`` (per configuration) multiplies
    the upper bound :func:`_upper_bound` (the segmented link's stiffest, lightest segment)."""
    count_at = eigen_count if count is None else count
    n_cfg = G.size
    n = np.tile(np.arange(1, modes + 1), n_cfg)
    cfg = np.repeat(np.arange(n_cfg), modes)
    Gp = G.take(cfg)
    hi = _upper_bound(n) if scale is None else _upper_bound(n) * np.repeat(np.asarray(scale, float), modes)
    c_hi = count_at(hi, Gp)
    # the determinant vanishes at lam = 0 itself: start just above it, where the count is 0
    lo = np.full(n.size, 1e-3)
    c_lo = count_at(lo, Gp)
    while np.any(c_lo > 0):
        lo = np.where(c_lo > 0, lo * 1e-3, lo)
        c_lo = count_at(lo, Gp)
    if np.any(c_hi < n):
        raise SolverError("params", "the frequencies of these values cannot be bracketed (extreme ratio of parameters)")
    for _ in range(200):
        todo = np.flatnonzero((c_lo != n - 1) | (c_hi != n))
        if todo.size == 0:
            break
        mid = 0.5 * (lo[todo] + hi[todo])
        c = count_at(mid, Gp.take(todo))
        upper = c >= n[todo]
        hi[todo[upper]], c_hi[todo[upper]] = mid[upper], c[upper]
        lo[todo[~upper]], c_lo[todo[~upper]] = mid[~upper], c[~upper]
    else:
        raise SolverError("params", "two frequencies of these values coincide to machine precision")
    return lo.reshape(n_cfg, modes), hi.reshape(n_cfg, modes)
