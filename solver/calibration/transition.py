r"""The slack transition read directly (issue 21 item 3): T0 and k from a measured backbone.

With a pretension ``T0`` both cables are taut while the tip moves less than the slack amplitude
``y_s = T0 l0/(k D)`` (:func:`solver.cable_averaging.slack_amplitude`) and one goes slack each half cycle
beyond it, so a tapped rig's frequencies jump from their one-taut values to their both-taut values as the
amplitude falls through ``y_s``. The measured backbones of a record (:func:`.amplitude.amplitude_state`,
``backbone``: each component's segments, their tip amplitudes [m], frequencies and standard errors) are
fitted by the two parameters ``(T0, k)`` of the model's backbone at the same amplitudes,
:func:`solver.cable_averaging.amplitude_frequencies` (every mode's amplitude at a segment's time: the
backbones' own, interpolated in time, the identified decays of the modes without one):

.. math::  \chi^2(T_0, k) = \sum_{\rm seg} \frac{(f_{\rm seg} - f_{\rm model}(T_0, k; A(t_{\rm seg})))^2}
           {se^2 + (\epsilon\,\Delta f)^2 + (\phi f)^2}                                       \qquad (1)

with ``epsilon`` the averaging's error :data:`~.amplitude.SHIFT_MODEL_ERROR` of the model's shift ``Delta f``
from the linear frequency and ``phi`` the model-error floor. Started from the best point of a grid of
linear rigs against the segments of small amplitude (``T0`` up to buckling, ``k`` 0.5-1.6 x declared),
minimised by trust-region least squares (the Jacobian by
:func:`.least_squares.forward_difference_jacobian`, T0's step :func:`_T0_step`), the standard errors from the Gauss-Newton covariance scaled by
``max(1, chi2/dof)``; ``y_s`` and its error by the delta method.

**Crossing.** The record crosses the transition when its tip amplitude (the sum of the modes' at a
segment's time) is above the fitted ``y_s`` at its first segments and below it at its last: then T0 and k are
read from it (``crossed`` true, ``slack_at_s`` the time the amplitude fell through ``y_s``). When it does not
cross, the record says which side it stayed on and what that excludes: both taut throughout, ``T0 > k D
A_max/l0`` (a smaller pretension would have let a cable go slack at the largest amplitude ``A_max``), nothing
above; one slack throughout, ``T0 < k D A_min/l0``, nothing below. ``consistent``: chi2 (1) within its
``1 - ALPHA`` quantile.
"""
from __future__ import annotations

import math

import numpy as np

from ..buckling import buckling_pretension
from ..cable_averaging import MAX_PHASE_POINTS, mode_frequencies_at, slack_amplitude
from ..frequencies import natural_frequencies
from ..parameters import ParameterError, Rig
from ..simulation.cables import rest_length
from .amplitude import SHIFT_MODEL_ERROR
from .least_squares import DIFF_STEP, forward_difference_jacobian
from .verdict import ALPHA, chi2_dist

__all__ = ["read_transition", "transition_rig", "TRANSITION_K_RANGE"]

#: the cable stiffness's range searched [x declared k]
TRANSITION_K_RANGE = (0.5, 1.6)
#: the start's grid: pretensions (0 to 0.95 of buckling) x stiffnesses
GRID_T0_POINTS, GRID_K_POINTS = 20, 12
#: a segment off both its neighbours by more than this many combined standard errors is a spike (:func:`_spikes`)
SPIKE_SIGMA = 4.0
#: function evaluations of the least squares (each one model backbone, ~3 ms a segment)
MAX_EVALUATIONS = 40
#: the Jacobian's T0 step as a fraction of ``k D A_min/l0`` (:func:`_T0_step`)
T0_STEP_FRACTION = math.sqrt(math.pi / MAX_PHASE_POINTS)


def _mode_amplitudes(rec, state, nearest, n_model):
    """A function of time [s from the window's start] giving every model mode's tip amplitude [m]."""
    ident = rec.identification
    t0 = float(ident.window_s[0])
    modes = ident.structural
    tracks = {}
    for bb in state["backbone"]:
        m = nearest[bb["component"]]
        ts = np.asarray(bb["t_s"], float) - t0
        tracks[m] = (ts, np.log(np.asarray(bb["amplitude_m"], float)))
    decays = [(nearest[i], m.amplitude, m.damping_ratio * 2 * math.pi * m.frequency_hz)
              for i, m in enumerate(modes) if nearest[i] >= 0 and nearest[i] not in tracks]

    def at(t: float) -> np.ndarray:
        a = np.zeros(n_model)
        for m, (ts, la) in tracks.items():
            a[m] = math.exp(float(np.interp(t, ts, la)))
        for m, amp, rate in decays:
            a[m] = max(a[m], amp * math.exp(-max(rate, 0.0) * t))
        return a

    return at


