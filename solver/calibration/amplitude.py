r"""The calibration at the record's amplitude (issue 21): where the cables' switching or pull moves a mode by
more than its standard error, the measured frequency is compared with the model *at the record's amplitudes*.

A record's identification gives every structural component's tip amplitude ``A_i`` [m] at the window's start
and its damping, so the modes' amplitudes along the record, ``A_i(t) = A_i exp(-zeta_i omega_i t)``. The
whole-record least-squares frequency of a mode whose frequency drifts with its amplitude is a weighted mean of
its instantaneous frequency, with the kernel ``K(t)`` of :func:`solver.identification_backbone.regression_kernel`
(Eq. 1 there; the phase's regression with the weight ``A_j(t)^2``). The model's frequency of mode j over the record is then
``f_j = int K(t) f_j(A(t)) dt`` with ``f_j(A)`` by :func:`solver.cable_averaging.amplitude_frequencies`, and its
*shift* ``df_j = f_j - f_j(0)``. **Decided from the model**: the record is in the ``amplitude`` regime when some
matched mode's ``|df_j|`` exceeds its standard error (``linear`` otherwise, and nothing changes). In the
amplitude regime the measured frequencies are carried to zero amplitude by the model's shift,
``f - df`` (a component with a measured backbone: each segment carried by the model at the segment's
amplitudes, then averaged), their standard errors widened by the averaging's own error,
:data:`SHIFT_MODEL_ERROR` of the shift with segments, :data:`KERNEL_SHIFT_ERROR` without (the averaging
against the simulator's backbone and the FE time model, docs/validation.md), and the linear
comparison of the library runs on them; the shift is recomputed at the chosen candidate's rig and the
calibration run again (the shift of a pretensioned rig is not the declared one's).

A record too short for the identification's segments (3 x :data:`solver.identification.SEGMENT_CYCLES`
periods of its lowest component), or with no component's backbone (fewer than 3 segments of
:data:`solver.identification_backbone.BACKBONE_CYCLES` of its periods above the noise), is compared linearly as
before; when the model says its amplitude matters its regime is ``unresolved`` (a flag in
the answer, the fit as before). Records of listed frequencies have no amplitudes: no regime.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..cable_averaging import mode_frequencies_at, slack_amplitude
from ..identification_backbone import mode_backbones, regression_kernel
from ..frequencies import natural_frequencies
from ..parameters import ParameterError, Rig
from .matching import MATCH_TOL

__all__ = ["SHIFT_MODEL_ERROR", "amplitude_state", "corrected_records", "regression_kernel", "with_amplitude_states"]

#: the averaging's error as a fraction of the shift it predicts (docs/validation.md: 1-11 % against the
#: simulator's backbone below 2 mm; the FE time model's free decays within it)
SHIFT_MODEL_ERROR = 0.15
#: a component without segments is compared through Eq. 1's whole-record mean, whose weighting is rougher
#: (30-45 % of the shift on the fast-decaying modes 3-5 of a tapped steel rig, docs/validation.md)
KERNEL_SHIFT_ERROR = 0.5
#: time points of the kernel (1) along the record
KERNEL_POINTS = 24


def _components(rec):
    """The record's structural components: frequencies [Hz], damping ratios, tip amplitudes [m] at the start."""
    modes = rec.identification.structural
    return (np.array([m.frequency_hz for m in modes]), np.array([m.damping_ratio for m in modes]),
            np.array([m.amplitude for m in modes]))


