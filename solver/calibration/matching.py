r"""Matching of measured components to the model's modes: order-preserving, at the record's common ratio, with
components off that ratio by more than the spread of the others left unmatched.

At the declared model (:func:`assign`, called once per record by
:mod:`.observations`) every record's structural components (ascending, from
:func:`solver.identification.identify` or listed in the manifest) are
assigned to the model's modes (ascending) in three steps:

1. **Order-preserving assignment** (:func:`monotone_assignment`): a dynamic
   programme over (component, mode) that keeps the order, component ``i < i'``
   to modes ``j < j'``, and minimises ``sum |ln(f_i/F_j) - c|`` plus
   :data:`MATCH_TOL` = ln 1.5 per component left unmatched. ``c`` is the
   record's **common log ratio** (measured/model): the cost is the distance
   from it, not from 1, so a component is paired with the mode the others'
   ratio points to and never skips a mode for a farther one (measured modes
   all 20 % above the model: 687.7 Hz goes to the model's 573 Hz, not to 784 Hz
   nearer in plain log). Plain Hungarian (``linear_sum_assignment``) on
   ``|ln(f/F)|`` minimises the same sum and an optimum without crossings
   exists (the cost is convex in ``ln f - ln F``: uncrossing never costs), but
   it returns a crossing one in ties and knows no common ratio; the programme
   is monotone by construction. ``c`` is found by alternating the programme
   and the median of the matched log ratios (each step lowers the sum: the
   median minimises ``sum |d - c|``), from ``c = 0`` and from a grid of
   :data:`SHIFT_GRID` shifts in ``|c| <= ln 1.5``; the lowest sum wins (the
   start ``c = 0``, the declared model, on ties). The declared model must be within a
   factor 1.5 overall (as before: the largest declared-model error of the
   generated sets is 38 %, the paper's experiment 19.4 %; the model's modes
   1-6 are more than a factor 1.6 apart, 1.04, 3.12, 13.1, 32.2, 60.1, 98 Hz
   for Table 1, so a component a factor 1.5 from the ratio is no mode of it).
2. **Robust outlier rule**: with at least :data:`MIN_OTHERS` + 1 matched
   components, each matched component's log ratio ``d_i`` is compared with
   the *others'*: their median ``c_i`` and the MAD-based scale ``s_i =
   1.4826 median |d - c_i|`` (a normal standard deviation for a normal
   sample). It is left unmatched when ``|d_i - c_i| > max(OUTLIER_K s_i,
   OUTLIER_FLOOR)``; the worst such component first, then the assignment
   redone without it, until none is left. :data:`OUTLIER_K` = 5 (a 5-sigma
   rule: with 40 components a false rejection in a normal scatter has odds
   below 1e-4). :data:`OUTLIER_FLOOR` = 0.25 (28 %), the floor for few and
   agreeing modes: in the generated sets of the tests (every in-library
   effect, a taper, a weak band; :mod:`solver.synthetic`) a missing effect
   moves one mode off the others' median by at most 0.20 in log (a
   pretension raises mode 2 of a cable record 18.5 % while modes 1, 4 and 5
   stay within 4 %: 0.185; a taper 0.188), so these stay matched with a
   margin; a component 28 % off while the others agree (the issue's 118.6 Hz
   against 169 Hz, -30 %, the others within 1-3 %) is no mode of this model.
   The one effect of the library that moves one mode further is a payload
   inertia far from the declared one (``payload_inertia``, seed 21: the
   copper link's mode 2 without cables 33 % above the others' median, now
   unmatched with its reason; the cable records' fundamentals, 57 % above the
   model, were unmatched by the factor 1.5 before): the effect is found from
   the others (Jp to 0.04 %).
   With fewer than :data:`MIN_OTHERS` others (a record of one or two modes)
   there is no spread to compare with and step 1's tolerance alone decides.
3. The record's ``matching`` (:meth:`Assignment.to_json`): the common ratio
   (the matched components' median log ratio, and its ``exp``), the scale
   (MAD of all matched, the floor stated), the rule, and every unmatched
   component with its reason (``no model mode within a factor 1.5 of the
   common ratio`` or ``x % off the common ratio, the others within y``).

Unmatched components are decided at the declared model, left out of every
fit and listed as "not explained by the model" (``model_hz`` null, the
record's ``unmatched_hz``). Model modes are never demanded: a mode a record
did not identify (outside its band, ``record_band``, or too weak) costs
nothing; the matching is redone at each candidate's solution among the
matched components (:func:`match_all`, no tolerance, no shift: a candidate's
model is meant to agree with the data). The error of a mode is
``100 (model - measured)/measured``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MATCH_TOL", "OUTLIER_K", "OUTLIER_FLOOR", "MIN_OTHERS", "SHIFT_GRID", "match_modes", "match_all",
           "monotone_assignment", "assign", "Assignment"]

#: a component stays unmatched when no model mode is within a factor exp(MATCH_TOL) of the common ratio
MATCH_TOL = math.log(1.5)
#: a component is an outlier beyond OUTLIER_K MAD-based standard deviations of the others' log ratios ...
OUTLIER_K = 5.0
#: ... and beyond this floor in log ratio (0.25: 28 %), the floor for few and agreeing modes (justified above)
OUTLIER_FLOOR = 0.25
#: the outlier rule needs at least this many other matched components (a spread of one value is none)
MIN_OTHERS = 2
#: shifts c tried as starts of the common log ratio, evenly in [-MATCH_TOL, MATCH_TOL] (plus c = 0)
SHIFT_GRID = 41
#: the MAD's factor to a normal standard deviation (1 / Phi^-1(3/4))
_MAD_TO_SD = 1.4826


def match_modes(measured: np.ndarray, model: np.ndarray, tol: float | None = None) -> np.ndarray:
    """Index of the model mode matched to each measured mode (one-to-one); -1 when unmatched.

    The assignment minimises the sum of ``|ln(f_measured/f_model)|``. With
    ``tol`` each measured mode may instead stay unmatched at the cost ``tol``
    (a dummy column per measured mode), so no component is matched to a
    model mode more than a factor ``exp(tol)`` away; without it every
    measured mode is matched (needs ``model.size >= measured.size``). The
    candidates' re-matching (:func:`match_all`); the declared model's is
    :func:`assign`.
    """
    measured, model = np.asarray(measured, float), np.asarray(model, float)
    cost = np.abs(np.log(measured[:, None] / model[None, :]))
    if tol is not None:
        dummy = np.full((measured.size, measured.size), 1e9)
        np.fill_diagonal(dummy, tol)
        cost = np.hstack([cost, dummy])
    from scipy.optimize import linear_sum_assignment   # scipy imported when used: a fast command line

    rows, cols = linear_sum_assignment(cost)
    out = np.full(measured.size, -1, int)
    out[rows] = np.where(cols < model.size, cols, -1)
    return out


def match_all(recs, model) -> list[np.ndarray]:
    """Every record's matched components (:class:`.observations.Obs`) to its model modes ``model``, no tolerance."""
    return [match_modes(r.freqs, m) if r.freqs.size else np.zeros(0, int) for r, m in zip(recs, model)]


