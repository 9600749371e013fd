r"""Calibration: trace the residual of measured frequencies to the effect the model lacks, and say when
nothing explains it.

Matching
--------
For every record the structural components (identified from its samples by
:func:`solver.identification.identify`, or listed in the manifest) are
assigned one-to-one to the declared model's modes, minimising the sum of
``|ln(f_measured/f_model)|``; a component may instead stay **unmatched** at
the cost :data:`MATCH_TOL` = ln 1.5 (a dummy column per component), so no
component is matched to a model mode more than a factor 1.5 away. Unmatched
components are decided at the declared model, left out of every fit and
listed as "not explained by the model" (``model_hz`` null, the record's
``unmatched_hz``). Why 1.5: the declared model must still be matched where it
is far off (the largest declared-model error of the generated sets is 38 %,
cables 0.4 times as stiff as declared; the paper's experiment 19.4 %), and
a component a factor 1.5 from every model mode is no bending mode of it (the
model's modes 1-6 are more than a factor 1.6 apart: 1.04, 3.12, 13.1, 32.2,
60.1, 98 Hz for Table 1). Model modes are never demanded: a mode a record
did not identify (outside its band, ``record_band``, or too weak) costs
nothing; the matching is redone at each candidate's solution among the
matched components. The error of a mode is ``100 (model - measured)/measured``.

Weights and the model-error floor
---------------------------------
Every residual is ``(f_model - f)/sigma`` with ``sigma = sqrt(se^2 + (floor
f)^2)``: the identification's standard error ``se`` and a relative
**model-error floor** (``--model-floor-pct``, manifest ``model_floor_pct``,
default :data:`DEFAULT_MODEL_FLOOR_PCT` = 0.05 %). Why 0.05 %: the exact
solver agrees with the FE model that makes the synthetic data to about 1e-7
(and to 8.5e-7 on mode 5 with 60 elements), so the solver needs no floor;
the identification's standard errors are honest (on six generated 4-record
sets, one per in-library effect, the true effect's chi2 with ``se`` alone
was 22.5, 7.1, 26.1, 19.7, 13.4, 13.7 for 15-18 dof; the relative ``se`` is
0.007-0.014 % median, 0.08-0.16 % at worst), so the floor is not for the
noise; it is for what a linear Euler-Bernoulli model of a real rig misses
even when the right effect is in it: a slack-prone (bilinear) cable biases
a one-mode fit by -0.045 % (reference figures), so 0.05 %. Effects outside
the library leave 1.4-2.6 % rms (the issue's FE sets) and 2.3-5.9 % in the
tests here, 40-120 times this floor plus the noise.

Effects and fits
----------------
Each candidate effect of :data:`EFFECTS` changes every record's rig through a
few parameters shared by all records (one physical rig, one payload, one pair
of cables). Its parameters are fitted to all records at once by weighted
least squares with the exact solver; the uncertainty is ``s^2 (J^T W J)^-1``
with ``s^2 = max(1, chi^2/(n - p))``. Positive parameters are fitted in log
space from the best point of a grid.

**Located effects** (``point_mass``: ``m_s`` at ``s_m``; ``hinge``: ``k_s`` at
``s_k``) are scanned: :data:`STATION_GRID` stations along the link, at each
the amplitude from a log grid (:data:`AMPLITUDE_GRID` points) refined by
Gauss-Newton, all stations in one call of the vectorised solver. The profile
``chi2(s)`` (amplitude fitted at each station) is reported (``profile``);
each of its local minima (at most four) is refined by a batched
Levenberg-Marquardt inside its own neighbourhood of the scan, and every
refined minimum whose chi2 is within ``s^2 chi2_1(1 - ALPHA)`` of the best
is kept (``minima``). Frequencies alone often cannot tell a station from its
mirror across a mode's node: when several minima are kept the answer says so
(``mirror_note``, ``station_ambiguous``) and names none of them silently;
``measure_next`` then lists the measurements that separate them.

Decision
--------
Candidates are ranked by BIC (``chi^2 + p ln n``; AICc reported too). One
rule, :func:`_significant`, serves both each candidate's ``significant``
flag and the decision: a fit is significantly better than a nested
reference when ``(chi2_ref - chi2)/s^2`` exceeds the chi2(p - p_ref) quantile
at ``1 - ALPHA/m``, with ``m`` **one** candidate count, the number of
candidates fitted (singles and pairs; Bonferroni, ALPHA = 0.01). The chosen
effect is the best eligible single by BIC if significant over ``none``; a fit
pinned at a bound of its range is listed, never chosen. Pairs are tried only
when the best single is not explained (below): every pair of the effects
without a station, and each located effect with each of the best
:data:`PAIR_POOL` = 4 singles, started from the singles' solutions; the best
eligible pair replaces the choice when its BIC is lower and it is
significant over ``none`` and over the chosen single (when that single has
fewer parameters; a located single has as many, and the lower BIC decides).

Verdict
-------
The answer is **explained** when the chosen fit's chi2 is not above its
``1 - ALPHA`` quantile for ``n - p`` degrees of freedom (``goodness_of_fit``:
``chi2``, ``dof``, ``p_value``, ``floor_pct``); with ``none`` chosen that is
the declared model explaining the data. When it is not, ``effect`` is
``none`` (the declared model kept), the chosen effect appears only as the
``partial_explanation`` (significant but not the explanation), and the
``headline`` reads "not explained: the best candidate X leaves Y % rms, Z
times the noise" (``Z = sqrt(chi2/dof)``), with the best candidate's
residual per record and mode (``residual_sigma``, ``best_candidate_hz``).

What to measure next
--------------------
:func:`measure_next`: when not explained, when the two best candidates are
within :data:`SEPARATED_BIC` in BIC, or when the best has mirror minima, the
model modes a record did not identify and the configurations the manifest
does not have (cables off or on, the payload off), each with every compared
candidate's prediction and their smallest difference in expected standard
errors.
"""
from __future__ import annotations

