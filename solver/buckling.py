"""Buckling of the link under the cables' compression (``cable_pretension``).

At w = 0 the frequency equation of :mod:`solver.frequency_equation` is the
static stability problem ``EI v'''' + P v'' = 0`` with the hub spring at the
root and the cables' tip spring; the buckling load is its first root in P,
located by the Wittrick-Williams count at w = 0 (the number of negative
pivots of the static stiffness) and refined on the static determinant.
Masses do not enter, so results are cached on the stiffness data only.

Classical checks: ``pi^2 EI/(4 L^2)`` with no tip spring, ``20.19 EI/L^2``
(clamped-pinned) with a stiff one.

A hinge in the link (``k_s``) or segments of their own EI change the static
stiffness: :func:`buckling_pretension_layout` does the same search on the
segmented link of :mod:`solver.segmented` (point masses do not enter).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .frequency_equation import P_CLAMPED_PINNED, Groups, SolverError, _hub_weights, determinant_scalar, eigen_count
from .parameters import Rig, axial_group, hub_group, stiffness_group, tip_spring_and_axial_load
from .roots import brent_root

__all__ = ["critical_load", "buckling_pretension", "buckling_pretension_layout"]

# the clamped-pinned p_cr bounds every case: the tip rotation is never restrained statically
_P_UPPER = P_CLAMPED_PINNED * 1.003


def _static(p, Kt, kh):
    return Groups(p=np.array([p]), Kt=np.array([Kt]), kh=np.array([kh]), Mp=np.zeros(1),
                  Gamma=np.zeros(1), eps=np.zeros(1), omega_scale=np.ones(1))


def _static_determinant(p, Kt, kh):
    c1, c2 = _hub_weights(kh)
    return determinant_scalar(0.0, p, Kt, c1, c2, 0.0, 0.0, 0.0)


def _unstable(pkh):
    return eigen_count(0.0, _static(*pkh))[0] > 0


def _first_root(data_at, upper, grid=24):
    """Smallest t in (0, upper] where the static stiffness of ``data_at(t) = (p, Kt, kh)`` loses
    definiteness: the first sign change of the static determinant on a grid, accepted when the
    count is 0 at its lower end and positive at its upper end, refined by Brent's method (solver/roots.py)."""
    ts = upper * np.arange(1, grid + 1) / grid
    prev_t, prev_f = 0.0, None
    for t in ts:
        f = _static_determinant(*data_at(t))
        if prev_f is not None and f != 0 and (f < 0) != (prev_f < 0):
            if not _unstable(data_at(prev_t)) and _unstable(data_at(t)):
                try:
                    return brent_root(lambda x: _static_determinant(*data_at(x)), prev_t, t, xtol=1e-300, rtol=8.9e-16)
                except ValueError:
                    return _bisect_count(data_at, prev_t, t)
            break
        prev_t, prev_f = t, f
    if not _unstable(data_at(upper)) and _static_determinant(*data_at(upper)) != 0:
        raise SolverError("params", "no buckling load below the clamped-pinned bound: inconsistent stiffness data")
    return _bisect_count(data_at, 0.0, upper)


