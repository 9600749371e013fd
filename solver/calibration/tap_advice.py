r"""What a tapped record would settle (issue 21, "what to measure next"): the slack transition of each candidate.

A candidate with a pretension ``T0 > 0`` keeps both cables taut below its slack amplitude ``y_s = T0 l0/(k D)``
(:func:`solver.cable_averaging.slack_amplitude`) and lets one go slack each half cycle above it, so a tapped
free decay whose tip passes ``y_s`` moves its frequencies from the both-taut values (small amplitude: the
linear solver) to the one-taut ones as it decays, and :func:`.transition.read_transition` reads ``T0`` and ``k``
from it. For each record of a rig with cables, :func:`tap_measurements` gives the amplitude to reach (twice the
largest slack amplitude of the candidates compared: every transition then lies inside the decay) and, per
candidate, ``y_s`` and the frequencies of modes 1-3 before (linear) and after the transition (each mode moving
the tip by that amplitude, :func:`solver.cable_averaging.mode_frequencies_at`). ``separation_mm``: the smallest
difference of two candidates' slack amplitudes [mm] (what the transition alone tells apart).
"""
from __future__ import annotations

import json
from itertools import combinations

import numpy as np

from ..cable_averaging import mode_frequencies_at, slack_amplitude
from ..frequencies import natural_frequencies
from ..parameters import ParameterError

__all__ = ["tap_measurements", "TAP_MODES", "TAP_AMPLITUDE_FACTOR"]

#: the modes whose frequencies before and after are given
TAP_MODES = 3
#: the tip amplitude to reach, as a multiple of the largest slack amplitude of the candidates
TAP_AMPLITUDE_FACTOR = 2.0


def _rig_of(fit, obs):
    eff = fit.effect
    return eff.apply(obs.rig, fit.phys, obs) if eff is not None else obs.rig


def tap_measurements(obs, compared) -> list[dict]:
    """Per record with cables (one per distinct rig), the tapped record that would read the candidates'
    transitions (module docstring); empty when no compared candidate has a pretension.

    ``compared``: ``(label, fit)`` pairs (:func:`.next_measurement._compared`). Each entry: ``record``, ``what``,
    ``amplitude_to_reach_m``, ``separation_mm``, ``rigs`` (``candidate``, ``T0_N``, ``k_N_per_m``,
    ``slack_amplitude_m``, ``before_hz``, ``after_hz``; a candidate without pretension has ``slack_amplitude_m``
    0: one cable slack at any amplitude, no transition).
    """
    out, seen = [], set()
    for o in obs:
        if not o.rig.cables:
            continue
        rigs = []
        for label, fit in compared:
            try:
                rig = _rig_of(fit, o)
            except ParameterError:
                continue
            if rig.cables:
                rigs.append((label, rig))
        key = json.dumps([r.to_dict() for _, r in rigs], sort_keys=True)
        if key in seen:
            continue
        seen.add(key)
        ys = {label: float(slack_amplitude(rig) or 0.0) for label, rig in rigs}
        if not any(v > 0 for v in ys.values()):
            continue
        reach = TAP_AMPLITUDE_FACTOR * max(ys.values())
        cands = []
        for label, rig in rigs:
            try:
                before = natural_frequencies(rig, TAP_MODES)
                after = mode_frequencies_at(rig, reach * np.eye(TAP_MODES), np.arange(TAP_MODES))
            except ParameterError:
                continue
            cands.append({"candidate": label, "T0_N": float(rig.T0), "k_N_per_m": float(rig.k),
                          "slack_amplitude_m": ys[label], "before_hz": before.tolist(), "after_hz": after.tolist()})
        if not cands:
            continue
        listed = ", ".join(f"{1e3 * c['slack_amplitude_m']:.3g}" for c in cands)
        gaps = [abs(a["slack_amplitude_m"] - b["slack_amplitude_m"]) for a, b in combinations(cands, 2)]
        out.append({"record": o.rec.name, "amplitude_to_reach_m": reach,
                    "separation_mm": 1e3 * min(gaps) if gaps else None,
                    "what": (f"a tapped free decay of {o.rec.name}, the tip past {1e3 * reach:.3g} mm, a displacement "
                             f"record long enough to follow it down to a tenth of the slack amplitudes "
                             f"({listed} mm): "
                             f"the transition reads T0 and k (the frequencies jump from after_hz to before_hz)"),
                    "rigs": cands})
    return out
