r"""Located effects: the station scanned along the link, the chi2 profile, every minimum within the noise kept.

**Located effects** (``point_mass``: ``m_s`` at ``s_m``; ``hinge``: ``k_s`` at
``s_k``) are scanned: :data:`STATION_GRID` stations along the link, at each
the amplitude from a log grid (:data:`AMPLITUDE_GRID` points) refined by
Gauss-Newton, all stations in one call of the vectorised solver. The profile
``chi2(s)`` (amplitude fitted at each station) is reported (``profile``);
each of its local minima (at most four) is refined by a batched
Levenberg-Marquardt (:func:`.batch.refine_batch`) inside its own
neighbourhood of the scan, and every refined minimum whose chi2 is within
``s^2 chi2_1(1 - ALPHA)`` of the best is kept (``minima``). Frequencies alone
often cannot tell a station from its mirror across a mode's node: when
several minima are kept the answer says so (:data:`MIRROR_NOTE`,
``station_ambiguous``) and names none of them silently; ``measure_next``
then lists the measurements that separate them.
"""
from __future__ import annotations

import math

import numpy as np

from .batch import batch_residuals, refine_batch
from .fit import Fit
from .observations import n_components
from .verdict import ALPHA, chi2_dist

__all__ = ["STATION_GRID", "AMPLITUDE_GRID", "MIRROR_NOTE", "fit_located", "fit_located_pair", "fit_two_stations",
           "station_noise",
           "profile_is_flat", "flat_profiles"]

#: stations of the scan, as fractions of the link (then refined by least squares)
STATION_GRID = 31
#: amplitudes of the scan per station (log-spaced over the effect's range, then refined per station)
AMPLITUDE_GRID = 9
#: at most this many local minima of the profile are refined
_MAX_MINIMA = 4

MIRROR_NOTE = ("frequencies alone do not tell these stations apart (a station and its mirror across a mode's node "
               "change the frequencies alike); a mode shape, or a configuration from measure_next, separates them")


def _profile(recs, effect, n_modes):
    """chi2 minimised over the amplitude at each station of the scan: (stations, amplitudes x[0], chi2)."""
    lo, hi = effect.bounds(recs)
    L = hi[1]
    stations = np.linspace(0.0, L, STATION_GRID)
    if effect.absent_at_root:
        stations = stations[1:]          # the kind does nothing at the hub (a mass there moves nothing)
    amps = np.linspace(lo[0], hi[0], AMPLITUDE_GRID)
    X = np.array([[a, s] for s in stations for a in amps])
    R, _ = batch_residuals(recs, effect, X, n_modes)
    chi2 = np.sum(R**2, axis=1).reshape(stations.size, amps.size)
    chi2[~np.isfinite(chi2)] = np.inf
    x = amps[np.argmin(chi2, axis=1)]
    best = np.min(chi2, axis=1)
    # Gauss-Newton in the amplitude at every station at once (forward differences, matches held; a step of at
    # most 2 in the log amplitude, kept only where it lowers chi2)
    h = 1e-4
    for _ in range(2):
        X0 = np.column_stack([x, stations])
        R0, m0 = batch_residuals(recs, effect, X0, n_modes)
        R1, _ = batch_residuals(recs, effect, X0 + np.array([h, 0.0]), n_modes, matches=m0)
        J = (R1 - R0) / h
        ok = np.all(np.isfinite(R0), axis=1) & np.all(np.isfinite(J), axis=1)
        step = np.where(ok, -np.sum(np.where(ok[:, None], J * R0, 0.0), axis=1) /
                        np.maximum(np.sum(np.where(ok[:, None], J * J, 0.0), axis=1), 1e-300), 0.0)
        x_new = np.clip(x + np.clip(step, -2.0, 2.0), lo[0], hi[0])
        Rn, _ = batch_residuals(recs, effect, np.column_stack([x_new, stations]), n_modes)
        cn = np.sum(Rn**2, axis=1)
        cn[~np.isfinite(cn)] = np.inf
        better = cn < best
        x = np.where(better, x_new, x)
        best = np.where(better, cn, best)
    return stations, x, best


def _local_minima(values) -> list[int]:
    """Indices of the finite local minima of a profile (a plateau counted once, at its first point)."""
    v = np.asarray(values, float)
    idx = []
    for i in range(v.size):
        left = v[i - 1] if i > 0 else math.inf
        right = v[i + 1] if i + 1 < v.size else math.inf
        if np.isfinite(v[i]) and v[i] <= left and v[i] <= right and not (v[i] == left and i > 0):
            idx.append(i)
    return idx


