"""The calibration's drivers: :func:`calibrate` (measured records to the answer) and :func:`calibrate_manifest`
(a manifest read, its records identified, then calibrated)."""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..parameters import ParameterError, Rig
from .amplitude import backbone_check, corrected_records, with_amplitude_states
from .answer import calibration_answer
from .candidate import fit_candidate
from .effects import ALL_EFFECTS, EFFECTS, parse_effects
from .fit import Fit, model_frequencies, residual
from .matching import MATCH_TOL, match_all
from .measured import MeasuredRecord, measured_records
from .observations import DEFAULT_MODEL_FLOOR_PCT, check_model_floor, n_components, n_model_modes, observations
from .pairs import fit_pairs
from .plausibility import implausible_reason
from .time_check import time_check
from .transition import read_transition, transition_rig
from .verdict import ALPHA, choose, explained

__all__ = ["calibrate", "calibrate_manifest"]

#: the calibration at the records' amplitude is repeated from the chosen candidate's shift until the candidate
#: and its parameters stay (within this relative change), at most this many times
MAX_AMPLITUDE_PASSES = 4
AMPLITUDE_PASS_RTOL = 2e-3


def calibrate(recs: list[MeasuredRecord], effects="auto", *, progress: Callable | None = None,
              pairs: bool = True, model_floor_pct: float | None = None) -> dict:
    """The calibration answer (docs/conventions.md, ``cablelink calibrate`` JSON) for measured records.

    ``model_floor_pct``: the relative model-error floor [%] added to every
    standard error (default :data:`DEFAULT_MODEL_FLOOR_PCT`). Records whose amplitude the model says
    matters are compared with the model at their amplitude (:mod:`.amplitude`).
    """
    if not recs:
        raise ParameterError("records", "no records")
    fixed, states = corrected_records(recs)
    floor = check_model_floor(DEFAULT_MODEL_FLOOR_PCT if model_floor_pct is None else model_floor_pct)
    transitions = [read_transition(rec, st, floor) if st is not None and st["regime"] == "amplitude" else None
                   for rec, st in zip(recs, states)]
    read: list[dict | None] = [tr if tr is not None and tr["crossed"] and tr["consistent"] else None
                               for tr in transitions]
    from_transition = any(tr is not None for tr in read)
    if from_transition:
        # the slack transition read from the backbones: the first pass starts from its rig's shift, not the
        # declared rig's (whose cables may switch otherwise); the passes below then go on from the chosen rig's
        fixed, states = corrected_records(recs, [rec.rig if tr is None else
                                                 transition_rig(rec.rig, tr["T0_N"], tr["k_N_per_m"])
                                                 for rec, tr in zip(recs, read)])
    answer, chosen = _calibrate(fixed, effects, progress, pairs, model_floor_pct)
    if (chosen.name != "none" or from_transition) and any(
            st is not None and (st["regime"] == "amplitude" or st["backbone"]) for st in states):
        # the shift of the chosen candidate's rig, not the declared one's: once more from it (and the measured
        # backbones are checked against the chosen rig's)
        for _ in range(MAX_AMPLITUDE_PASSES):
            was_amplitude = any(st is not None and st["regime"] == "amplitude" for st in states)
            fixed, states = corrected_records(recs, [_rig_of(chosen, rec) for rec in recs])
            if not (was_amplitude or any(st is not None and st["regime"] == "amplitude" for st in states)):
                break
            before = chosen
            answer, chosen = _calibrate(fixed, effects, progress, pairs, model_floor_pct)
            if chosen.name == "none" or (chosen.name == before.name and all(
                    abs(chosen.phys[k] - before.phys[k]) <= AMPLITUDE_PASS_RTOL * abs(before.phys[k]) for k in chosen.phys)):
                break
        # the states (regime, backbones) of the rig answered
        states = corrected_records(recs, [_rig_of(chosen, rec) for rec in recs])[1]
    answer = with_amplitude_states(answer, states)
    for rj, tr in zip(answer.get("records", []), transitions):
        if tr is not None:
            rj["slack_transition"] = tr
    check = backbone_check(states, answer["model_floor_pct"], ALPHA)
    if check is None and answer.get("amplitude_regime") == "amplitude" and answer["explained"]:
        # the model says the amplitude matters, yet no component's frequency against amplitude was measured
        answer["explained"] = False
        answer["headline"] = ("not explained: the record's amplitude moves the model's frequencies beyond their "
                              "errors, and no mode's frequency against amplitude could be measured (segments) to "
                              f"compare; the frequencies alone said: {answer['headline']}")
    if check is not None:
        answer["backbone_check"] = check
        if not check["consistent"] and answer["explained"]:
            # the frequencies fit, the way they move with the amplitude does not: never a confident answer
            answer["explained"] = False
            answer["headline"] = (f"not explained: the frequencies against the amplitude disagree with the model's "
                                  f"(chi2 = {check['chi2']:.3g} for {check['dof']} segments, p = "
                                  f"{check['p_value']:.2g}); the frequencies alone said: {answer['headline']}")
    for rec, rj, st, tr in zip(recs, answer.get("records", []), states, read):
        if st is None or st["regime"] != "amplitude":
            continue
        # the answered rig's free decay over the measured one: the chosen effect's when explained, else the
        # transition's when the record's was read, else the declared rig
        if answer["explained"]:
            check_rig, which = _rig_of(chosen, rec), "answered"
        elif tr is not None:
            check_rig, which = transition_rig(rec.rig, tr["T0_N"], tr["k_N_per_m"]), "slack_transition"
        else:
            check_rig, which = rec.rig, "declared"
        tc = time_check(rec, check_rig, which)
        if tc is not None:
            rj["time_check"] = tc
    if from_transition:
        best = min((tr for tr in read if tr is not None), key=lambda tr: tr["T0_se_N"] or math.inf)
        answer["slack_transition"] = best
        if not answer["explained"]:
            # the library's linear candidates do not explain the record, its backbone's transition does: said, with
            # its own verdict (the backbones only), not as the explanation of the whole record
            answer["headline"] += (f"; the slack transition read from the backbone (the two cables' mean "
                                   f"pretension: unequal ones read as their mean): {best['excludes']} "
                                   f"(chi2 = {best['chi2']:.3g} for {best['dof']} dof over the segments)")
    return answer


