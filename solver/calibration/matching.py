r"""Matching of measured components to the model's modes: one-to-one, or unmatched beyond a factor 1.5.

For every record the structural components (identified from its samples by
:func:`solver.identification.identify`, or listed in the manifest) are
assigned one-to-one to the declared model's modes, minimising the sum of
``|ln(f_measured/f_model)|``; a component may instead stay **unmatched** at
the cost :data:`MATCH_TOL` = ln 1.5 (a dummy column per component), so no
component is matched to a model mode more than a factor 1.5 away. Unmatched
components are decided at the declared model, left out of every fit and
listed as "not explained by the model" (``model_hz`` null, the record's
``unmatched_hz``). Why 1.5: the declared model must still be matched where it
is far off (the largest declared-model error of the generated sets is 38 %,
cables 0.4 times as stiff as declared; the paper's experiment 19.4 %), and
a component a factor 1.5 from every model mode is no bending mode of it (the
model's modes 1-6 are more than a factor 1.6 apart: 1.04, 3.12, 13.1, 32.2,
60.1, 98 Hz for Table 1). Model modes are never demanded: a mode a record
did not identify (outside its band, ``record_band``, or too weak) costs
nothing; the matching is redone at each candidate's solution among the
matched components (:func:`match_all`, no tolerance). The error of a mode is
``100 (model - measured)/measured``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["MATCH_TOL", "match_modes", "match_all"]

#: a component stays unmatched when no model mode is within a factor exp(MATCH_TOL) (justified above)
MATCH_TOL = math.log(1.5)


def match_modes(measured: np.ndarray, model: np.ndarray, tol: float | None = None) -> np.ndarray:
    """Index of the model mode matched to each measured mode (one-to-one); -1 when unmatched.

    The assignment minimises the sum of ``|ln(f_measured/f_model)|``. With
    ``tol`` each measured mode may instead stay unmatched at the cost ``tol``
    (a dummy column per measured mode), so no component is matched to a
    model mode more than a factor ``exp(tol)`` away; without it every
    measured mode is matched (needs ``model.size >= measured.size``).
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
