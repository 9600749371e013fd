"""The pieces of a segmented link: a layout cut at its stations and segment boundaries, in the
non-dimensional groups the exact solver works in (:mod:`solver.segmented`, whose docstring derives them).

Split from :mod:`solver.segmented` (issue 22, item 4), which re-exports every name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .frequency_equation import P_CLAMPED_PINNED, Groups, scalar_groups
from .link_layout import LinkLayout, check_layout_matches, layout_of
from .parameters import ParameterError, inertia_group, mass_group, stiffness_group

__all__ = ["pieces_of", "LayoutGroups", "layout_groups", "supported_bound"]

#: pieces shorter than this (in xi = s/L) are rigid and massless in the count only (module docstring)
_H_MIN = 1e-4


def pieces_of(layout: LinkLayout, EI_ref: float, rho_ref: float) -> tuple:
    """``(h, f, r, M, G, c, S)``: piece lengths [L], EI and rho factors, and per junction the station's
    mass ``m/(rho L)``, inertia ``J/(rho L^3)``, hinge compliance ``EI/(k L)`` (0: intact) and spring to
    ground ``k_g L^3/EI``."""
    if layout.has_profiles:
        raise ParameterError("layout", "the exact solver needs uniform segments (a profile is for the FE model only)")
    L = layout.L
    station_s = [min(max(st.s, 0.0), L) for st in layout.stations]
    junctions = [(b, 0.0, 0.0, math.inf, 0.0) for b in layout.boundaries
                 if not any(abs(b - s) <= 1e-12 * L for s in station_s)]
    junctions += [(s, st.mass, st.inertia, st.hinge, st.spring) for s, st in zip(station_s, layout.stations)]
    junctions.sort(key=lambda j: j[0])            # stable: stations at one s keep their order
    xs = [0.0] + [j[0] for j in junctions] + [L]
    h, f, r = [], [], []
    for a, b in zip(xs[:-1], xs[1:]):
        length = max(b - a, 0.0)
        seg = layout.segment_at(0.5 * (a + b) if length > 0 else a)
        h.append(length / L)
        f.append(seg.EI / EI_ref)
        r.append(seg.rho / rho_ref)
    M = [mass_group(m, rho_ref, L) for _, m, _, _, _ in junctions]          # Eq. 39, with the reference rho
    G = [inertia_group(J, rho_ref, L) for _, _, J, _, _ in junctions]
    c = [0.0 if math.isinf(k) else EI_ref / (k * L) for _, _, _, k, _ in junctions]
    S = [stiffness_group(k_g, L, EI_ref) for *_, k_g in junctions]
    return tuple(h), tuple(f), tuple(r), tuple(M), tuple(G), tuple(c), tuple(S)


@dataclass(frozen=True)
class LayoutGroups:
    """Non-dimensional data of configurations that share one piece structure.

    ``base`` holds the boundary groups of :class:`Groups` (shape ``(...)``);
    ``h, f, r`` are ``(..., pieces)`` and ``M, G, c, S`` ``(..., pieces - 1)``.
    """

    base: Groups
    h: np.ndarray
    f: np.ndarray
    r: np.ndarray
    M: np.ndarray
    G: np.ndarray
    c: np.ndarray
    S: np.ndarray

    @property
    def size(self) -> int:
        return self.base.size

    @property
    def n_pieces(self) -> int:
        return int(self.h.shape[-1])

    def take(self, index) -> "LayoutGroups":
        return LayoutGroups(self.base.take(index), *(np.asarray(getattr(self, n))[index]
                                                     for n in ("h", "f", "r", "M", "G", "c", "S")))

    @property
    def scale(self) -> np.ndarray:
        """Upper-bound factor on lam_n: ``(max f / min r)^(1/4)`` over the pieces (Rayleigh)."""
        long = self.h > 0
        f = np.where(long, self.f, 0.0).max(axis=-1)
        r = np.where(long, self.r, np.inf).min(axis=-1)
        return np.maximum((f / r) ** 0.25, 1.0)


def layout_groups(rigs, layouts=None) -> list:
    """``[(indices, LayoutGroups)]``: the rigs (with their layouts, default ``layout_of(rig)``)
    grouped by piece structure (count of pieces, hinges, short pieces, clamped hub)."""
    rows = {}
    for i, rig in enumerate(rigs):
        layout = layout_of(rig) if layouts is None or layouts[i] is None else layouts[i]
        if layouts is not None and layouts[i] is not None:
            check_layout_matches(rig, layout)
        h, f, r, M, G, c, S = pieces_of(layout, rig.EI, rig.rho)
        key = (len(h), tuple(x < _H_MIN for x in h), tuple(x > 0 for x in c), math.isinf(rig.k_hub))
        rows.setdefault(key, []).append((i, scalar_groups(rig), h, f, r, M, G, c, S))
    out = []
    for items in rows.values():
        idx = np.array([it[0] for it in items])
        base = Groups(*(np.array(col, dtype=float) for col in zip(*(it[1] for it in items))))
        arrays = [np.array([it[k] for it in items], dtype=float).reshape(len(items), -1) for k in range(2, 9)]
        out.append((idx, LayoutGroups(base, *arrays)))
    return out


def supported_bound(h, S):
    """An upper bound on the buckling load ``p = P L^2/EI`` per unit EI factor of a segmented link (per
    configuration, rows of ``h`` (..., pieces) and ``S`` (..., pieces - 1)): the clamped-pinned load without
    springs to ground (:data:`solver.frequency_equation.P_CLAMPED_PINNED`; a hinge, a hub spring or a tip spring
    only lower it), and with them the clamped-clamped load ``4 pi^2/l^2`` of the longest span ``l`` [L] between
    the hub, the springs and the tip (the springs made rigid and every support clamped only add constraints)."""
    h, S = np.atleast_2d(np.asarray(h, float)), np.atleast_2d(np.asarray(S, float))
    out = np.full(h.shape[0], P_CLAMPED_PINNED)
    for i in np.flatnonzero((S > 0).any(axis=1)):
        at = np.cumsum(h[i])[:-1][S[i] > 0]
        span = float(np.max(np.diff(np.concatenate([[0.0], at, [1.0]]))))
        out[i] = 4.0 * math.pi**2 / span**2
    return out