def monotone_assignment(log_ratio: np.ndarray, shift: float = 0.0, tol: float = MATCH_TOL,
                        allowed: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """The order-preserving assignment of components (rows) to model modes (columns) and its cost.

    ``log_ratio[i, j] = ln(f_i / F_j)`` (components and modes ascending).
    Minimises ``sum |log_ratio[i, j(i)] - shift|`` over strictly increasing
    ``j(i)`` plus ``tol`` per component left unmatched (``-1``); a pair
    farther than ``tol`` from ``shift`` is never made (leaving it unmatched
    costs less). ``allowed`` (bool per component) forces components
    unmatched. A dynamic programme, O(n m). Ties go to the earlier mode.
    """
    d = np.asarray(log_ratio, float)
    n, m = d.shape
    cost = np.abs(d - shift)
    cost[cost > tol] = np.inf
    if allowed is not None:
        cost[~np.asarray(allowed, bool)] = np.inf
    # best[i][j]: the least cost of components 0..i-1 with modes 0..j-1 available (plain floats: a fast loop)
    c = cost.tolist()
    best = [[tol * i] + [0.0] * m for i in range(n + 1)]
    choice = [[0] * (m + 1) for _ in range(n + 1)]      # 0: component unmatched, 1: mode skipped, 2: paired
    for i in range(1, n + 1):
        row, prev, ci = best[i], best[i - 1], c[i - 1]
        for j in range(1, m + 1):
            k, v = 0, prev[j] + tol
            if row[j - 1] < v:
                k, v = 1, row[j - 1]
            if prev[j - 1] + ci[j - 1] < v:
                k, v = 2, prev[j - 1] + ci[j - 1]
            row[j], choice[i][j] = v, k
    out = np.full(n, -1, int)
    i, j = n, m
    while i > 0:
        if j == 0 or choice[i][j] == 0:
            i -= 1
        elif choice[i][j] == 1:
            j -= 1
        else:
            out[i - 1] = j - 1
            i, j = i - 1, j - 1
    return out, float(best[n][m])


def _common_shift(d: np.ndarray, allowed: np.ndarray) -> tuple[np.ndarray, float]:
    """The assignment and the common log ratio ``c`` of least total cost (step 1 of the module's docstring)."""
    starts = np.concatenate([[0.0], np.linspace(-MATCH_TOL, MATCH_TOL, SHIFT_GRID)])
    best: tuple[float, float, np.ndarray] | None = None
    for c in starts:
        seen = set()
        for _ in range(20):
            j, total = monotone_assignment(d, c, allowed=allowed)
            matched = np.flatnonzero(j >= 0)
            c_new = float(np.median(d[matched, j[matched]])) if matched.size else c
            c_new = min(max(c_new, -MATCH_TOL), MATCH_TOL)
            key = (round(c_new, 12), tuple(j))
            if key in seen or c_new == c:
                break
            seen.add(key)
            c = c_new
        j, total = monotone_assignment(d, c, allowed=allowed)
        if best is None or total < best[0] - 1e-12:
            best = (total, c, j)
    assert best is not None
    return best[2], best[1]


@dataclass
class Assignment:
    """One record's matching at the declared model: the mode of each component (-1 unmatched), the common
    log ratio and the reasons of the unmatched (:func:`assign`)."""

    modes: np.ndarray                 # model mode index per component, -1 when unmatched
    shift: float                      # the matched components' median log ratio ln(f/F)
    scale: float | None               # the MAD-based standard deviation of the matched log ratios (None: < 2)
    reasons: dict = field(default_factory=dict)     # component index -> why it is unmatched

    def to_json(self, freqs, model) -> dict:
        """The record's ``matching`` of the answer (docs/conventions.md)."""
        unmatched = []
        for i in np.flatnonzero(self.modes < 0):
            near = int(np.argmin(np.abs(np.log(freqs[i] / model) - self.shift))) if len(model) else None
            unmatched.append({"frequency_hz": float(freqs[i]), "reason": self.reasons.get(int(i), ""),
                              "nearest_model_mode": None if near is None else near + 1,
                              "nearest_model_hz": None if near is None else float(model[near]),
                              "off_common_ratio_pct": None if near is None else
                              float(100.0 * (math.exp(math.log(freqs[i] / model[near]) - self.shift) - 1.0))})
        return {"method": "order-preserving assignment at the common ratio, outliers by the others' spread",
                "common_log_ratio": self.shift, "common_ratio": math.exp(self.shift),
                "scale_log": self.scale, "outlier_k": OUTLIER_K, "outlier_floor_log": OUTLIER_FLOOR,
                "min_others": MIN_OTHERS, "tolerance_log": MATCH_TOL, "unmatched": unmatched}


def _mad_sd(values: np.ndarray) -> tuple[float, float]:
    """Median and MAD-based standard deviation of ``values``."""
    med = float(np.median(values))
    return med, _MAD_TO_SD * float(np.median(np.abs(values - med)))


def assign(measured: np.ndarray, model: np.ndarray) -> Assignment:
    """The declared model's matching of one record (the three steps of the module's docstring).

    ``measured`` ascending [Hz]; ``model`` the model's modes, ascending [Hz].
    """
    f, F = np.asarray(measured, float), np.asarray(model, float)
    n = f.size
    if n == 0 or F.size == 0:
        return Assignment(np.full(n, -1, int), 0.0, None,
                          {i: "the model has no mode" for i in range(n)})
    d = np.log(f[:, None] / F[None, :])
    allowed = np.ones(n, bool)
    reasons: dict[int, str] = {}
    while True:
        j, c = _common_shift(d, allowed)
        matched = np.flatnonzero(j >= 0)
        ratios = d[matched, j[matched]]
        worst, worst_excess = -1, 0.0
        if matched.size >= MIN_OTHERS + 1:
            for k, i in enumerate(matched):
                others = np.delete(ratios, k)
                med, sd = _mad_sd(others)
                limit = max(OUTLIER_K * sd, OUTLIER_FLOOR)
                excess = abs(ratios[k] - med) / limit
                if excess > 1.0 and excess > worst_excess:
                    worst, worst_excess = int(i), excess
                    spread = float(np.max(np.abs(others - med)))
                    why = (f"{100 * (math.exp(ratios[k] - med) - 1):+.1f} % off the common ratio of the others "
                           f"(model mode {j[i] + 1} at {F[j[i]]:.5g} Hz; the other {others.size} within "
                           f"{100 * (math.exp(spread) - 1):.2g} %, limit {100 * (math.exp(limit) - 1):.2g} %)")
        if worst < 0:
            break
        allowed[worst] = False
        reasons[worst] = why
    for i in np.flatnonzero(j < 0):
        reasons.setdefault(int(i), f"no model mode within a factor {math.exp(MATCH_TOL):.3g} of the common ratio "
                                   f"that another component does not match better")
    scale = _mad_sd(ratios)[1] if ratios.size >= 2 else None
    return Assignment(j, float(np.median(ratios)) if ratios.size else 0.0, scale, reasons)
