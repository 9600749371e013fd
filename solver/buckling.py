"""Buckling of the link under the cables' compression (``cable_pretension``).

At w = 0 the frequency equation of :mod:`solver.frequency_equation` is the
static stability problem ``EI v'''' + P v'' = 0`` with the hub spring at the
root and the cables' tip spring; the buckling load is its first root in P,
located by the Wittrick-Williams count at w = 0 (the number of negative
pivots of the static stiffness) and refined on the static determinant.
Masses do not enter, so results are cached on the stiffness data only.

Classical checks: ``pi^2 EI/(4 L^2)`` with no tip spring, ``20.19 EI/L^2``
(clamped-pinned) with a stiff one.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .frequency_equation import Groups, SolverError, determinant, eigen_count
from .parameters import Rig

__all__ = ["critical_load", "buckling_pretension"]

# clamped-pinned p_cr = 20.1907 bounds every case: the tip rotation is never restrained statically
_P_UPPER = 20.25


def _static(p, Kt, kh):
    return Groups(p=np.array([p]), Kt=np.array([Kt]), kh=np.array([kh]), Mp=np.zeros(1),
                  Gamma=np.zeros(1), eps=np.zeros(1), omega_scale=np.ones(1))


def _first_root(groups_at, upper):
    """Smallest t in (0, upper] where the static stiffness of ``groups_at(t)`` loses definiteness."""
    lo, hi = 0.0, upper
    if eigen_count(0.0, groups_at(hi))[0] == 0 and determinant(0.0, groups_at(hi))[0] != 0:
        raise SolverError("params", "no buckling load below the clamped-pinned bound: inconsistent stiffness data")
    for _ in range(20):                        # isolate to 1e-6 of the range, then refine
        mid = 0.5 * (lo + hi)
        if eigen_count(0.0, groups_at(mid))[0] == 0:
            lo = mid
        else:
            hi = mid
    try:
        return brentq(lambda t: determinant(0.0, groups_at(t))[0], lo, hi, xtol=1e-300, rtol=8.9e-16)
    except ValueError:          # the determinant lost its sign (extreme values): the count alone decides
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if eigen_count(0.0, groups_at(mid))[0] == 0:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


@lru_cache(maxsize=4096)
def _critical_p(Kt, kh):
    return _first_root(lambda p: _static(p, Kt, kh), _P_UPPER)


def critical_load(rig: Rig, tip_spring: float = 0.0) -> float:
    """Buckling load P_cr [N] of the link with a fixed transverse tip spring [N/m]."""
    p = _critical_p(tip_spring * rig.L**3 / rig.EI, rig.k_hub * rig.L / rig.EI)
    return p * rig.EI / rig.L**2


@lru_cache(maxsize=4096)
def _critical_pretension(EI, L, k, D, k_hub):
    l2 = D * D + L * L
    l = math.sqrt(l2)
    kh = k_hub * L / EI

    def groups_at(T0):
        Kt = 2.0 * (k * D * D / l2 + T0 * L * L / (l2 * l)) * L**3 / EI
        return _static(2.0 * T0 * L / l * L * L / EI, Kt, kh)

    T_upper = _P_UPPER * EI / L**2 * l / (2.0 * L)
    T0 = _first_root(groups_at, T_upper)
    return T0, 2.0 * T0 * L / l


def buckling_pretension(rig: Rig) -> tuple[float, float]:
    """``(T0_cr, P_cr)`` [N]: the pretension of both cables that buckles the link
    and the compression it then puts on the link (tip spring consistent with T0)."""
    return _critical_pretension(rig.EI, rig.L, rig.k, rig.D, rig.k_hub)
