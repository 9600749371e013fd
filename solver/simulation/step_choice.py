"""The default step choice: 20 ms, and h/2^j while the hub moves if the estimated error asks for it.

The remainder's error grows fast with the compression near the link's buckling load (a 0.5 s
quintic: 36 % of the peak at 20 ms), so with the default ``max_step`` the step is 20 ms / 2^j from
the start of the motion to a time t_fine, both chosen by step doubling (:func:`choose_steps`) for an
estimated 0.2 % of the peak tip deflection; the paper's manoeuvre keeps 20 ms. The step is of second
order: a run's error is about a third of its difference from the run at twice its step.
"""
from __future__ import annotations

import math

import numpy as np

from ..manoeuvre import Manoeuvre
from ..parameters import ParameterError
from .events import hermite_excursions
from .schedule import DEFAULT_STEP

#: the default step's target: estimated error of the tip deflection (and of the free vibration's
#: amplitude after the motion) as a fraction of the peak tip deflection
STEP_TOL = 2e-3
#: the finest step while the hub moves that the default step choice goes down to (h / 2^7)
MIN_MOVE_STEP = DEFAULT_STEP / 128
#: the energy gain with the hub held (:func:`held_energy_gain`) above which the free vibration's error is
#: estimated over all of it, not extrapolated from its first periods
GROWTH_GAIN = 1e-3


def record_states(model, rec):
    """(times, states z (len, 2n)) at the starts of the step records of either integrator."""
    if isinstance(rec, dict):
        return rec["t"], rec["X"][:, :2 * model.n]
    rt, rtau, keys, regs, ETA, RC = rec
    Z = np.empty((rt.size, 2 * model.n))
    for key in np.unique(keys):
        sel = keys == key
        Z[sel] = (ETA[sel] @ regs[int(key)].V.T).real
    return rt, Z


def step_error(model, fine, coarse, lo, *his, shift=0.0, envelope=False):
    """Estimated error of the run ``fine`` from the run ``coarse`` at twice its step, over [lo, hi].

    At the coarse run's records in [lo, hi] (times + ``shift``) the difference of the tip
    deflection, and of the free vibration's tip amplitude bound
    ``sum_i |a_i| sqrt(dq_i^2 + (dq'_i / w_i)^2)`` at the last of them; over 3 (the step is of
    second order: the fine run's error is about a third of the difference). Absolute [m]; one
    value for each hi given. With ``envelope`` the amplitude bound at every one of those records, not
    only the last (a free vibration's difference oscillates at the modes' frequencies, and records
    2 h apart sample the 8.5 Hz mode 3 times a period: its peaks fall between them).
    """
    n = model.n
    tf, Zf = record_states(model, fine)
    tc, Zc = record_states(model, coarse)
    tc = tc + shift
    sel = np.flatnonzero((tc >= lo - 1e-9) & (tc <= max(his) + 1e-9))
    j = np.clip(np.searchsorted(tf, tc[sel] - 1e-9), 0, tf.size - 1)
    ok = np.abs(tf[j] - tc[sel]) < 1e-9
    sel, j = sel[ok], j[ok]
    out = []
    if sel.size:
        a = model.a
        dZ = Zc[sel] - Zf[j]
        dy = np.abs(dZ[:, :n] @ a)
        tcs = tc[sel]
    for hi in his:
        k = int(np.searchsorted(tcs, hi + 1e-9)) if sel.size else 0
        if k == 0:
            out.append(0.0)
            continue
        rows = slice(0, k) if envelope else slice(k - 1, k)
        amp = np.max(np.sqrt(dZ[rows, :n] ** 2 + (dZ[rows, n:] / np.maximum(model.omega, 1e-12)) ** 2) @ np.abs(a))
        out.append(max(float(np.max(dy[:k])), float(amp)) / 3.0)
    return out[0] if len(out) == 1 else out


def held_energy_gain(model, rec, t_held: float) -> float | None:
    """The largest rise of the energy with the hub held, as a fraction of its value when the hold begins.

    From ``t_held`` (the end of the motion; 0 for a hold) the link + payload + cables energy
    (:meth:`.model.ModalModel.energy`, rotating frame, theta' = 0) can only fall with damping and stays
    constant without: a rise is the work of the cables' compression ``P G q``, which is not a potential
    force (:mod:`.model`; the paper's model, ``axial_softening=False``, keeps the energy to 1e-6), or,
    up to about the step's error estimate, the integration's. Evaluated at the integrator's step records
    from ``t_held`` on; None if the hub is never held or the energy there is 0 (a run from rest).
    """
    t, Z = record_states(model, rec)
    held = t >= t_held - 1e-9
    if np.count_nonzero(held) < 2:
        return None
    n = model.n
    E = model.energy(Z[held, :n], Z[held, n:])
    if not E[0] > 0.0:
        return None
    return float(np.max(E) / E[0] - 1.0)


