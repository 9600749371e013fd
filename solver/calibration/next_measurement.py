r"""What to measure next: the measurements that would separate the best candidates.

:func:`measure_next`: when not explained, when the two best candidates are
within :data:`SEPARATED_BIC` in BIC, or when the best has mirror minima, the
model modes a record did not identify and the configurations the manifest
does not have (cables off, cables on when the rig has cables, the payload
off), each with every compared candidate's prediction and their smallest
difference in expected standard errors. Only measurements that separate the
candidates by at least :data:`MIN_SEPARATION_SIGMA` expected standard errors
are listed; :func:`measure_next_note` says when none does.

Why 2: a measurement whose predictions differ by less than two standard
errors of the measurement itself cannot tell the candidates apart at the
usual 95 % (two-sided 1.96 sigma); suggestions 1e-8 standard errors apart
(the issue's plain cantilever) are no suggestions. A rig has cables when a
record of its manifest has them: "cables on" is never proposed for a rig
whose every record is without cables (``cables = false`` in ``[params]`` or
on every record), which may have no cables to put on.
"""
from __future__ import annotations

import json
import math
from itertools import combinations
from typing import Any

import numpy as np

from ..frequencies import natural_frequencies
from ..parameters import ParameterError
from .fit import Fit
from .measured import record_band
from .verdict import describe

__all__ = ["SEPARATED_BIC", "MEASURE_NEXT_COUNT", "MIN_SEPARATION_SIGMA", "measure_next", "measure_next_note"]

#: two candidates are "not separated" when their BIC differ by less than this (Kass & Raftery: > 10 is
#: very strong evidence)
SEPARATED_BIC = 10.0
#: at most this many measurements are listed (the best-separating mode of each record or configuration)
MEASURE_NEXT_COUNT = 6
#: a measurement is listed only when it separates the candidates by at least this many expected standard errors
MIN_SEPARATION_SIGMA = 2.0


def _compared(ranked):
    """The alternatives a next measurement should tell apart: the two best candidates and the best single
    effect besides them (each of the best's mirror minima when it is located)."""
    pool = [f for f in ranked if f.eligible]
    chosen = pool[:2]
    singles = [f for f in pool if "+" not in f.name and f not in chosen]
    chosen += singles[:1]
    out = []
    for f in chosen:
        if f.minima and len(f.minima) > 1:       # a located effect, or two (their stations in turn)
            stations = [e.station for e in getattr(f.effect, "effects", (f.effect,)) if getattr(e, "station", None)]
            out += [(f"{f.name} at {' and '.join(f'{g.phys[nm]:.3g} m' for nm in stations)}", g) for g in f.minima]
        else:
            out.append((describe(f), f))
    return out


def needs_separating(ranked, is_explained: bool) -> bool:
    """Whether a next measurement is asked for (the rule of :func:`measure_next`)."""
    pool = [f for f in ranked if f.eligible]
    ambiguous = bool(pool and len(pool[0].minima) > 1)
    close = len(pool) > 1 and pool[1].bic - pool[0].bic < SEPARATED_BIC
    return not is_explained or close or ambiguous


def measure_next_note(measurements: list[dict], ranked, is_explained: bool) -> str | None:
    """The answer's ``measure_next_note``: when a next measurement is asked for and none of the library's
    separates the candidates by :data:`MIN_SEPARATION_SIGMA` standard errors, that sentence; else None."""
    if measurements or not needs_separating(ranked, is_explained):
        return None
    if len(_compared(ranked)) < 1:
        return "no plausible candidate to compare with the declared model"
    return (f"no measurement the library can predict (a mode not identified, the cables off or on, the payload off) "
            f"separates the candidates by {MIN_SEPARATION_SIGMA:g} expected standard errors; a different "
            f"measurement (a mode shape, another configuration of the rig) is needed")


