r"""The decision among candidates and the verdict: one significance rule, chi2 against the noise, the headline.

Decision
--------
Candidates are ranked by BIC (``chi^2 + p ln n``; AICc reported too). One
rule, :func:`significant`, serves both each candidate's ``significant``
flag and the decision: a fit is significantly better than a nested
reference when ``(chi2_ref - chi2)/s^2`` exceeds the chi2(p - p_ref) quantile
at ``1 - ALPHA/m``, with ``m`` **one** candidate count, the number of
candidates fitted (singles and pairs; Bonferroni, ALPHA = 0.01). The chosen
effect is the best eligible single by BIC if significant over ``none``; a fit
pinned at a bound of its range or outside the physical ranges
(:mod:`.plausibility`, ``implausible``) is listed, never chosen. Pairs
(:mod:`.pairs`) are tried only when the best single is not explained; the
best eligible pair replaces the choice when its BIC is lower and it is
significant over ``none`` and over the chosen single (when that single has
fewer parameters; a located single has as many, and the lower BIC decides).

Verdict
-------
The answer is **explained** when the chosen fit's chi2 is not above its
``1 - ALPHA`` quantile for ``n - p`` degrees of freedom (``goodness_of_fit``:
``chi2``, ``dof``, ``p_value``, ``floor_pct``), the residuals weighted with
the model-error floor (:mod:`.observations`); with ``none`` chosen that is
the declared model explaining the data. When it is not, ``effect`` is
``none`` (the declared model kept), the chosen effect appears only as the
``partial_explanation`` (significant but not the explanation), and the
``headline`` reads "not explained: the best candidate X leaves Y % rms, Z
times the noise" (``Z = sqrt(chi2/dof)``, :func:`noise_ratio`).
"""
from __future__ import annotations

import math

from .fit import Fit

__all__ = ["ALPHA", "chi2_dist", "significant", "goodness_of_fit", "explained", "noise_ratio", "choose",
           "describe", "headline"]

#: the significance level of every test of the calibration (Bonferroni-divided by the candidate count)
ALPHA = 0.01


def chi2_dist():
    """scipy.stats.chi2, imported when first needed (scipy.stats alone takes ~0.5 s to import)."""
    from scipy.stats import chi2

    return chi2


def significant(reference: Fit, fit: Fit, m: int) -> bool:
    """The one significance rule of the flag and of the decision.

    ``fit`` (p parameters) is significantly better than ``reference``
    (fewer parameters, nested) when ``(chi2_ref - chi2) / s^2`` exceeds the
    chi2(p - p_ref) quantile at ``1 - ALPHA/m``, ``m`` the number of
    candidates fitted (Bonferroni) and ``s^2 = max(1, chi2/(n - p))``.
    """
    dp = fit.p - reference.p
    if not fit.ok or dp <= 0 or not math.isfinite(fit.chi2):
        return False
    q = chi2_dist().ppf(1.0 - ALPHA / max(m, 1), dp)
    return (reference.chi2 - fit.chi2) / fit.s2 > q


def goodness_of_fit(fit: Fit, floor_pct: float) -> dict:
    """The answer's ``goodness_of_fit``: ``chi2``, ``dof`` = n - p, its ``p_value`` (None without a dof) and the
    model-error floor ``floor_pct`` [%] the residuals were weighted with."""
    dof = fit.dof
    p_value = float(chi2_dist().sf(fit.chi2, dof)) if dof > 0 and math.isfinite(fit.chi2) else None
    return {"chi2": fit.chi2, "dof": dof, "p_value": p_value, "floor_pct": floor_pct}


def explained(fit: Fit) -> bool:
    """Consistent with the noise: the chi2 of the fit is not above its (1 - ALPHA) quantile for n - p dof."""
    return fit.ok and fit.dof > 0 and math.isfinite(fit.chi2) and float(chi2_dist().sf(fit.chi2, fit.dof)) >= ALPHA


def noise_ratio(fit: Fit) -> float:
    """How many times the noise the residual is: sqrt(chi2/dof) (1 when consistent)."""
    return math.sqrt(fit.chi2 / max(fit.dof, 1))


def choose(none: Fit, ok: list[Fit], ok_pairs: list[Fit], m: int) -> Fit:
    """The chosen fit (``none`` when nothing is significant) from the singles ``ok`` and the pairs ``ok_pairs``,
    each ranked by BIC, ``m`` fits in all (the rule of the module's docstring)."""
    eligible = [f for f in ok if f.eligible]
    chosen = none
    if eligible and significant(none, eligible[0], m):
        chosen = eligible[0]
    eligible_pairs = [f for f in ok_pairs if f.eligible]
    if eligible_pairs:
        bp = eligible_pairs[0]
        # over a single with fewer parameters the pair must be significantly better; with as many (a located
        # single has two) the lower BIC is the lower chi2 and suffices
        beats_single = chosen is none or bp.p <= chosen.p or significant(chosen, bp, m)
        if bp.bic < chosen.bic and significant(none, bp, m) and beats_single:
            chosen = bp
    return chosen


def describe(fit: Fit) -> str:
    """``name (p = value, ...)``, or the name of a fit without parameters."""
    ps = ", ".join(f"{k} = {v:.4g}" for k, v in fit.phys.items())
    return f"{fit.name} ({ps})" if ps else fit.name


def headline(is_explained: bool, chosen: Fit, best: Fit, rms_best: float, floor: float,
             implausible: Fit | None = None) -> str:
    """The answer's one-line verdict (``explained: ...`` or ``not explained: ...``); ``implausible``, a candidate
    ranked above the reported one but outside the physical ranges (:mod:`.plausibility`), is named as such."""
    if is_explained:
        what = "the declared model" if chosen.name == "none" else describe(chosen)
        gof = goodness_of_fit(chosen, floor)
        text = (f"explained: {what} leaves {rms_best:.3g} % rms, consistent with the noise "
                f"(chi2 = {gof['chi2']:.3g} for {gof['dof']} dof, p = {gof['p_value']:.2g})")
    else:
        who = "the declared model" if best.name == "none" else f"the best candidate {describe(best)}"
        text = f"not explained: {who} leaves {rms_best:.3g} % rms, {noise_ratio(best):.3g} times the noise"
    if implausible is not None:
        text += f"; {describe(implausible)} fits as well or better but is implausible ({implausible.implausible})"
    return text
