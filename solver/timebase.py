r"""The time axis of a record as instruments write it: a fitted uniform step, its jitter.

A data logger prints its time column rounded (to 1 us at 1651.6 Hz the steps
read 605 and 606 us); a microcontroller stamps each sample with a clock read in
a loop whose period wanders by a few per cent. Neither is "unevenly spaced" in
the sense that matters: the samples lie close to a uniform grid

.. math:: t_i \approx t_0 + i\,\Delta t ,\qquad i = 0 \dots N-1,

and :math:`t_0, \Delta t` follow by linear least squares on the index (closed
form, eq. TB-1):

.. math:: \Delta t = \frac{\sum (i - \bar i)(t_i - \bar t)}{\sum (i - \bar i)^2},
          \qquad t_0 = \bar t - \Delta t\, \bar i .

The median of the steps would be 605 or 606 us, a bias of 0.08 % that goes
straight into every frequency; the least-squares step over N samples is
uncertain by about ``r / sqrt(N^3/12)`` for a jitter of rms ``r``.

What is *refused*: a step that is not positive (a reversal or a repeated
stamp), a step longer than :data:`MAX_STEP_RATIO` fitted steps (a gap: lost
samples), or any other step off the fitted one by more than
:data:`MAX_STEP_DEVIATION` (a stamp that is not "small and random" jitter).
The test is on the steps, not on the distance to the grid: a loop-timed
clock's stamps wander from the grid like a random walk (``sqrt(i)`` times the
step jitter) while every step stays close to ``dt``; the samples are then
read at the grid by interpolation (:func:`uniform_samples`). The caller turns
the index into a file line.

**Missed samples** (:func:`fill_gaps`, called by the record readers before
the test above): a loop-timed clock that misses its turn leaves a step of
two (rarely three) periods. A step of ``m`` median steps (``m >= 2``, the
step above :data:`MAX_STEP_RATIO` of them) gets ``m - 1`` stamps spread
evenly across it and values from the cubic spline through the recorded
samples. Why this is harmless for identification up to the band edge: at
the middle of a two-step gap the spline's response to ``e^{i omega t}`` is
a *real* factor ``H(f)`` (the spline is symmetric about the gap; ``H`` =
0.99998, 0.9993, 0.989, 0.83, 0.58 at f/fs = 0.02, 0.05, 0.1, 0.2, 0.25,
computed with scipy's not-a-knot spline), so a filled share ``p`` of the
samples scales a mode by ``1 + p (H - 1)`` on average, with no phase and no
change in time: frequency and damping are unbiased, the amplitude is
biased by at most ``p |H - 1|``; the rest, ``p |H - 1|^2`` of the mode's
power, is spread over the band as noise (near the band edge, 0.45 fs,
``|H - 1|`` reaches 3: with the 1.25 % of a Pi's loop clock that is noise
at -9.5 dB under the highest modes, counted in their standard errors).
Longer gaps (more than :data:`MAX_FILL_MISSING` samples) or more than
:data:`MAX_FILL_SHARE` of the samples filled are refused with the line.

**Drift and jitter** are reported apart: the *drift* is the slow change of
the clock's rate over the record, ``drift_ppm`` (the step's change from the
first to the last sample by a quadratic fit of the stamps, in ppm of the
step) and the stamps' wander from the uniform grid (``jitter_rms_s``,
``jitter_max_s``: the distance to the grid, which grows like a random walk
for a loop-timed clock and is drift, not jitter); the *jitter* is the
step-to-step scatter, ``step_rms_pct`` (rms of ``t_{i+1} - t_i - dt`` in % of
``dt``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TimeBase", "fit_time_base", "check_time_base", "uniform_samples", "MAX_STEP_DEVIATION",
           "MAX_STEP_RATIO", "fill_gaps", "MAX_FILL_MISSING", "MAX_FILL_SHARE"]

#: largest accepted |step - dt| / dt: a 3.6 % rms stamp jitter makes steps up to ~22 % off over 41 000 samples
MAX_STEP_DEVIATION = 0.3
#: a step longer than this many fitted steps is a gap (a lost sample gives 2)
MAX_STEP_RATIO = 1.6
#: most samples one gap may miss and still be filled (a loop-timed clock misses one, rarely two)
MAX_FILL_MISSING = 3
#: largest share of a record's samples that may be filled (the bias bound p |H - 1| stays below 5 %)
MAX_FILL_SHARE = 0.05
#: relative rms deviation below which the stamps are taken as exactly uniform (float rounding of printed times)
_EXACT = 1e-9


@dataclass(frozen=True)
class TimeBase:
    """A fitted uniform time axis (eq. TB-1) and the stamps' deviations from it.

    Attributes
    ----------
    t0_s, step_s : float
        Start and step of the grid [s].
    step_se_s : float
        Standard error of the step [s] (from the residuals' rms).
    jitter_rms_s, jitter_max_s : float
        RMS and largest |t_i - (t0 + i dt)| [s].
    n_samples : int
    step_rms_pct, step_max_pct : float
        RMS and largest |t_{i+1} - t_i - dt| in % of dt (the step jitter).
    """

    t0_s: float
    step_s: float
    step_se_s: float
    jitter_rms_s: float
    jitter_max_s: float
    n_samples: int
    step_rms_pct: float = 0.0
    step_max_pct: float = 0.0
    drift_ppm: float = 0.0

    @property
    def jitter_rms_pct(self) -> float:
        return 100.0 * self.jitter_rms_s / self.step_s

    @property
    def jitter_max_pct(self) -> float:
        return 100.0 * self.jitter_max_s / self.step_s

    @property
    def is_uniform(self) -> bool:
        """True when the stamps are the grid up to float rounding (no resampling needed)."""
        return self.jitter_max_s <= _EXACT * self.step_s * max(self.n_samples, 1)

    def grid(self) -> np.ndarray:
        return self.t0_s + self.step_s * np.arange(self.n_samples)

    def to_json(self) -> dict:
        return {"t0_s": self.t0_s, "step_s": self.step_s, "step_se_s": self.step_se_s, "fs_hz": 1.0 / self.step_s,
                "jitter_rms_us": 1e6 * self.jitter_rms_s, "jitter_max_us": 1e6 * self.jitter_max_s,
                "jitter_rms_pct": self.jitter_rms_pct, "jitter_max_pct": self.jitter_max_pct,
                "step_rms_pct": self.step_rms_pct, "step_max_pct": self.step_max_pct, "drift_ppm": self.drift_ppm,
                "wander_max_steps": self.jitter_max_s / self.step_s if self.step_s > 0 else None}


def fit_time_base(t) -> TimeBase:
    """Least-squares ``t0`` and ``dt`` of time stamps ``t`` (eq. TB-1), with the jitter."""
    t = np.asarray(t, float)
    n = t.size
    i = np.arange(n, dtype=float)
    ibar = (n - 1) / 2.0
    # origin at the first stamp: keeps the sums well conditioned for large absolute times
    tr = t - t[0]
    tbar = float(tr.mean())
    sii = float(n * (n * n - 1) / 12.0)
    dt = float(((i - ibar) @ (tr - tbar)) / sii) if n > 1 else 0.0
    t0 = tbar - dt * ibar
    res = tr - (t0 + dt * i)
    rms = float(math.sqrt(np.mean(res**2))) if n else 0.0
    se = rms * math.sqrt(n / max(n - 2, 1)) / math.sqrt(sii) if n > 2 else math.inf
    dev = np.abs(np.diff(t) - dt) / dt if n > 1 and dt > 0 else np.zeros(1)
    drift = 0.0
    if n > 3 and dt > 0 and rms > _EXACT * dt * n:
        # the step's change over the record: t = a + b x + c x^2 on x = i/(n-1), step(x) = (b + 2 c x)/(n-1)
        c2 = float(np.polyfit(i / (n - 1), res, 2)[0])
        drift = 1e6 * 2 * c2 / (n - 1) / dt
    return TimeBase(t0_s=float(t[0] + t0), step_s=dt, step_se_s=se, jitter_rms_s=rms,
                    jitter_max_s=float(np.max(np.abs(res))) if n else 0.0, n_samples=n,
                    step_rms_pct=float(100 * math.sqrt(np.mean(dev**2))), step_max_pct=float(100 * dev.max()),
                    drift_ppm=drift)


def check_time_base(t, name: str = "time_s"):
    """``(TimeBase, None)`` for acceptable stamps, or ``(None, (index, reason))`` for the first bad one.

    ``index`` is the sample (0-based) the caller names by its file line; ``name`` is the time column's.
    """
    t = np.asarray(t, float)
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        return None, (int(bad[0]) + 1, f"{name} is not increasing")
    tb = fit_time_base(t)
    dt = tb.step_s
    gap = np.flatnonzero(steps > MAX_STEP_RATIO * dt)
    if gap.size:
        i = int(gap[0])
        return None, (i + 1, f"{name} is unevenly spaced: a gap (step {steps[i]:.6g} s, "
                             f"{steps[i] / dt:.2f} times the record's {dt:.6g} s)")
    off = np.flatnonzero(np.abs(steps - dt) > MAX_STEP_DEVIATION * dt)
    if off.size:
        i = int(off[0])
        return None, (i + 1, f"{name} is unevenly spaced (step {steps[i]:.6g} s, the record's is {dt:.6g} s: "
                             f"{100 * abs(steps[i] / dt - 1):.0f} % off, more than the "
                             f"{100 * MAX_STEP_DEVIATION:.0f} % a jitter may be)")
    return tb, None


def uniform_samples(t, y, tb: TimeBase | None = None):
    """``(t_grid, y_grid, tb)``: ``y`` read at the fitted grid ``t0 + i dt``.

    The stamps are taken as the true sample times (a microcontroller's clock
    read at each sample), so ``y`` is interpolated (cubic spline) from them to
    the grid. Exactly uniform stamps are returned as they are.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    tb = fit_time_base(t) if tb is None else tb
    if tb.is_uniform:
        return t, y, tb
    from scipy.interpolate import CubicSpline

    grid = tb.grid()
    # the grid's ends may fall a fraction of a step outside the stamps: clip, extrapolation is not needed
    grid_c = np.clip(grid, t[0], t[-1])
    return grid, CubicSpline(t, y)(grid_c), tb


def fill_gaps(t, y, name: str = "time_s"):
    """``(t, y, gaps, problem)``: a few missed samples filled (see the module's "Missed samples").

    ``gaps`` is ``{"count", "missing", "longest_missing", "share_pct", "method", "first_s"}`` (count 0: none);
    ``problem`` is None or ``(index, reason)`` for a gap too long to fill or too many filled samples, with the
    sample index the caller names by its line. Stamps that do not increase are left for
    :func:`check_time_base` to refuse.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    none = {"count": 0, "missing": 0, "longest_missing": 0, "share_pct": 0.0, "method": None, "first_s": []}
    steps = np.diff(t)
    if t.size < 4 or np.any(steps <= 0):
        return t, y, none, None
    dt = float(np.median(steps))
    missing = np.where(steps > MAX_STEP_RATIO * dt, np.maximum(np.rint(steps / dt).astype(int), 2) - 1, 0)
    at = np.flatnonzero(missing)
    if not at.size:
        return t, y, none, None
    longest = int(missing.max())
    if longest > MAX_FILL_MISSING:
        i = int(np.argmax(missing))
        return t, y, none, (i + 1, f"{name} has a gap of {longest} missed samples (step {steps[i]:.6g} s, "
                                   f"{steps[i] / dt:.2f} times the record's {dt:.6g} s), more than the "
                                   f"{MAX_FILL_MISSING} filled; set t_start or t_end to analyse one side of it")
    total = int(missing.sum())
    share = total / (t.size + total)
    if share > MAX_FILL_SHARE:
        return t, y, none, (int(at[0]) + 1, f"{name} misses {total} samples in {at.size} gaps ({100 * share:.3g} % "
                                            f"of the record, more than the {100 * MAX_FILL_SHARE:g} % filled)")
    from scipy.interpolate import CubicSpline

    new_t = np.concatenate([t[i] + steps[i] * np.arange(1, missing[i] + 1) / (missing[i] + 1) for i in at])
    spline = CubicSpline(t, y)
    tt = np.concatenate([t, new_t])
    yy = np.concatenate([y, spline(new_t)])
    order = np.argsort(tt, kind="stable")
    gaps = {"count": int(at.size), "missing": total, "longest_missing": longest, "share_pct": 100 * share,
            "method": "cubic spline through the recorded samples at evenly spread stamps",
            "first_s": [float(t[i]) for i in at[:5]]}
    return tt[order], yy[order], gaps, None
