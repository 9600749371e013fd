"""Pairs of effects: tried only when the best single effect does not explain the data.

Every pair of the effects without a station, and each located effect with each
of the best :data:`PAIR_POOL` = 4 singles (a located pair costs a batch of starts
on the vectorised solver, so not every pair of it), started from the singles'
solutions (:func:`pair_starts`). How a pair is chosen over a single is the
decision's (:func:`.verdict.choose`).

**Two stations** (issue 22): when the data point to a located effect (the best
single is one and the best of the pairs holds it) yet nothing explains them, it
is also paired with a second station of its own kind (two point masses:
``point_mass+point_mass_2``) and with every other located single (a point mass
and a hinge), each fitted by :func:`.located.fit_two_stations` (a grid of
station pairs, several minima refined, mirror solutions reported); such a fit
replaces the plain pair of the same two effects (two best starts only).
"""
from __future__ import annotations

from itertools import combinations

import numpy as np

from .candidate import fit_candidate
from .effects import SECOND_STATIONS, is_located
from .located import fit_two_stations
from .verdict import explained

__all__ = ["PAIR_POOL", "Combined", "pair_combinations", "pair_starts", "two_station_pairs", "fit_pairs"]

#: a located effect is paired with this many best single candidates (the others are paired with every other)
PAIR_POOL = 4


class Combined:
    """Several effects applied in turn, parameters concatenated (the interface of :class:`.effects.Effect`)."""

    station = None

    def __init__(self, effects):
        self.effects = tuple(effects)
        self.name = "+".join(e.name for e in self.effects)
        self.params = tuple(p for e in self.effects for p in e.params)
        self.sizes = [len(e.params) for e in self.effects]

    def split(self, x):
        out, i = [], 0
        for s in self.sizes:
            out.append(x[i:i + s])
            i += s
        return out

    def applies(self, recs):
        return all(e.applies(recs) for e in self.effects)

    def bounds(self, recs):
        b = [e.bounds(recs) for e in self.effects]
        return np.concatenate([x[0] for x in b]), np.concatenate([x[1] for x in b])

    def to_phys(self, x, recs):
        d = {}
        for e, xi in zip(self.effects, self.split(x)):
            d.update(e.to_phys(xi, recs))
        return d

    def apply(self, rig, phys, rec):
        for e in self.effects:
            rig = e.apply(rig, phys, rec)
        return rig

    @property
    def log_params(self):
        return tuple(p for e in self.effects for p in e.log_params)


def pair_combinations(ok: list, n: int) -> list[tuple]:
    """The pairs of single fits to try, from the singles ``ok`` ranked by BIC: every pair of the effects without a
    station, each located effect with the best :data:`PAIR_POOL` others; only pairs with fewer parameters than
    the ``n`` components."""
    plain = [f for f in ok if not is_located(f.effect)]
    combos = list(combinations(plain, 2))
    for f in ok:
        if is_located(f.effect):
            combos += [(f, g) for g in ok[:PAIR_POOL] if g is not f and (g, f) not in combos]
    return [(a, b) for a, b in combos if a.p + b.p < n]


def pair_starts(recs, a, b) -> list[np.ndarray]:
    """Starts of a pair: each single's solution (and its other minima) against the other's grid and solution."""
    def options(f):
        xs = [f.x] + [g.x for g in f.minima[1:]]
        if not getattr(f.effect, "station", None):
            xs += list(f.effect.grid(recs))[::2]
        return xs
    return [np.concatenate([xa, xb]) for xa in options(a) for xb in options(b)]


def two_station_pairs(ok: list, n: int, pair_fits=()) -> list:
    """The two-station candidates (module docstring) of the singles ``ok`` ranked by BIC and the plain pairs'
    ``pair_fits``: none unless the best single is located, does not explain the data, and the best pair without
    a bound note (when any is better) holds it; then it with a second station of its kind and with every other
    located single, when there are more than four components (four parameters)."""
    if not ok or not getattr(ok[0].effect, "station", None) or explained(ok[0]) or n <= 4:
        return []
    best = ok[0]
    better = [f for f in pair_fits if f.ok and not f.note and f.bic < best.bic]
    if better and best.name not in min(better, key=lambda f: f.bic).name.split("+"):
        return []           # the data point elsewhere (a tapered link: a pair of plain effects fits best)
    if any(explained(f) for f in better):
        return []
    partners = [SECOND_STATIONS[best.name]] + [f.effect for f in ok[1:] if getattr(f.effect, "station", None)]
    return [Combined([best.effect, e]) for e in partners]


def fit_pairs(obs, ok: list, n: int, n_modes, progress=None) -> list:
    """The fits of every pair of :func:`pair_combinations` that applies, started from :func:`pair_starts`, then of
    the :func:`two_station_pairs` (each replacing the plain pair of the same two effects)."""
    combos = pair_combinations(ok, n)
    fits = []
    for j, (a, b) in enumerate(combos):
        c = Combined([a.effect, b.effect])
        if not c.applies(obs):
            continue
        if progress:
            progress(f"fitting {c.name}", 0.8 + 0.15 * j / max(len(combos), 1))
        fits.append(fit_candidate(obs, c, n_modes, starts=pair_starts(obs, a, b)))
    two = two_station_pairs(ok, n, fits)
    taken = {frozenset(e.name for e in c.effects) for c in two}
    fits = [f for f in fits if frozenset(f.name.split("+")) not in taken]
    for c in two:
        if progress:
            progress(f"fitting {c.name}", 0.95)
        fits.append(fit_two_stations(obs, c, n_modes, ok[0]))
    return fits