def measure_next(recs, none: Fit, ranked, is_explained: bool, floor: float) -> list[dict]:
    """Measurements that would separate the best candidates, best first (empty when nothing needs separating
    or when none separates them by :data:`MIN_SEPARATION_SIGMA` expected standard errors).

    Asked for when the verdict is "not explained", when the two best
    candidates differ by less than :data:`SEPARATED_BIC` in BIC, or when the
    best is located with several minima. Two kinds: a model mode a record
    did not identify, and a configuration the manifest does not have (the
    cables off or on, the payload off). Each gives every candidate's
    prediction and ``separation_sigma``, the smallest difference between two
    candidates over the expected standard error ``f sqrt(se_rel^2 +
    floor^2)``, ``se_rel`` the median relative standard error of the records.
    """
    if not needs_separating(ranked, is_explained):
        return []
    compared = _compared(ranked)
    if len(compared) < 2:
        compared = compared + [("the declared model", none)]
    if len(compared) < 2:
        return []
    rel_se = float(np.median(np.concatenate([o.rec.se / o.rec.freqs for o in recs])))
    rel_sigma = math.sqrt(rel_se**2 + (floor / 100.0) ** 2)
    items = []

    def add(kind, what, rec_name, rig_change, mode, preds):
        vals = [v for v in preds.values() if v is not None]
        if len(vals) < len(preds) or not vals:
            return
        sigma = rel_sigma * float(np.mean(vals))
        diffs = [abs(a - b) for a, b in combinations(vals, 2)]
        items.append({"kind": kind, "what": what, "record": rec_name, "change": rig_change, "mode": mode,
                      "predictions_hz": preds, "expected_se_hz": sigma,
                      "separation_sigma": float(min(diffs) / sigma)})

    # modes a record did not identify (numbered as each candidate's modes)
    for i, o in enumerate(recs):
        matched = set()
        for _, f in compared:
            matched |= set(int(j) for j in f.matches[i])
        top = min(len(none.model[i]), max(matched) + 3 if matched else 3)
        lo_band, hi_band = record_band(o.rec)
        for j in range(top):
            if j in matched:
                continue
            preds = {label: float(f.model[i][j]) if j < len(f.model[i]) else None for label, f in compared}
            if not math.isfinite(hi_band):
                where = "not identified"
            elif any(v is not None and not lo_band <= v <= hi_band for v in preds.values()):
                where = f"outside the record's band {lo_band:.4g}-{hi_band:.4g} Hz"
            else:
                where = "in the record's band but not identified"
            add("mode", f"mode {j + 1} of {o.rec.name} ({where})", o.rec.name, {}, j + 1, preds)
    # configurations not in the manifest
    have = {json.dumps(o.rig.to_dict(), sort_keys=True) for o in recs}
    rig_has_cables = any(o.rig.cables for o in recs)
    seen = set()
    for o in recs:
        # (label, the rig's parameters it changes): the cables (a bool, on only when the rig has them) or the
        # payload's (floats)
        variants: list[tuple[str, dict[str, bool | float]]] = []
        if o.rig.cables or rig_has_cables:
            variants.append(("cables on" if not o.rig.cables else "cables off", {"cables": not o.rig.cables}))
        if o.rig.mp > 0 or o.rig.Jp > 0:
            variants.append(("payload off", {"mp": 0.0, "Jp": 0.0, "e": 0.0}))
        for label, change in variants:
            try:
                rig = o.rig.replace(**change)
            except ParameterError:
                continue
            key = json.dumps(rig.to_dict(), sort_keys=True)
            if key in have or key in seen:
                continue
            seen.add(key)
            preds_modes: dict[str, np.ndarray | None] = {}     # None: the candidate cannot solve it
            for name, f in compared:
                try:
                    # the candidate's rig, then the change (the payload off takes a payload effect with it)
                    eff = f.effect
                    r2 = (eff.apply(o.rig, f.phys, o) if eff is not None else o.rig).replace(**change)
                    preds_modes[name] = natural_frequencies(r2, 3)
                except ParameterError:
                    preds_modes[name] = None
            for j in range(3):
                preds = {k: (None if v is None else float(v[j])) for k, v in preds_modes.items()}
                add("configuration", f"{o.rec.name} with {label}, mode {j + 1}", o.rec.name,
                    {k: v for k, v in change.items()}, j + 1, preds)
    # the best-separating mode of each record or configuration, best first
    best_of: dict[tuple[str, str, str], dict[str, Any]] = {}
    for it in items:
        group = (it["kind"], it["record"], json.dumps(it["change"], sort_keys=True))
        if group not in best_of or it["separation_sigma"] > best_of[group]["separation_sigma"]:
            best_of[group] = it
    separating = [it for it in best_of.values() if it["separation_sigma"] >= MIN_SEPARATION_SIGMA]
    return sorted(separating, key=lambda d: -d["separation_sigma"])[:MEASURE_NEXT_COUNT]