def peak_tip(model, rec, lo, hi):
    t, Z = record_states(model, rec)
    inside = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    return float(np.max(np.abs(Z[inside, :model.n] @ model.a))) if inside.any() else 0.0


def choose_steps(model, man, z0, duration, h, integrate):
    """The default steps: h, and h / 2^j from the start of the motion to t_fine; by step doubling.

    ``integrate(man, z0, t_end, h, h_fine, t_fine, states_only=False) -> (records, events)``. The error of a run
    is estimated against a run at twice its step (:func:`step_error`), in two parts: the
    fine phase [start, t_fine] (the motion, to begin with), at most 3/4 of ``STEP_TOL``,
    and the free vibration after it at h: from the state at t_fine, one period of the first
    mode (two with damping below 0.046) at h against 2 h, the difference x 2/3 (measured: after a fast manoeuvre the 20 ms
    step's error in the free vibration is made in the first period and then stays, at 1.5-2
    times this difference's third; the 40 ms run is not yet in the second-order range); what
    the second period adds is taken for each period of the rest, falling as the first mode's
    amplitude (all of it without damping).
    Their sum at most ``STEP_TOL``. Too large: the fine step is divided by 2^j (4^j >=
    estimate / tolerance, second order), or, if the free vibration's part is more than half,
    the fine phase is extended (its length after the motion doubled, plus the period) at a
    step below h. Errors as fractions of the peak |v(L)| in the motion. Two blind spots of that
    estimate are checked as well: a free vibration that gains energy (:func:`held_energy_gain` above
    ``GROWTH_GAIN``: the compression's work, the error grows with the motion, not per period) is
    compared at h and 2 h over all of it; a switch the records show their integrator missed
    (:func:`excursion_times`: a cable slack for less than a step, missed at 2 h too) makes the fine
    phase too coarse, or, after it, extends the fine phase to the end.
    Returns ``(h_fine, t_fine, records, events, estimate, energy_gain)`` of the full run
    (:func:`held_energy_gain` from the end of the motion).
    """
    start = man.start
    t_f = min(duration, man.end)
    w1 = float(model.omega[0])
    window = min(5.0, 2 * h * max(1, math.ceil(math.pi / (w1 * h) - 1e-9)))      # the period, in 2 h steps
    rho = math.exp(-float(model.zeta[0]) * w1 * window)
    hold = Manoeuvre(profile="hold")
    diverged = []

    def attempt(*args):
        """A run, or None where it diverges (a step too long can make the compression buckle the link)."""
        try:
            return integrate(*args)
        except ParameterError as exc:
            diverged.append(exc)
            return None

    kept = {}

    def missed(rec, lo, hi):
        """Whether the run's records miss a switch (:func:`excursion_times`) starting in [lo, hi]."""
        entry = kept.get(id(rec))
        if entry is None:
            entry = kept[id(rec)] = (rec, excursion_times(model, rec))      # (the records kept: ids stay unique)
        times = entry[1]
        return bool(np.any((times >= lo - 1e-9) & (times <= hi + 1e-9)))

    hf = h
    full = attempt(man, z0, duration, h, h, t_f)          # the first guess: h throughout
    # a free vibration that gains energy (the compression's work, :func:`held_energy_gain`) makes the
    # step's error grow with it, faster than per period: then the rest is compared at h and 2 h in full
    first = full
    gain_first = held_energy_gain(model, full[0], t_f) if full is not None and t_f < duration else None
    grows = (gain_first or 0.0) > GROWTH_GAIN
    cand, coarse = full, None
    while True:
        peak = peak_tip(model, cand[0], start, t_f) if cand is not None else math.inf
        if peak <= 0.0:
            est_f = est_t = 0.0
            break
        if coarse is None and cand is not None:
            coarse = attempt(man, z0, t_f, h, 2 * hf, t_f, True)
        est_f = math.inf if coarse is None or cand is None else step_error(model, cand[0], coarse[0], start, t_f) / peak
        if math.isfinite(est_f) and missed(cand[0], start, t_f):
            est_f = math.inf                # a switch the step misses (and twice it as well): finer
        est_t = 0.0
        if est_f <= 0.75 * STEP_TOL and t_f < duration - 1e-9:
            # the free vibration after the fine phase at h: from the state at t_f, h against 2 h
            tt, Z = record_states(model, cand[0])
            i = int(np.argmin(np.abs(tt - t_f)))
            rest = duration - t_f
            # (a second period to see the error grow only with little damping: with the default 0.052
            # the error after one, two or three periods was the same, measured for nine manoeuvres)
            w2 = rest if grows else min((2 if rho > 0.75 else 1) * window, rest)
            try:
                c2 = integrate(hold, Z[i], w2, 2 * h, 2 * h, 0.0, True)
                on_grid = abs(t_f / h - round(t_f / h)) < 1e-7 and cand is full and hf == h
                f2 = full if on_grid else integrate(hold, Z[i], w2, h, h, 0.0, True)
                t0 = t_f if on_grid else 0.0
                e1, e2 = step_error(model, f2[0], c2[0], t0, t0 + min(window, rest), t0 + w2, shift=t0)
                # the error made in the second period, for the rest of the run: falling with the
                # amplitude, exp(-zeta_1 w_1 t), a factor rho a period (rho = 1 without damping)
                periods = max(0.0, (rest - w2) / window) if w2 > window * (1 + 1e-9) else 0.0
                extra = 0.0
                if periods > 0 and e2 > e1:
                    extra = (e2 - e1) * (periods if rho >= 1.0 else rho * (1 - rho ** periods) / (1 - rho))
                est_t = 2.0 * (e2 + extra) / peak
                if missed(f2[0], t0, t0 + w2) or (cand is full and missed(full[0], t_f, duration)):
                    est_t = math.inf
            except ParameterError:
                est_t = math.inf
            if est_f + est_t > STEP_TOL and est_t > 0.5 * STEP_TOL:
                t_f = min(duration, man.end + 2 * (t_f - man.end) + window)
                if hf >= h:
                    hf = h / 2
                cand, coarse, full = attempt(man, z0, t_f, h, hf, t_f, True), None, None
                continue
        if est_f <= 0.75 * STEP_TOL and est_f + est_t <= STEP_TOL:
            if full is None:
                full = integrate(man, z0, duration, h, hf, t_f)
            if t_f < duration - 1e-9 and missed(full[0], t_f, duration):
                # a switch of the free vibration at h that its first periods did not show: fine to the end
                t_f = duration
                hf = min(hf, h / 2)
                cand, coarse, full = attempt(man, z0, t_f, h, hf, t_f, True), None, None
                continue
            break
        if hf <= MIN_MOVE_STEP * (1 + 1e-9):
            if cand is None:
                raise diverged[-1]
            raise ParameterError("max_step", f"the default step cannot resolve this manoeuvre (estimated error "
                                 f"{100 * (est_f + est_t):.2g} % of the peak tip deflection at a {1e3 * hf:.3g} ms "
                                 "step): " + ("the free vibration after it gains energy from the cables' "
                                 "compression (P G q is not a potential force), and the step's error with it; "
                                 "give damping, or a max_step to run it anyway, or leave the compression out "
                                 "(axial_softening off)" if grows else "the cables' compression "
                                 "is near the link's buckling load; give a max_step to run it anyway, or a slower "
                                 "or smaller manoeuvre"))
        j = 1 if not math.isfinite(est_f) else max(1, math.ceil(0.5 * math.log2(est_f / (0.75 * STEP_TOL))))
        hn = max(hf / 2 ** j, MIN_MOVE_STEP)
        prev = cand
        cand, full = attempt(man, z0, t_f, h, hn, t_f, True), None
        coarse = prev if abs(2 * hn - hf) < 1e-12 else None
        hf = hn
    if full is None:
        full = integrate(man, z0, duration, h, hf, t_f)
    gain = gain_first if full is first else held_energy_gain(model, full[0], man.end)
    return hf, t_f, full[0], full[1], est_f + est_t, gain