def amplitude_state(rec, rig: Rig | None = None) -> dict | None:
    """The model's shift of every structural component of one sampled record at the record's amplitudes.

    Returns None for a record without samples or cables; else ``model_linear_hz`` (the model mode each
    component is nearest, linear), ``model_hz`` (Eq. 1's mean over the record), ``shift_hz``,
    ``slack_amplitude_m``, ``max_tip_amplitude_m`` (the sum of the components' at the start) and
    ``regime`` (``linear``, ``amplitude`` or ``unresolved``, see the module docstring).
    """
    rig = rec.rig if rig is None else rig
    ident = rec.identification
    if ident is None or not rig.cables or rec.freqs.size == 0:
        return None
    f, z, A = _components(rec)
    n_model = int(f.size) + 2
    lin = natural_frequencies(rig, n_model)
    # each component's model mode: the nearest within the matching's tolerance (a log ratio)
    nearest = np.array([int(np.argmin(np.abs(np.log(lin / fi)))) for fi in f])
    ok = np.abs(np.log(lin[nearest] / f)) < MATCH_TOL
    span = float(ident.window_s[1] - ident.window_s[0])
    t = np.linspace(0.0, span, KERNEL_POINTS)
    amps_t = np.zeros((t.size, n_model))
    for i in np.flatnonzero(ok):
        amps_t[:, nearest[i]] = np.maximum(amps_t[:, nearest[i]], A[i] * np.exp(-z[i] * 2 * math.pi * f[i] * t))
    wanted = np.unique(nearest[ok])
    f_t = np.full((t.size, n_model), np.nan)
    try:
        if wanted.size:
            f_w = mode_frequencies_at(rig, np.tile(amps_t, (wanted.size, 1)), np.repeat(wanted, t.size))
            f_t[:, wanted] = f_w.reshape(wanted.size, t.size).T
    except ParameterError:
        return None
    model = np.full(f.size, np.nan)
    for i in np.flatnonzero(ok):
        K = regression_kernel(t, amps_t[:, nearest[i]] ** 2)
        model[i] = float(K @ f_t[:, nearest[i]])
    shift = np.where(ok, model - lin[nearest], 0.0)
    backbones = _segment_shifts(rec, rig, f, z, A, ok, nearest, n_model, lin) if ident.segments is not None else {}
    for i, bb in backbones.items():
        shift[i] = bb["shift_hz"]
        model[i] = lin[nearest[i]] + bb["shift_hz"]
    matters = bool(np.any(np.abs(shift) > rec.se))
    carried = np.asarray(rec.freqs, float) - shift
    error = KERNEL_SHIFT_ERROR * np.abs(shift)
    for i, bb in backbones.items():
        carried[i] = bb["carried_hz"]
        error[i] = SHIFT_MODEL_ERROR * abs(bb["shift_hz"])
    # long enough for the identification's own segments (3 x SEGMENT_CYCLES periods of the lowest component)
    # and a measured backbone: the record can show how its frequencies move with the amplitude
    resolved = bool(backbones)
    regime = "linear" if not matters else ("amplitude" if resolved else "unresolved")
    return {"regime": regime, "measured_hz": np.asarray(rec.freqs, float).tolist(),
            "model_linear_hz": lin[nearest].tolist(), "model_hz": model.tolist(),
            "shift_hz": shift.tolist(), "slack_amplitude_m": slack_amplitude(rig),
            "carried_hz": carried.tolist(), "shift_error_hz": error.tolist(),
            "backbone": [{"component": int(i), **{k: v for k, v in bb.items() if k != "shift_hz"}}
                         for i, bb in sorted(backbones.items())],
            "max_tip_amplitude_m": float(A[ok].sum()) if ok.any() else 0.0}


#: the measured backbones of the last records seen (the identification object -> its backbones): they do not
#: depend on the rig, and the calibration's passes ask for them once per pass
_BACKBONES: list = []


def _measured_backbones(rec) -> list[dict]:
    """:func:`solver.identification_backbone.mode_backbones` of the record, computed once per identification."""
    for ident, tip, bbs in _BACKBONES:
        if ident is rec.identification and tip is rec.tip_m:
            return bbs
    bbs = mode_backbones(rec)
    _BACKBONES.append((rec.identification, rec.tip_m, bbs))
    del _BACKBONES[:-8]
    return bbs


def _segment_shifts(rec, rig, f, z, A, ok, nearest, n_model, lin) -> dict:
    """Per component with a measured backbone (:func:`solver.identification_backbone.mode_backbones`): the model at
    every segment.

    At a segment's middle the component's amplitude is the backbone's, the others' their decays; the model's
    frequency there is :func:`~solver.cable_averaging.amplitude_frequencies`. The component's shift is the
    segments' inverse-variance mean of ``f_model - f_linear`` (the frequency the calibration compares is then
    the segments' mean carried to zero amplitude, ``f_seg - shift_seg`` averaged the same way). Each entry is
    the component's backbone as a result: segment times [s] and tip amplitudes [m], frequencies, their
    standard errors and damping ratios, the model's frequencies there, and ``moves`` (the frequency moves
    along the record: two of its segments differ by more than twice their combined standard error).
    """
    out = {}
    for bb in _measured_backbones(rec):
        i = bb["component"]
        if not ok[i]:
            continue
        ts = np.asarray(bb["t_s"], float) - float(rec.identification.window_s[0])
        rows = np.zeros((ts.size, n_model))
        for m in np.flatnonzero(ok):
            rows[:, nearest[m]] = np.maximum(rows[:, nearest[m]], A[m] * np.exp(-z[m] * 2 * math.pi * f[m] * ts))
        rows[:, nearest[i]] = np.asarray(bb["amplitude_m"], float)
        model_seg = mode_frequencies_at(rig, rows, np.full(ts.size, nearest[i])).tolist()
        fk = np.asarray(bb["frequency_hz"], float)
        w = 1.0 / np.maximum(np.asarray(bb["frequency_se_hz"], float), 1e-12 * fk) ** 2
        shift_seg = np.asarray(model_seg) - lin[nearest[i]]
        se_k = np.asarray(bb["frequency_se_hz"], float)
        out[i] = {"t_s": list(bb["t_s"]), "amplitude_m": list(bb["amplitude_m"]), "frequency_hz": fk.tolist(),
                  "frequency_se_hz": se_k.tolist(), "damping_ratio": list(bb.get("damping_ratio", [])),
                  "model_hz": model_seg,
                  # the measured frequency moves along the record beyond its errors (2 combined se)
                  "moves": bool(np.max(np.abs(fk[:, None] - fk[None, :])
                                       / np.sqrt(se_k[:, None] ** 2 + se_k[None, :] ** 2 + 1e-300)) > 2.0),
                  "shift_hz": float(np.sum(w * shift_seg) / np.sum(w)),
                  "carried_hz": float(np.sum(w * (fk - shift_seg)) / np.sum(w))}
    return out


