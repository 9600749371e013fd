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
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TimeBase", "fit_time_base", "check_time_base", "uniform_samples", "MAX_STEP_DEVIATION",
           "MAX_STEP_RATIO"]

#: largest accepted |step - dt| / dt: a 3.6 % rms stamp jitter makes steps up to ~22 % off over 41 000 samples
MAX_STEP_DEVIATION = 0.3
#: a step longer than this many fitted steps is a gap (a lost sample gives 2)
MAX_STEP_RATIO = 1.6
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
                "step_rms_pct": self.step_rms_pct, "step_max_pct": self.step_max_pct}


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
    return TimeBase(t0_s=float(t[0] + t0), step_s=dt, step_se_s=se, jitter_rms_s=rms,
                    jitter_max_s=float(np.max(np.abs(res))) if n else 0.0, n_samples=n,
                    step_rms_pct=float(100 * math.sqrt(np.mean(dev**2))), step_max_pct=float(100 * dev.max()))


def check_time_base(t):
    """``(TimeBase, None)`` for acceptable stamps, or ``(None, (index, reason))`` for the first bad one.

    ``index`` is the sample (0-based) the caller names by its file line.
    """
    t = np.asarray(t, float)
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        return None, (int(bad[0]) + 1, "time_s is not increasing")
    tb = fit_time_base(t)
    dt = tb.step_s
    gap = np.flatnonzero(steps > MAX_STEP_RATIO * dt)
    if gap.size:
        i = int(gap[0])
        return None, (i + 1, f"time_s is unevenly spaced: a gap (step {steps[i]:.6g} s, "
                             f"{steps[i] / dt:.2f} times the record's {dt:.6g} s)")
    off = np.flatnonzero(np.abs(steps - dt) > MAX_STEP_DEVIATION * dt)
    if off.size:
        i = int(off[0])
        return None, (i + 1, f"time_s is unevenly spaced (step {steps[i]:.6g} s, the record's is {dt:.6g} s: "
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