#: the finest step the default step choice goes down to with the hub held throughout (h / 2^7)
MIN_HOLD_STEP = DEFAULT_STEP / 128


def choose_hold_step(model, duration, h, integrate):
    """The default step of a run with the hub held throughout: h / 2^j for all of it, by step doubling.

    The run is a free vibration from an initial deflection (``initial_tip``, ``q0``, :func:`.backbone`).
    :func:`choose_steps` refines only the hub motion and extrapolates the error of the free vibration
    after it from its first periods; with the hub held there is no motion, and the error of a free
    vibration through the cables' switches (the remainder's kinks, one cable slack each half cycle
    with T0 > 0) and the compression's work (``P G q``: not a potential force, it can feed the motion
    energy every cycle, a flutter that the step's error can speed up or slow down) grows over the run.
    So the whole run at the step is compared with the whole run at twice it (:func:`step_error`: the
    tip deflection at the coarse run's records and the free vibration's amplitude bound at the end,
    over 3) and the step halved (4^j >= estimate / tolerance, second order) until the estimate is at
    most ``STEP_TOL`` of the peak |v(L)|; the difference's amplitude bound is taken at every record
    (``envelope``). A run whose records show a switch its integrator missed (:func:`excursion_times`)
    is too coarse whatever the estimate. Measured before this check (20 ms throughout, against 0.25 ms):
    T0 = 0.3 N, 4 modes, 2 mm, zeta 0: 39 % of the peak off within 1 s; 3 mm (:func:`.backbone`'s
    case): diverged at 2.6 s instead of 1.05 s; 120 holds and manoeuvres
    (tests/solver/test_simulation_growth.py): up to 108 %, now at most 0.2 %.

    ``integrate(h, states_only) -> (records, events)`` runs the whole hold at step h; a run that
    diverges (``ParameterError``) has an infinite error estimate. Returns ``(h, records, events,
    estimate)``; a ParameterError naming ``max_step`` if even ``MIN_HOLD_STEP`` misses the tolerance,
    or the divergence itself if every step down to it diverges (then the model's motion grows without
    bound, a converged answer, not the step's).
    """
    diverged = []

    def attempt(step, states_only):
        try:
            return integrate(step, states_only)
        except ParameterError as exc:
            diverged.append(exc)
            return None

    hh = h
    fine, coarse = attempt(hh, False), attempt(2 * hh, True)
    while True:
        peak = peak_tip(model, fine[0], 0.0, duration) if fine is not None else math.inf
        if peak <= 0.0:
            est = 0.0
            break
        est = math.inf if fine is None or coarse is None else step_error(model, fine[0], coarse[0], 0.0,
                                                                         duration, envelope=True) / peak
        if math.isfinite(est) and excursion_times(model, fine[0]).size:
            est = math.inf                  # a switch the step misses (and twice it as well): finer
        if est <= STEP_TOL:
            break
        if hh <= MIN_HOLD_STEP * (1 + 1e-9):
            if fine is None:
                raise diverged[-1]
            raise ParameterError("max_step", f"the default step cannot resolve this free vibration (estimated "
                                 f"error {100 * est:.2g} % of the peak tip deflection at a {1e3 * hh:.3g} ms step): "
                                 "the cables' switches and compression make it too stiff for the step doubling; "
                                 "give a max_step to run it anyway (its error is then not estimated), or a "
                                 "smaller deflection")
        j = 1 if not math.isfinite(est) else max(1, math.ceil(0.5 * math.log2(est / STEP_TOL)))
        hn = max(hh / 2 ** j, MIN_HOLD_STEP)
        prev = fine
        fine = attempt(hn, False)
        coarse = prev if abs(2 * hn - hh) < 1e-12 else attempt(2 * hn, True)
        hh = hn
    return hh, fine[0], fine[1], est