import json
import math
from itertools import combinations
from typing import Callable

import numpy as np

from ..frequencies import natural_frequencies
from ..parameters import ParameterError
from .candidate import fit_candidate
from .effects import EFFECT_NAMES, EFFECTS, Effect, parse_effects
from .fit import Fit, model_frequencies, residual
from .located import MIRROR_NOTE
from .matching import MATCH_TOL, match_all, match_modes
from .measured import MeasuredRecord, measured_records, record_band
from .observations import DEFAULT_MODEL_FLOOR_PCT, Obs, check_model_floor, n_components, n_model_modes, observations
from .pairs import fit_pairs
from .verdict import ALPHA, choose, describe, explained, goodness_of_fit, headline, noise_ratio, significant

__all__ = ["Effect", "EFFECTS", "EFFECT_NAMES", "MeasuredRecord", "calibrate", "calibrate_manifest",
           "measured_records", "match_modes", "ALPHA", "DEFAULT_MODEL_FLOOR_PCT", "MATCH_TOL", "check_model_floor",
           "goodness_of_fit", "measure_next", "record_band"]


def calibrate(recs: list[MeasuredRecord], effects="auto", *, progress: Callable | None = None,
              pairs: bool = True, model_floor_pct: float | None = None) -> dict:
    """The calibration answer (docs/conventions.md, ``cablelink calibrate`` JSON) for measured records.

    ``model_floor_pct``: the relative model-error floor [%] added to every
    standard error (default :data:`DEFAULT_MODEL_FLOOR_PCT`).
    """
    if not recs:
        raise ParameterError("records", "no records")
    floor = check_model_floor(DEFAULT_MODEL_FLOOR_PCT if model_floor_pct is None else model_floor_pct)
    names = parse_effects(effects)
    obs = observations(recs, floor)
    n_modes = n_model_modes(obs)
    n = n_components(obs)
    if n == 0:
        raise ParameterError("records", "no identified component is within a factor "
                                        f"{math.exp(MATCH_TOL):.2g} of a model mode")
    model0 = model_frequencies(obs, None, {}, n_modes)
    matches0 = match_all(obs, model0)
    r0 = residual(obs, model0, matches0)
    none = Fit("none", (), {}, np.zeros(0), float(r0 @ r0), n, 0, model0, matches0, {})
    candidates = [EFFECTS[nm] for nm in names if EFFECTS[nm].applies(obs)]
    skipped = [nm for nm in names if not EFFECTS[nm].applies(obs)]
    fits = []
    for i, eff in enumerate(candidates):
        if progress:
            progress(f"fitting {eff.name}", 0.3 + 0.5 * i / max(len(candidates), 1))
        fits.append(fit_candidate(obs, eff, n_modes))
    ok = sorted([f for f in fits if f.ok and f.p < n], key=lambda f: f.bic)
    # one effect is not enough: pairs, started from the singles' solutions
    pair_fits = fit_pairs(obs, ok, n, n_modes, progress) if pairs and len(ok) > 1 and not explained(ok[0]) else []
    ok_pairs = sorted([f for f in pair_fits if f.ok and f.p < n], key=lambda f: f.bic)
    m = len(ok) + len(ok_pairs)             # the one candidate count of the flag and the decision
    chosen = choose(none, ok, ok_pairs, m)
    if progress:
        progress("done", 1.0)
    ranked = sorted(ok + ok_pairs, key=lambda f: f.bic)
    failed = [f for f in fits + pair_fits if not f.ok]
    return _answer(obs, none, chosen, ranked, failed, skipped, m, floor)


