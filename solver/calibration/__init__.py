"""Calibration: trace the residual of measured frequencies to the effect the model lacks, and say when nothing
explains it (issues 4, 11, 14).

Every record's structural components are matched to the declared model's
modes (:mod:`.matching`: in order, at the record's common ratio; a component
off that ratio by more than the others' spread, or a factor 1.5 from every
mode, stays unmatched, "not explained by the model"), weighted by its standard error and a
relative model-error floor (:mod:`.observations`). Each effect of the library
(:mod:`.effects`) is fitted to all records at once by weighted least squares
with the exact solver (:mod:`.least_squares`, :mod:`.fit`); the located ones
(a point mass, a hinge) are scanned along the link (:mod:`.located`). The
candidates are ranked by BIC, one significance rule decides, and the verdict
says whether the chosen fit is consistent with the noise (:mod:`.verdict`);
when one effect is not enough, pairs are tried (:mod:`.pairs`); when the data
cannot tell the best apart, :mod:`.next_measurement` says what would.

Modules, one object or algorithm each:

====================  ======================================================================
``run``               :func:`calibrate` (records to the answer), :func:`calibrate_manifest`
``measured``          :class:`MeasuredRecord`, :func:`measured_records` (identification), the band
``matching``          :func:`~.matching.assign` (order-preserving, common ratio, outliers), :func:`match_modes`
``observations``      the matched components and their weights; the model-error floor (its why)
``effects``           the effect library: parameters, ranges, starts, how each changes a Rig
``fit``               :class:`~.fit.Fit`: residuals, chi2, BIC/AICc, the uncertainty s^2 (J^T J)^-1
``least_squares``     an effect without a station: grid of starts, bounded least squares
``batch``             many points on the vectorised solver; Levenberg-Marquardt from many starts
``located``           the station scan, the chi2 profile, its minima, the mirror note
``candidate``         the fit of one candidate (dispatch to the three above)
``pairs``             two effects at once: which pairs, their starts, their fits
``plausibility``      physical ranges of the parameters: an implausible fit is listed, never chosen
``verdict``           the significance rule, the decision, ``explained``, the headline
``next_measurement``  :func:`measure_next`: what would separate the best candidates
``answer``            the JSON answer (docs/conventions.md), parameters under the conventions' names
====================  ======================================================================
"""
from __future__ import annotations

from .effects import EFFECT_NAMES, EFFECTS, Effect
from .matching import MATCH_TOL, match_modes
from .measured import MeasuredRecord, measured_records, record_band
from .next_measurement import measure_next
from .observations import DEFAULT_MODEL_FLOOR_PCT, check_model_floor
from .run import calibrate, calibrate_manifest
from .verdict import ALPHA, goodness_of_fit

__all__ = ["Effect", "EFFECTS", "EFFECT_NAMES", "MeasuredRecord", "calibrate", "calibrate_manifest",
           "measured_records", "match_modes", "ALPHA", "DEFAULT_MODEL_FLOOR_PCT", "MATCH_TOL", "check_model_floor",
           "goodness_of_fit", "measure_next", "record_band"]
