"""The calibration's JSON answer (docs/conventions.md, ``cablelink calibrate``): per record, per candidate, the
verdict, the located effects' minima, what to measure next; parameters under the conventions' names."""
from __future__ import annotations

import math

import numpy as np

from .effects import ALL_EFFECTS, SECOND_STATIONS
from .fit import Fit
from .located import MIRROR_NOTE
from .measured import record_band
from .next_measurement import _compared, measure_next, measure_next_note, needs_separating
from .tap_advice import tap_measurements
from .observations import Obs
from .plausibility import plausible_ranges
from .verdict import ALPHA, explained, goodness_of_fit, headline, noise_ratio, significant

__all__ = ["calibration_answer", "public_parameters", "IMPLAUSIBLE_BIC_MARGIN"]

#: an implausible candidate is named in the headline when its BIC is below the reported one's plus this margin
#: (Kass & Raftery: a BIC difference below 2 is "not worth more than a bare mention", i.e. it fits as well)
IMPLAUSIBLE_BIC_MARGIN = 2.0


def _stats(err):
    """rms and largest |error| [%] of a fit (NaN without components)."""
    if err.size == 0:
        return {"rms_pct": math.nan, "max_pct": math.nan}
    return {"rms_pct": float(np.sqrt(np.mean(err**2))), "max_pct": float(np.max(np.abs(err)))}


def _full(rec_obs: Obs, values, size):
    """Per-component list (all components of the record), None where unmatched."""
    out: list[float | None] = [None] * size
    for i, v in zip(rec_obs.keep, values):
        out[int(i)] = float(v)
    return out


#: docs/conventions.md names the located effects' parameters m, s (point_mass) and k_s, s (hinge); the Rig's
#: fields are m_s, s_m, k_s, s_k. An answer uses the conventions' names, except for a pair of both located
#: effects, whose two stations keep the Rig's names (two keys "s" cannot stand in one table).
_CONVENTION_NAMES = {"point_mass": {"m_s": "m", "s_m": "s"}, "hinge": {"k_s": "k_s", "s_k": "s"}}
#: a second station of a kind (two point masses) keeps the Rig's names and its own (m_s2, s_m2), as a pair does
_SECOND_NAMES = {e.name for e in SECOND_STATIONS.values()}


def public_parameters(effect: str, values: dict) -> dict:
    """``values`` (parameters or uncertainties of ``effect``) under the names of docs/conventions.md."""
    located = [e for e in effect.split("+") if e in _CONVENTION_NAMES or e in _SECOND_NAMES]
    if len(located) != 1:
        return dict(values)
    names = _CONVENTION_NAMES[located[0]]
    return {names.get(k, k): v for k, v in values.items()}


def _two_stations(f) -> bool:
    """A fit of two located effects (:func:`.pairs.two_station_pairs`): its minima are reported as a located
    single's are."""
    return sum(1 for e in getattr(f.effect, "effects", ()) if getattr(e, "station", None)) == 2


def _named(f) -> dict:
    """A fit's ``parameters`` and ``uncertainty`` under the conventions' names."""
    return {"parameters": public_parameters(f.name, f.phys), "uncertainty": public_parameters(f.name, f.uncertainty)}


def _minimum_json(recs, f: Fit) -> dict:
    """One kept minimum of a located effect: its parameters, chi2 and rms error."""
    return {**_named(f), "chi2": f.chi2, "rms_pct": _stats(f.errors(recs))["rms_pct"]}


def calibration_answer(recs, none, chosen, ranked, failed, skipped, m, floor) -> dict:
    """The answer for the observations ``recs``: the declared model ``none``, the ``chosen`` fit, every fit
    ``ranked`` by BIC, the ``failed`` ones, the effects ``skipped`` (not applicable), ``m`` fits in all and the
    model-error floor ``floor`` [%]."""
    is_explained = explained(chosen)
    if is_explained:
        best = chosen
    else:
        pool = [f for f in ranked if f.eligible] or [f for f in ranked if not f.implausible] or [none]
        best = chosen if chosen is not none else (pool[0] if pool else none)
    reported = chosen if is_explained else none          # never the explanation when not explained
    # a candidate that fits as well as the reported one or better (BIC within IMPLAUSIBLE_BIC_MARGIN or lower) but
    # is outside the physical ranges: named in the headline
    shown = chosen if is_explained else best
    implausible_above = next((f for f in ranked if f.implausible and not f.note
                              and f.bic < shown.bic + IMPLAUSIBLE_BIC_MARGIN), None)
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
            "matching": o.assignment.to_json(r.freqs, o.model0) if o.assignment is not None else None,
            "band_hz": [x if math.isfinite(x) else None for x in record_band(r)],
            "harmonics_hz": list(r.harmonics_hz),
            "identification": ident.to_json() if ident is not None else None,
            "reading": getattr(r, "reading", None),
            "rig": r.rig.to_dict(), "material": r.material,
        })
    n = none.n

    def cand(f):
        c = {"effect": f.name, **_named(f),
             "rms_pct": _stats(f.errors(recs))["rms_pct"], "score": f.bic, "bic": f.bic, "aicc": f.aicc,
             "chi2": f.chi2, "n_parameters": f.p, "p_value": goodness_of_fit(f, floor)["p_value"],
             "explained": explained(f), "significant": significant(none, f, m), "note": f.note,
             "implausible": f.implausible or None}
        if f.profile is not None or (f.minima and _two_stations(f)):
            if f.profile is not None:
                c["profile"] = f.profile
            c["minima"] = [_minimum_json(recs, g) for g in f.minima]
            if len(f.minima) > 1:
                c["mirror_note"] = MIRROR_NOTE
        return c

    physics = None
    if reported.name != "none":
        physics = "; ".join(ALL_EFFECTS[nm].physics for nm in reported.name.split("+"))
    partial = None
    if not is_explained and chosen is not none:
        partial = {"effect": chosen.name, **_named(chosen),
                   "rms_pct": _stats(chosen.errors(recs))["rms_pct"], "noise_ratio": noise_ratio(chosen)}
    not_explained_by_model = [{"record": o.rec.name, "frequency_hz": f} for o, rj in zip(recs, records)
                              for f in rj["unmatched_hz"]]
    out = {
        "effect": reported.name,
        **_named(reported),
        "explained": bool(is_explained),
        "headline": headline(is_explained, chosen, best, _stats(eb)["rms_pct"], floor, implausible_above),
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
        "plausible_ranges": plausible_ranges(recs),
        "implausible": [{"effect": f.name, "reason": f.implausible} for f in ranked if f.implausible],
        "failed": [{"effect": f.name, "note": f.note} for f in failed],
    }
    if best.minima:
        out["minima"] = [_minimum_json(recs, g) for g in best.minima]
        out["station_ambiguous"] = len(best.minima) > 1
        if len(best.minima) > 1:
            out["mirror_note"] = MIRROR_NOTE
    out["measure_next"] = measure_next(recs, none, ranked, is_explained, floor)
    out["measure_next_note"] = measure_next_note(out["measure_next"], ranked, is_explained)
    taps = tap_measurements(recs, _compared(ranked)) if needs_separating(ranked, is_explained) else []
    if taps:
        out["measure_next_tap"] = taps
    return out