def _stats(err):
    if err.size == 0:
        return {"rms_pct": math.nan, "max_pct": math.nan}
    return {"rms_pct": float(np.sqrt(np.mean(err**2))), "max_pct": float(np.max(np.abs(err)))}


def _full(rec_obs: Obs, values, size):
    """Per-component list (all components of the record), None where unmatched."""
    out = [None] * size
    for i, v in zip(rec_obs.keep, values):
        out[int(i)] = float(v)
    return out


#: docs/conventions.md names the located effects' parameters m, s (point_mass) and k_s, s (hinge); the Rig's
#: fields are m_s, s_m, k_s, s_k. An answer uses the conventions' names, except for a pair of both located
#: effects, whose two stations keep the Rig's names (two keys "s" cannot stand in one table).
_CONVENTION_NAMES = {"point_mass": {"m_s": "m", "s_m": "s"}, "hinge": {"k_s": "k_s", "s_k": "s"}}


def public_parameters(effect: str, values: dict) -> dict:
    """``values`` (parameters or uncertainties of ``effect``) under the names of docs/conventions.md."""
    located = [e for e in effect.split("+") if e in _CONVENTION_NAMES]
    if len(located) != 1:
        return dict(values)
    names = _CONVENTION_NAMES[located[0]]
    return {names.get(k, k): v for k, v in values.items()}


def _named(f) -> dict:
    return {"parameters": public_parameters(f.name, f.phys), "uncertainty": public_parameters(f.name, f.uncertainty)}


def _minimum_json(recs, f: Fit):
    return {**_named(f), "chi2": f.chi2, "rms_pct": _stats(f.errors(recs))["rms_pct"]}