def _bisect_count(data_at, lo, hi, steps=60):
    """The loss of definiteness located by the count alone (robust, linear convergence)."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if _unstable(data_at(mid)):
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4e-16 * hi:
            break
    return 0.5 * (lo + hi)


@lru_cache(maxsize=4096)
def _critical_p(Kt, kh):
    return _first_root(lambda p: (p, Kt, kh), _P_UPPER)


def critical_load(rig: Rig, tip_spring: float = 0.0) -> float:
    """Buckling load P_cr [N] of the link with a fixed transverse tip spring [N/m]."""
    p = _critical_p(stiffness_group(tip_spring, rig.L, rig.EI), hub_group(rig.k_hub, rig.L, rig.EI))
    return p / axial_group(1.0, rig.L, rig.EI)


def _compression_per_pretension(k, D, L) -> float:
    """The compression P [N] of both cables taut per newton of pretension (P is linear in T0: the cable law)."""
    return float(tip_spring_and_axial_load(1.0, k, D, L, 1.0)[1])


@lru_cache(maxsize=4096)
def _critical_pretension(EI, L, k, D, k_hub):
    kh = hub_group(k_hub, L, EI)

    def data_at(T0):
        K_tip, P = tip_spring_and_axial_load(1.0, k, D, L, T0)
        return axial_group(float(P), L, EI), stiffness_group(float(K_tip), L, EI), kh

    T_upper = _P_UPPER / axial_group(1.0, L, EI) / _compression_per_pretension(k, D, L)
    T0 = _first_root(data_at, T_upper)
    return T0, float(tip_spring_and_axial_load(1.0, k, D, L, T0)[1])


def buckling_pretension(rig: Rig) -> tuple[float, float]:
    """``(T0_cr, P_cr)`` [N]: the pretension of both cables that buckles the link
    and the compression it then puts on the link (tip spring consistent with T0)."""
    return _critical_pretension(rig.EI, rig.L, rig.k, rig.D, rig.k_hub)


# --------------------------------------------------------------------------
# a segmented link (issue 11): a hinge or segments of their own EI change the static stiffness


@lru_cache(maxsize=1024)
def _critical_pretension_layout(rig: Rig, layout):
    from .segmented import _count_one, _scalar_layout_determinant, layout_count, layout_groups, LayoutGroups
    from .segmented_layout import supported_bound

    [(_, LG)] = layout_groups([rig], None if layout is None else [layout])
    pieces = tuple(tuple(float(x) for x in np.ravel(getattr(LG, n))) for n in ("h", "f", "r", "M", "G", "c", "S"))
    EI, L, kh = rig.EI, rig.L, float(LG.base.kh[0])

    def compression(T0):              # P [N] of both cables taut (the cable law)
        return float(tip_spring_and_axial_load(1.0, rig.k, rig.D, L, T0)[1])

    def groups(T0):                   # (p, Kt, kh, Mp, Gamma, eps): the masses do not enter at w = 0
        K_tip, P = tip_spring_and_axial_load(1.0, rig.k, rig.D, L, T0)
        return (axial_group(float(P), L, EI), stiffness_group(float(K_tip), L, EI), kh, 0.0, 0.0, 0.0)

    def static_det(T0):
        return _scalar_layout_determinant(groups(T0), pieces)(0.0)

    def unstable(T0):
        return _count_one(0.0, groups(T0), pieces) > 0

    # p_cr of the clamped-pinned link with the stiffest segment everywhere bounds every layout without springs to
    # ground; with them the clamped-clamped load of the longest span between them (segmented_layout.supported_bound)
    p_upper = _P_UPPER if not any(pieces[6]) else 1.003 * float(supported_bound(pieces[0], pieces[6])[0])
    T_upper = p_upper * max(pieces[1]) / axial_group(1.0, L, EI) / _compression_per_pretension(rig.k, rig.D, L)
    ts = T_upper * np.arange(1, 49) / 48
    K_tip, P = tip_spring_and_axial_load(1.0, rig.k, rig.D, L, ts)
    n = ts.size
    grid = LayoutGroups(Groups(p=axial_group(P, L, EI), Kt=stiffness_group(K_tip, L, EI), kh=np.full(n, kh), Mp=np.zeros(n),
                               Gamma=np.zeros(n), eps=np.zeros(n), omega_scale=np.ones(n)),
                        *(np.broadcast_to(np.asarray(getattr(LG, name)), (n, LG.n_pieces - (name in "MGcS")))
                          for name in ("h", "f", "r", "M", "G", "c", "S")))
    bad = np.flatnonzero(layout_count(np.zeros(n), grid) > 0)      # one count per grid point, vectorised
    if bad.size == 0:
        raise SolverError("params", "no buckling load below the clamped-pinned bound: inconsistent stiffness data")
    hi = float(ts[bad[0]])
    lo = float(ts[bad[0] - 1]) if bad[0] > 0 else 0.0
    f_lo, f_hi = (static_det(lo) if lo > 0 else 0.0), static_det(hi)
    if f_lo != 0 and f_hi != 0 and (f_lo < 0) != (f_hi < 0):
        try:
            T0 = brent_root(static_det, lo, hi, xtol=1e-300, rtol=8.9e-16)
            return T0, compression(T0)
        except ValueError:
            pass
    for _ in range(60):                # the loss of definiteness by the count alone (robust, linear)
        mid = 0.5 * (lo + hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4e-16 * hi:
            break
    T0 = 0.5 * (lo + hi)
    return T0, compression(T0)


def buckling_pretension_layout(rig: Rig, layout=None) -> tuple[float, float]:
    """:func:`buckling_pretension` of a segmented link: the rig's hinge (``k_s``) or an explicit
    ``layout`` (:class:`solver.link_layout.LinkLayout`). The first pretension at which the static
    stiffness (the Wittrick-Williams count at w = 0 of :func:`solver.segmented.layout_count`, on a
    grid of 48 pretensions up to the clamped-pinned bound of the stiffest segment) loses
    definiteness, refined on the static determinant of the segmented link (Brent's method). Point masses
    and rho do not enter; cached on the stiffness data and the layout."""
    stiff = rig.replace(mp=0.0, Jp=0.0, m_s=0.0, J_s=0.0, Jm=0.0, e=0.0, T0=0.0, cables=True)
    return _critical_pretension_layout(stiff, layout)


def rig_buckling_pretension(rig: Rig) -> tuple[float, float]:
    """``(T0_cr, P_cr)`` [N] of ``rig`` by the search its link needs: :func:`buckling_pretension` for a uniform
    link whose only located effect is the flat point mass (masses do not move the static load), else
    :func:`buckling_pretension_layout` (a hinge, a band, a spring to ground change the static stiffness). The one
    place this choice is made: the frequency answer and the API's batch take it from here."""
    plain = math.isinf(rig.k_s) and not rig.stations
    return buckling_pretension(rig) if plain else buckling_pretension_layout(rig)