def _rig_of(chosen: Fit, rec) -> Rig:
    """The rig of one record with the chosen candidate's effect(s) applied."""
    rig = rec.rig
    for nm in chosen.name.split("+"):
        if nm in ALL_EFFECTS:                    # "none": the declared rig
            rig = ALL_EFFECTS[nm].apply(rig, chosen.phys, rec)
    return rig


def _calibrate(recs, effects, progress, pairs, model_floor_pct) -> tuple[dict, Fit]:
    """One calibration of the records as given: the answer and the chosen fit."""
    floor = check_model_floor(DEFAULT_MODEL_FLOOR_PCT if model_floor_pct is None else model_floor_pct)
    names = parse_effects(effects)
    obs = observations(recs, floor)
    n_modes = n_model_modes(obs)
    n = n_components(obs)
    if n == 0:
        raise ParameterError("records", "no identified component is within a factor "
                                        f"{math.exp(MATCH_TOL):.2g} of a model mode (at the records' common ratio)")
    model0 = model_frequencies(obs, None, {}, n_modes)
    # the declared model's matching is the one that decided the kept components (order-preserving, at the
    # record's common ratio); a record without a model (ParameterError) is matched now, no tolerance
    fresh = match_all(obs, model0)
    matches0 = [o.match0 if o.match0 is not None else m for o, m in zip(obs, fresh)]
    r0 = residual(obs, model0, matches0)
    none = Fit("none", (), {}, np.zeros(0), float(r0 @ r0), n, 0, model0, matches0, {})
    candidates = [EFFECTS[nm] for nm in names if EFFECTS[nm].applies(obs)]
    skipped = [nm for nm in names if not EFFECTS[nm].applies(obs)]
    fits = []
    for i, eff in enumerate(candidates):
        if progress:
            progress(f"fitting {eff.name}", 0.3 + 0.5 * i / max(len(candidates), 1))
        fits.append(fit_candidate(obs, eff, n_modes))
    for f in fits:
        f.implausible = implausible_reason(f, obs) if f.ok else ""
    ok = sorted([f for f in fits if f.ok and f.p < n], key=lambda f: f.bic)
    # one effect is not enough (or the best is not physical): pairs, started from the singles' solutions
    pair_fits = (fit_pairs(obs, ok, n, n_modes, progress)
                 if pairs and len(ok) > 1 and (not explained(ok[0]) or ok[0].implausible) else [])
    for f in pair_fits:
        f.implausible = implausible_reason(f, obs) if f.ok else ""
    ok_pairs = sorted([f for f in pair_fits if f.ok and f.p < n], key=lambda f: f.bic)
    m = len(ok) + len(ok_pairs)             # the one candidate count of the flag and the decision
    chosen = choose(none, ok, ok_pairs, m)
    if progress:
        progress("done", 1.0)
    ranked = sorted(ok + ok_pairs, key=lambda f: f.bic)
    failed = [f for f in fits + pair_fits if not f.ok]
    return calibration_answer(obs, none, chosen, ranked, failed, skipped, m, floor), chosen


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