def corrected_records(recs, rigs=None):
    """The records carried to zero amplitude where the model says amplitude matters, and every record's state.

    ``rigs``: per record the rig whose shift is used (default each record's declared rig). Returns
    ``(records, states)``: a record in the ``amplitude`` regime has ``freqs - shift`` and
    ``sqrt(se^2 + (SHIFT_MODEL_ERROR shift)^2)``; the others come back as they were.
    """
    out, states = [], []
    for i, rec in enumerate(recs):
        st = amplitude_state(rec, None if rigs is None else rigs[i]) if rec.time_s is not None else None
        states.append(st)
        if st is None or st["regime"] != "amplitude":
            out.append(rec)
            continue
        out.append(replace(rec, freqs=np.asarray(st["carried_hz"]),
                           se=np.sqrt(rec.se**2 + np.asarray(st["shift_error_hz"]) ** 2)))
    return out, states


def backbone_check(states, floor_pct: float, alpha: float) -> dict | None:
    """The measured backbones against the model's at the rig of the states (the chosen candidate's).

    Per segment ``r = (f_seg - f_model)/sqrt(se^2 + (SHIFT_MODEL_ERROR shift)^2 + (floor f)^2)``; no offset is
    fitted (the model's frequency is absolute). Returns ``{"chi2", "dof", "p_value", "consistent"}`` over every
    measured backbone of every record, in the ``linear`` regime too (None without one): ``consistent`` False when
    ``p < alpha``: the frequency moves with the amplitude otherwise than the model says (a slack cable the
    model keeps taut, an unequal or creeping pretension).
    """
    from scipy.stats import chi2 as chi2_dist

    r = []
    for st in states:
        if st is None or st["regime"] == "unresolved":
            continue
        for bb in st["backbone"]:
            fk, mk = np.asarray(bb["frequency_hz"]), np.asarray(bb["model_hz"])
            lin = st["model_linear_hz"][bb["component"]]
            sig = np.sqrt(np.asarray(bb["frequency_se_hz"]) ** 2 + (SHIFT_MODEL_ERROR * (mk - lin)) ** 2
                          + (1e-2 * floor_pct * fk) ** 2)
            r.extend(((fk - mk) / sig).tolist())
    if not r:
        return None
    chi2 = float(np.sum(np.square(r)))
    p = float(chi2_dist.sf(chi2, len(r)))
    return {"chi2": chi2, "dof": len(r), "p_value": p, "consistent": bool(p >= alpha)}


def with_amplitude_states(answer: dict, states) -> dict:
    """The answer with each sampled record's ``amplitude_regime``, ``slack_amplitude_m`` and ``amplitude_shift_hz``
    (docs/conventions.md); the top-level ``amplitude_regime`` is ``amplitude`` when any record was compared at
    its amplitude, ``unresolved`` when any record's amplitude matters but could not be resolved, else absent."""
    regimes = []
    for rj, st in zip(answer.get("records", []), states):
        if st is None:
            continue
        rj["amplitude_regime"] = st["regime"]
        rj["slack_amplitude_m"] = st["slack_amplitude_m"]
        rj["amplitude_shift_hz"] = st["shift_hz"]
        if st["regime"] == "amplitude":
            rj["measured_at_amplitude_hz"] = st["measured_hz"]     # measured_hz holds them carried to zero amplitude
        if st["backbone"]:
            rj["backbone"] = st["backbone"]
        regimes.append(st["regime"])
    for regime in ("amplitude", "unresolved"):
        if regime in regimes:
            answer["amplitude_regime"] = regime
            break
    return answer