def _answer(recs, none, chosen, ranked, failed, skipped, m, floor):
    is_explained = explained(chosen)
    if is_explained:
        best = chosen
    else:
        pool = [f for f in ranked if not f.note] or ranked
        best = chosen if chosen is not none else (pool[0] if pool else none)
    reported = chosen if is_explained else none          # never the explanation when not explained
    e0 = none.errors(recs)
    e1 = reported.errors(recs)
    eb = best.errors(recs)
    records = []
    for i, o in enumerate(recs):
        r = o.rec
        size = r.freqs.size
        j0, j1, jb = none.matches[i], reported.matches[i], best.matches[i]
        m0, m1, mb = none.model[i][j0], reported.model[i][j1], best.model[i][jb]
        unmatched = [float(r.freqs[k]) for k in range(size) if k not in set(o.keep.tolist())]
        ident = r.identification
        records.append({
            "name": r.name, "source": r.source,
            "measured_hz": r.freqs.tolist(), "frequency_se_hz": r.se.tolist(),
            "sigma_hz": _full(o, o.sigma, size),
            "damping_ratio": [None if not math.isfinite(z) else float(z) for z in r.zeta],
            "model_hz": _full(o, m0, size), "calibrated_hz": _full(o, m1, size),
            "model_mode": [None if v is None else int(v) for v in _full(o, j0 + 1, size)],
            "calibrated_mode": [None if v is None else int(v) for v in _full(o, j1 + 1, size)],
            "error_before_pct": _full(o, 100 * (m0 - o.freqs) / o.freqs, size),
            "error_after_pct": _full(o, 100 * (m1 - o.freqs) / o.freqs, size),
            "best_candidate_hz": _full(o, mb, size),
            "best_candidate_error_pct": _full(o, 100 * (mb - o.freqs) / o.freqs, size),
            "residual_sigma": _full(o, (mb - o.freqs) / o.sigma, size),
            "unmatched_hz": unmatched,
            "band_hz": [x if math.isfinite(x) else None for x in record_band(r)],
            "harmonics_hz": list(r.harmonics_hz),
            "identification": ident.to_json() if ident is not None else None,
            "rig": r.rig.to_dict(), "material": r.material,
        })
    n = none.n

    def cand(f):
        c = {"effect": f.name, **_named(f),
             "rms_pct": _stats(f.errors(recs))["rms_pct"], "score": f.bic, "bic": f.bic, "aicc": f.aicc,
             "chi2": f.chi2, "n_parameters": f.p, "p_value": goodness_of_fit(f, floor)["p_value"],
             "explained": explained(f), "significant": significant(none, f, m), "note": f.note}
        if f.profile is not None:
            c["profile"] = f.profile
            c["minima"] = [_minimum_json(recs, g) for g in f.minima]
            if len(f.minima) > 1:
                c["mirror_note"] = MIRROR_NOTE
        return c

    physics = None
    if reported.name != "none":
        physics = "; ".join(EFFECTS[nm].physics for nm in reported.name.split("+"))
    partial = None
    if not is_explained and chosen is not none:
        partial = {"effect": chosen.name, **_named(chosen),
                   "rms_pct": _stats(chosen.errors(recs))["rms_pct"], "noise_ratio": noise_ratio(chosen)}
    not_explained_by_model = [{"record": o.rec.name, "frequency_hz": f} for o, rj in zip(recs, records)
                              for f in rj["unmatched_hz"]]
    answer = {
        "effect": reported.name,
        **_named(reported),
        "explained": bool(is_explained),
        "headline": headline(is_explained, chosen, best, _stats(eb)["rms_pct"], floor),
        "goodness_of_fit": goodness_of_fit(reported if is_explained else best, floor),
        "best_candidate": {"effect": best.name, **_named(best),
                           "rms_pct": _stats(eb)["rms_pct"], "noise_ratio": noise_ratio(best),
                           "significant": significant(none, best, m)},
        "partial_explanation": partial,
        "error_before": _stats(e0),
        "error_after": _stats(e1),
        "records": records,
        "not_explained_by_model": not_explained_by_model,
        "candidates": [cand(none)] + [cand(f) for f in ranked],
        "physics": physics,
        "chi2_before": none.chi2, "chi2_after": reported.chi2, "n_modes": n,
        "model_floor_pct": floor,
        "criterion": f"BIC = chi2 + p ln n, residuals over sqrt(se^2 + ({floor:g} % f)^2); an effect is chosen when "
                     f"its chi2 drops by more than the chi2(p) quantile at 1 - {ALPHA}/{m} ({m} candidates, "
                     f"Bonferroni) and is explained when chi2 is below its {1 - ALPHA:.0%} quantile for n - p dof",
        "not_applicable": skipped,
        "failed": [{"effect": f.name, "note": f.note} for f in failed],
    }
    if best.minima:
        answer["minima"] = [_minimum_json(recs, g) for g in best.minima]
        answer["station_ambiguous"] = len(best.minima) > 1
        if len(best.minima) > 1:
            answer["mirror_note"] = MIRROR_NOTE
    answer["measure_next"] = measure_next(recs, none, ranked, is_explained, floor)
    return answer


