"""The calibration's drivers: :func:`calibrate` (measured records to the answer) and :func:`calibrate_manifest`
(a manifest read, its records identified, then calibrated)."""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..parameters import ParameterError
from .answer import calibration_answer
from .candidate import fit_candidate
from .effects import EFFECTS, parse_effects
from .fit import Fit, model_frequencies, residual
from .matching import MATCH_TOL, match_all
from .measured import MeasuredRecord, measured_records
from .observations import DEFAULT_MODEL_FLOOR_PCT, check_model_floor, n_components, n_model_modes, observations
from .pairs import fit_pairs
from .plausibility import implausible_reason
from .verdict import choose, explained

__all__ = ["calibrate", "calibrate_manifest"]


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
    return calibration_answer(obs, none, chosen, ranked, failed, skipped, m, floor)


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