def _spikes(f: np.ndarray, se: np.ndarray) -> np.ndarray:
    """The segments that are isolated spikes of one backbone: off both neighbours by more than
    :data:`SPIKE_SIGMA` combined standard errors on the same side while the neighbours agree within it. A free
    decay's amplitude only falls, so a frequency that is a function of it moves across the transition once and
    does not come back: such a segment is the segment fit's, not the rig's (counted in ``outliers``)."""
    out = np.zeros(f.size, bool)
    for i in range(1, f.size - 1):
        d_prev = (f[i] - f[i - 1]) / math.hypot(se[i], se[i - 1])
        d_next = (f[i] - f[i + 1]) / math.hypot(se[i], se[i + 1])
        d_nb = (f[i + 1] - f[i - 1]) / math.hypot(se[i + 1], se[i - 1])
        out[i] = d_prev * d_next > 0 and min(abs(d_prev), abs(d_next)) > SPIKE_SIGMA and abs(d_nb) < SPIKE_SIGMA
    return out


def _T0_step(rig: Rig, smallest_tip_m: float) -> float:
    r"""The forward-difference step of T0 [N] for the Jacobian of Eq. (1): ``T0_STEP_FRACTION k D A_min/l0``
    (``k`` the declared rig's, the scale; ``A_min`` the smallest tip amplitude of the record's segments [m]).

    The averaged cables (:func:`solver.cable_averaging.equivalent_cables`) are a trapezoidal sum over a grid of
    ``n`` phases (:data:`~solver.cable_averaging.MAX_PHASE_POINTS` at most along one): a cable switches at the grid
    points where ``k D |y|/l0 = T0``, and neighbouring points of a segment of tip amplitude ``A`` are at most
    ``2 pi A/n`` apart in ``y``, so the model is piecewise smooth in T0 with kinks up to ``(k D/l0) 2 pi A/n``
    apart. A step below that measures one grid cell's slope: 1e-7 N on the paper's tap at T0 = 0.04 N gave standard
    errors from 0.45 to 1.8 times the fits' scatter (docs/validation.md). The model's own slope changes on the
    scale ``(k D/l0) A/2`` (``r = y_s/A`` from 0 to 1/2; ``dK/dr = (4 k_t/pi) sqrt(1 - r^2)`` of Eq. 2 of
    :mod:`solver.cable_averaging` has fallen by 13 % there). The step is the geometric mean of the two for the
    smallest segment (the finest of both): ``sqrt(pi/n) (k D/l0) A_min``, 0.11 of its ``r`` range for n = 256,
    with several grid kinks inside it; never below the calibration's ``DIFF_STEP``.
    """
    return max(T0_STEP_FRACTION * rig.k * rig.D * smallest_tip_m / rest_length(rig.L, rig.D), DIFF_STEP)


def _pm(se) -> str:
    return "" if se is None else f" +- {se:.2g}"


def transition_rig(rig: Rig, T0: float, k: float) -> Rig:
    """The declared rig with the transition's pretension [N] and cable stiffness [N/m]."""
    return rig.replace(T0=float(T0), k=float(k))