def station_noise(s2: float) -> float:
    """The chi2 difference two stations must show to be told apart: the chi2(1) quantile at 1 - ALPHA, scaled by
    the variance factor ``s2`` (:attr:`Fit.s2`) of the better."""
    return s2 * chi2_dist().ppf(1.0 - ALPHA, 1)


def _within_noise(best: Fit, other_chi2: float) -> bool:
    """Two solutions are not told apart by the data when their chi2 differ by less than :func:`station_noise`."""
    return other_chi2 - best.chi2 <= station_noise(best.s2)


def profile_is_flat(profile_chi2, s2: float) -> bool:
    """True when a chi2 profile over the stations nowhere rises above its lowest value by more than
    :func:`station_noise`: every station fits the data alike, so the data do not locate the effect and the
    profile has no minimum to mark (the scan's first point is a minimum only of a plateau)."""
    v = np.asarray([c for c in profile_chi2 if isinstance(c, (int, float)) and not isinstance(c, bool)], float)
    v = v[np.isfinite(v)]
    return bool(v.size and float(v.max() - v.min()) <= station_noise(s2))


def flat_profiles(answer: dict) -> dict[str, bool]:
    """:func:`profile_is_flat` of every located candidate of a calibrate JSON ``answer``, by its effect: the
    variance factor from the candidate's ``chi2`` and ``n_parameters`` and the answer's matched components
    (``model_hz`` not null), as :attr:`Fit.s2` has it. Keys or values of other shapes count as absent."""
    def listed(x):
        return x if isinstance(x, list) else []

    records = [r for r in listed(answer.get("records")) if isinstance(r, dict)]
    n = sum(1 for r in records for m in listed(r.get("model_hz")) if m is not None)
    out = {}
    for c in listed(answer.get("candidates")):
        prof = c.get("profile") if isinstance(c, dict) else None
        if not isinstance(prof, dict):
            continue
        chi2, p = c.get("chi2"), c.get("n_parameters")
        dof = n - (p if isinstance(p, int) and not isinstance(p, bool) else 0)
        ok = isinstance(chi2, (int, float)) and not isinstance(chi2, bool) and math.isfinite(chi2)
        s2 = max(1.0, chi2 / max(dof, 1)) if ok else 1.0
        out[str(c.get("effect"))] = profile_is_flat(listed(prof.get("chi2")), s2)
    return out


def fit_located(recs, effect, n_modes) -> Fit:
    """A located effect's fit: the best kept minimum, with the ``profile`` and every kept minimum (``minima``)."""
    n = n_components(recs)
    stations, amps, prof = _profile(recs, effect, n_modes)
    lo, hi = effect.bounds(recs)
    profile = {"stations_m": stations.tolist(), "chi2": [float(c) if math.isfinite(c) else None for c in prof]}
    idx = sorted(_local_minima(prof), key=lambda i: prof[i])[:_MAX_MINIMA]
    if not idx:
        return Fit.failed(effect, n, lo.size, "no valid start", lo, profile=profile)
    step = stations[1] - stations[0]
    # each minimum refined in its own neighbourhood of the scan (so two minima stay two)
    X0 = np.array([[amps[i], stations[i]] for i in idx])
    LO = np.array([[lo[0], max(lo[1], stations[i] - step)] for i in idx])
    HI = np.array([[hi[0], min(hi[1], stations[i] + step)] for i in idx])
    fits = [f for f in refine_batch(recs, effect, n_modes, X0, LO, HI) if f.ok]
    if not fits:
        return Fit.failed(effect, n, lo.size, "diverged", lo, profile=profile)
    fits.sort(key=lambda f: f.chi2)
    kept: list[Fit] = []
    for f in fits:
        if _within_noise(fits[0], f.chi2) and all(abs(f.x[1] - g.x[1]) > 0.5 * step for g in kept):
            kept.append(f)
    best = kept[0]
    best.profile = profile
    best.minima = kept
    return best


def fit_located_pair(recs, effect, n_modes, starts=None) -> Fit:
    """A pair holding a located effect (:class:`.pairs.Combined`): every start (default the pair's grid) at once
    on the vectorised solver, the best two refined by :func:`.batch.refine_batch` in the whole range."""
    n = n_components(recs)
    lo, hi = effect.bounds(recs)
    X0 = np.clip(np.array(list(starts if starts is not None else effect.grid(recs)), float), lo, hi)
    R, _ = batch_residuals(recs, effect, X0, n_modes)
    c = np.sum(R**2, axis=1)
    c[~np.isfinite(c)] = np.inf
    order = np.argsort(c)[:2]
    order = order[np.isfinite(c[order])]
    if order.size == 0:
        return Fit.failed(effect, n, lo.size, "no valid start", lo)
    fits = refine_batch(recs, effect, n_modes, X0[order], np.tile(lo, (order.size, 1)), np.tile(hi, (order.size, 1)))
    return min(fits, key=lambda f: f.chi2)