# --------------------------------------------------------------------------
# what to measure next

#: two candidates are "not separated" when their BIC differ by less than this (Kass & Raftery: > 10 is
#: very strong evidence)
SEPARATED_BIC = 10.0
MEASURE_NEXT_COUNT = 6


def _compared(ranked):
    """The alternatives a next measurement should tell apart: the two best candidates and the best single
    effect besides them (each of the best's mirror minima when it is located)."""
    pool = [f for f in ranked if not f.note]
    chosen = pool[:2]
    singles = [f for f in pool if "+" not in f.name and f not in chosen]
    chosen += singles[:1]
    out = []
    for f in chosen:
        if f.minima and len(f.minima) > 1:
            out += [(f"{f.name} at {g.phys[f.effect.station]:.3g} m", g) for g in f.minima]
        else:
            out.append((describe(f), f))
    return out


def measure_next(recs, none: Fit, ranked, explained: bool, floor: float) -> list[dict]:
    """Measurements that would separate the best candidates, best first (empty when nothing needs separating).

    Asked for when the verdict is "not explained", when the two best
    candidates differ by less than :data:`SEPARATED_BIC` in BIC, or when the
    best is located with several minima. Two kinds: a model mode a record
    did not identify, and a configuration the manifest does not have (the
    cables off or on, the payload off). Each gives every candidate's
    prediction and ``separation_sigma``, the smallest difference between two
    candidates over the expected standard error ``f sqrt(se_rel^2 +
    floor^2)``, ``se_rel`` the median relative standard error of the records.
    """
    pool = [f for f in ranked if not f.note]
    ambiguous = bool(pool and len(pool[0].minima) > 1)
    close = len(pool) > 1 and pool[1].bic - pool[0].bic < SEPARATED_BIC
    if explained and not close and not ambiguous:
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
    seen = set()
    for o in recs:
        variants = [("cables on" if not o.rig.cables else "cables off", {"cables": not o.rig.cables})]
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
            preds_modes = {}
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
    best_of = {}
    for it in items:
        key = (it["kind"], it["record"], json.dumps(it["change"], sort_keys=True))
        if key not in best_of or it["separation_sigma"] > best_of[key]["separation_sigma"]:
            best_of[key] = it
    return sorted(best_of.values(), key=lambda d: -d["separation_sigma"])[:MEASURE_NEXT_COUNT]


def calibrate_manifest(path, effects="auto", *, confine: bool = True, progress: Callable | None = None,
                       return_records: bool = False, list_se_pct: float | None = None,
                       model_floor_pct: float | None = None):
    """Read, identify and calibrate the manifest at ``path`` (see :func:`solver.records.load_manifest`).

    ``model_floor_pct`` (given here) wins over the manifest's ``model_floor_pct``, which wins over
    :data:`DEFAULT_MODEL_FLOOR_PCT`. Returns the JSON-ready answer, or ``(answer, measured_records)``
    with ``return_records``.
    """
    from ..records import DEFAULT_LIST_SE_PCT, load_manifest

    manifest = load_manifest(path, confine=confine, list_se_pct=list_se_pct or DEFAULT_LIST_SE_PCT)
    recs = measured_records(manifest, progress)
    if model_floor_pct is None:
        model_floor_pct = getattr(manifest, "model_floor_pct", None)
    answer = calibrate(recs, effects, progress=progress, model_floor_pct=model_floor_pct)
    answer["manifest"] = manifest.title
    return (answer, recs) if return_records else answer