def excursion_times(model, rec):
    """Start times [s] of the steps of a run's records with a taut/slack excursion their integrator did not
    locate (:func:`.events.hermite_excursions` of each cable's tension before clipping, its values and
    rates at the records; the tip at (L, v(L)), or foreshortened). Step doubling is blind to them when
    the run at twice the step misses the same excursion (measured: T0 = 1 N, 4 modes, zeta 0, the paper's
    manoeuvre: cable 2 slack from 0.202 to 0.221 s, located at 10 ms and below, missed at 20 and 40 ms,
    whose runs agree: estimate 0.05-0.07 %, error 0.37 % of the peak)."""
    t, Z = record_states(model, rec)
    if not model.cables or t.size < 2:
        return np.empty(0)
    n = model.n
    q, qd = Z[:, :n], Z[:, n:]
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    yd = qd @ model.a
    xd = -np.sum((q @ model.G) * qd, axis=1) if model.foreshortening else 0.0
    k, D = model.rig.k, model.rig.D
    dts = np.diff(t)
    g = np.stack([g1, g2])
    gd = k * (x * xd + np.stack([y - D, y + D]) * yd) / np.stack([l1, l2])
    # a step cut at a switch ends on g = 0 (to rounding): not an excursion
    ag = np.abs(g)
    tiny = 1e-9 * max(float(np.max(ag)), 1e-300)
    clear = (ag[:, :-1] > tiny) & (ag[:, 1:] > tiny) & (dts > 0)
    found = clear & hermite_excursions(g[:, :-1], g[:, 1:], gd[:, :-1], gd[:, 1:], dts)
    return t[:-1][found.any(axis=0)]