#: the stations of a two-station pair's start grid, as fractions of the link
TWO_STATION_GRID = np.linspace(0.1, 1.0, 10)
#: this many of the best distinct starts of a two-station pair are refined
TWO_STATION_STARTS = 8


def _levels(lo, hi, centre=None) -> list:
    """Start amplitudes (log) of one station: around ``centre`` (a single fit's), else the quartiles of the range."""
    if centre is None:
        return list(np.linspace(lo, hi, 5)[1:-1])
    return [float(np.clip(centre + d, lo, hi)) for d in (-1.0, 0.0, 1.0)]


def _station_key(x, same_kind: bool) -> tuple:
    """The two stations of a pair's parameters ``x`` = (log a1, s1, log a2, s2); unordered when the two are of one
    kind (two point masses swapped are one solution)."""
    s1, s2 = float(x[1]), float(x[3])
    return tuple(sorted((s1, s2))) if same_kind else (s1, s2)


def _distinct(key, others, tol) -> bool:
    return all(max(abs(a - b) for a, b in zip(key, k)) > tol for k in others)


def fit_two_stations(recs, effect, n_modes, single: Fit) -> Fit:
    """Two located effects at once (:class:`.pairs.Combined` of two, e.g. two point masses, a point mass and a
    hinge), started from the best located ``single`` fit (its kind first).

    Starts: every pair of stations of :data:`TWO_STATION_GRID` (unordered for one kind) with three amplitudes
    each (around the single's for its kind, less ln 2 when the two are of one kind and share its effect; the
    quartiles of the range for the other kind), and the single's own minima with every second station. The
    :data:`TWO_STATION_STARTS` best starts with distinct stations are refined by :func:`.batch.refine_batch` in
    the whole range; every refined solution whose chi2 is within :func:`station_noise` of the best and whose
    stations differ (by more than half a grid step) is kept in ``minima`` (mirror solutions: the answer names
    them all, ``mirror_note``)."""
    n = n_components(recs)
    lo, hi = effect.bounds(recs)
    L = hi[1]
    first, second = effect.effects
    same_kind = second.name == f"{first.name}_2"
    if not single.ok:
        return Fit.failed(effect, n, lo.size, "no single fit to start from", lo)
    centre = float(single.x[0]) - (math.log(2.0) if same_kind else 0.0)
    levels1 = _levels(lo[0], hi[0], centre)
    levels2 = _levels(lo[2], hi[2], centre if same_kind else None)
    grid = TWO_STATION_GRID * L
    pairs = [(a, b) for i, a in enumerate(grid) for j, b in enumerate(grid) if (j > i if same_kind else True)]
    starts = [[a1, s1, a2, s2] for s1, s2 in pairs for a1 in levels1 for a2 in levels2]
    for g in single.minima or [single]:
        starts += [[float(g.x[0]), float(g.x[1]), a2, s2] for s2 in grid for a2 in levels2]
    X0 = np.clip(np.array(starts, float), lo, hi)
    R, _ = batch_residuals(recs, effect, X0, n_modes)
    c = np.sum(R**2, axis=1)
    c[~np.isfinite(c)] = np.inf
    step = (TWO_STATION_GRID[1] - TWO_STATION_GRID[0]) * L
    chosen: list[int] = []
    keys: list[tuple] = []
    for i in np.argsort(c).tolist():
        if not np.isfinite(c[i]) or len(chosen) == TWO_STATION_STARTS:
            break
        key = _station_key(X0[i], same_kind)
        if _distinct(key, keys, 0.5 * step):
            chosen.append(i)
            keys.append(key)
    if not chosen:
        return Fit.failed(effect, n, lo.size, "no valid start", lo)
    fits = [f for f in refine_batch(recs, effect, n_modes, X0[chosen], np.tile(lo, (len(chosen), 1)),
                                    np.tile(hi, (len(chosen), 1))) if f.ok]
    if not fits:
        return Fit.failed(effect, n, lo.size, "diverged", lo)
    fits.sort(key=lambda f: f.chi2)
    kept: list[Fit] = []
    for f in fits:
        if _within_noise(fits[0], f.chi2) and _distinct(_station_key(f.x, same_kind),
                                                        [_station_key(g.x, same_kind) for g in kept], 0.5 * step):
            kept.append(f)
    best = kept[0]
    best.minima = kept
    return best