def read_transition(rec, state: dict | None, floor_pct: float) -> dict | None:
    """The slack transition of one record's measured backbones (module docstring; docs/conventions.md).

    ``state``: the record's :func:`.amplitude.amplitude_state` (its ``backbone``). Returns None without cables or
    without 6 backbone segments; else ``T0_N``, ``T0_se_N``, ``k_N_per_m``, ``k_se_N_per_m``,
    ``slack_amplitude_m``, ``slack_amplitude_se_m``, ``crossed``, ``side`` (``crossed``, ``taut``: both taut
    throughout, ``slack``: one slack throughout), ``excludes`` (the sentence), ``T0_lower_bound_N`` /
    ``T0_upper_bound_N`` (what a record that does not cross excludes), ``tip_amplitude_range_m``,
    ``slack_at_s``, ``chi2``, ``dof``, ``p_value``, ``consistent``, ``segments``, ``outliers`` (spikes left out),
    ``pretension_reads_as`` (``mean``: two unequal pretensions read as their mean while both are taut).
    """
    from scipy.optimize import least_squares

    rig0 = rec.rig
    if state is None or not rig0.cables or not state["backbone"]:
        return None
    bbs = state["backbone"]
    keep = np.concatenate([~_spikes(np.asarray(b["frequency_hz"], float), np.asarray(b["frequency_se_hz"], float))
                           for b in bbs])
    f_seg = np.concatenate([np.asarray(b["frequency_hz"], float) for b in bbs])[keep]
    if f_seg.size < 6:
        return None
    se_seg = np.concatenate([np.asarray(b["frequency_se_hz"], float) for b in bbs])[keep]
    comp = np.concatenate([[b["component"]] * len(b["t_s"]) for b in bbs]).astype(int)[keep]
    t_win = float(rec.identification.window_s[0])
    t_seg = np.concatenate([np.asarray(b["t_s"], float) for b in bbs])[keep] - t_win
    a_seg = np.concatenate([np.asarray(b["amplitude_m"], float) for b in bbs])[keep]
    floor = 1e-2 * floor_pct
    k0 = rig0.k
    n_model = int(rec.freqs.size) + 2

    # the start: linear rigs against each backbone's smaller half (the small-amplitude limit)
    small = np.zeros(f_seg.size, bool)
    for c in np.unique(comp):
        idx = np.flatnonzero(comp == c)
        small[idx[len(idx) // 2:]] = True
    t_cr = buckling_pretension(rig0.replace(T0=0.0, k=TRANSITION_K_RANGE[0] * k0))[0]
    best: tuple[float, float, float, np.ndarray] = (math.inf, 0.0, k0, np.zeros(rec.freqs.size, int))
    for kf in np.union1d(np.geomspace(*TRANSITION_K_RANGE, GRID_K_POINTS), [1.0]):
        for T0 in np.linspace(0.0, 0.95 * t_cr, GRID_T0_POINTS):
            lin = natural_frequencies(transition_rig(rig0, T0, kf * k0), n_model)
            near = np.array([int(np.argmin(np.abs(np.log(lin / f)))) for f in rec.freqs])
            fm = lin[near[comp]]
            r = (f_seg - fm)[small] / np.sqrt(se_seg**2 + (floor * f_seg) ** 2)[small]
            c2 = float(r @ r)
            if c2 < best[0]:
                best = (c2, float(T0), float(kf * k0), near)
    _, T0_start, k_start, nearest = best
    amplitudes = _mode_amplitudes(rec, state, nearest, n_model)
    amps = np.array([amplitudes(float(t)) for t in t_seg])
    for i, (c, a) in enumerate(zip(comp, a_seg)):
        amps[i][nearest[c]] = a                       # the segment's own amplitude, as measured
    tip = np.array([float(a.sum()) for a in amps])   # the tip's amplitude at each segment [m]
    mode_of = nearest[comp]
    cache: dict = {}

    def model(x):
        key = (round(float(x[0]), 12), round(float(x[1]), 12))
        if key not in cache:
            rig = transition_rig(rig0, x[0], x[1] * k0)
            lin = natural_frequencies(rig, n_model)
            fm = mode_frequencies_at(rig, amps, mode_of)
            cache[key] = (fm, lin[mode_of])
        return cache[key]

    def resid(x):
        try:
            fm, lin = model(x)
        except ParameterError:                      # past buckling
            return np.full(f_seg.size, 1e3)
        sig = np.sqrt(se_seg**2 + (SHIFT_MODEL_ERROR * (fm - lin)) ** 2 + (floor * f_seg) ** 2)
        return (f_seg - fm) / sig

    lo = np.array([0.0, TRANSITION_K_RANGE[0]])
    hi = np.array([0.99 * t_cr, TRANSITION_K_RANGE[1]])
    x0 = np.clip([T0_start, k_start / k0], lo, hi - 1e-9)
    # The Jacobian: the calibration's one forward-difference rule. Not scipy's diff_step, which is relative to |x|:
    # the start is often T0 = 0 (the grid's first column), which trf moves to 1e-10, so the step was 1e-14 N, below
    # the cache's rounding, the T0 column zeros, and the fit never left T0 = 0 (issue 24's fault). The slack itself
    # needs no other step (the averaged spring is C1 where a segment's amplitude passes y_s: Eq. 2 of
    # solver/cable_averaging.py, dK/dr = (4 k_t/pi) sqrt(1 - r^2), 0 at r = 1), the averaging's phase grid does in T0
    # (:func:`_T0_step`); k/k0 keeps the rule's 1e-7 (its information is the taut segments' smooth frequencies).
    remembered, jac = forward_difference_jacobian(resid, lo, hi, step=(_T0_step(rig0, float(tip.min())), DIFF_STEP))
    sol = least_squares(remembered, x0, jac=jac, bounds=(lo, hi), x_scale=[max(0.05 * t_cr, 0.05), 0.1],
                        max_nfev=MAX_EVALUATIONS)
    T0, kf = float(sol.x[0]), float(sol.x[1])
    if sol.active_mask[0] < 0:
        T0 = 0.0                                      # the trust region stays strictly inside its bounds
    r = sol.fun
    chi2 = float(r @ r)
    dof = max(f_seg.size - 2, 1)
    J = sol.jac
    scale = max(1.0, chi2 / dof)
    at_bound = sol.active_mask[0] != 0                # T0 = 0: only k is estimated, the side's bound says the rest
    cov = np.full((2, 2), np.nan)
    try:
        if at_bound:
            cov[1, 1] = scale / float(J[:, 1] @ J[:, 1])
        else:
            cov = np.linalg.inv(J.T @ J) * scale
    except (np.linalg.LinAlgError, ZeroDivisionError):
        pass
    se_T0 = None if at_bound or not np.isfinite(cov[0, 0]) else float(math.sqrt(max(cov[0, 0], 0.0)))
    se_k = float(k0 * math.sqrt(max(cov[1, 1], 0.0))) if np.isfinite(cov[1, 1]) else None
    k = kf * k0
    rig = transition_rig(rig0, T0, k)
    ys = float(slack_amplitude(rig) or 0.0)
    l0 = rest_length(rig.L, rig.D)
    # y_s = T0 l0/(k D): its variance by the delta method (the covariance in (T0, k/k0))
    g = np.array([l0 / (k * rig.D), -ys / kf])
    se_ys = float(math.sqrt(max(g @ cov @ g, 0.0))) if np.all(np.isfinite(cov)) else None
    order = np.argsort(t_seg)
    a_max, a_min = float(tip[order[0]]), float(tip[order[-1]])
    a_hi, a_lo = float(tip.max()), float(tip.min())
    out = {"T0_N": T0, "T0_se_N": se_T0, "k_N_per_m": k, "k_se_N_per_m": se_k,
           "slack_amplitude_m": ys, "slack_amplitude_se_m": se_ys,
           "tip_amplitude_range_m": [a_lo, a_hi], "segments": int(f_seg.size),
           "outliers": int(np.count_nonzero(~keep)),
           "chi2": chi2, "dof": dof, "p_value": float(chi2_dist().sf(chi2, dof))}
    out["consistent"] = bool(out["p_value"] >= ALPHA)
    # both taut, the tip spring and the compression depend on T1 + T2 only: an unequal pair reads as its mean
    # (until its weaker cable goes slack, which a fit of one T0 then does not follow: chi2)
    out["pretension_reads_as"] = "mean"
    out["crossed"] = bool(a_min < ys < a_max)
    out["slack_at_s"] = None
    out["T0_lower_bound_N"] = out["T0_upper_bound_N"] = None
    if out["crossed"]:
        out["side"] = "crossed"
        # the first time the tip's amplitude is below y_s for good (the record's times)
        ts, tp = t_seg[order], tip[order]
        above = np.flatnonzero(tp > ys)
        j = int(above[-1]) if above.size else 0
        if j + 1 < ts.size:
            w = math.log(tp[j] / ys) / math.log(tp[j] / tp[j + 1])
            out["slack_at_s"] = t_win + float(ts[j] + w * (ts[j + 1] - ts[j]))
        out["excludes"] = (f"the cables went slack past {1e3 * ys:.3g} mm{_pm(None if se_ys is None else 1e3 * se_ys)}: "
                           f"T0 = {T0:.3g}{_pm(se_T0)} N, k = {k:.4g}{_pm(se_k)} N/m")
    elif ys >= a_max:
        out["side"] = "taut"
        bound = k * rig.D * a_max / l0
        out["T0_lower_bound_N"] = bound
        out["excludes"] = (f"both cables stayed taut (the tip at most {1e3 * a_max:.3g} mm): T0 > {bound:.3g} N; "
                           f"a larger T0 the transition cannot exclude (a tap reaching "
                           f"{1e3 * ys:.3g} mm would show it)")
    else:
        out["side"] = "slack"
        bound = k * rig.D * a_min / l0
        out["T0_upper_bound_N"] = bound
        out["excludes"] = (f"one cable slack throughout (the tip down to {1e3 * a_min:.3g} mm): T0 < {bound:.3g} N; "
                           f"a smaller T0 the transition cannot exclude")
    return out
