"""Input shaping designed from the model: ZV, ZVD, EI and multi-mode shapers (issue 12).

A shaper is a sequence of impulses ``A_j delta(t - t_j)`` (``t_1 = 0``, ``sum A_j = 1``, all
``A_j > 0``); the shaped hub command is the chosen profile convolved with it,

    theta_s(t) = sum_j A_j theta(t - t_j),                                             (S1)

so a smooth profile stays smooth (each term is the profile, shifted and scaled; a quintic stays a
piecewise quintic with continuous theta, theta', theta'') and ends at the same angle, ``t_N``
later: ``t_N`` is the time penalty.

Modules, one part of the design each (each module's docstring has its equations and their sources):

==============  ======================================================================
``impulses``    (S2) the residual vibration; ZV, ZVD, EI (S3-S5), their convolution (S6), :class:`Shaper`
``shaped``      :class:`ShapedManoeuvre`: a profile convolved with a shaper (S1)
``comparison``  :func:`residual`, :func:`compare`, :func:`sensitivity`, :func:`shortest_move`
``study``       :func:`study` and its CSV (:func:`sensitivity_rows`)
==============  ======================================================================
"""
from __future__ import annotations

from .comparison import Comparison, check_fits, compare, residual, sensitivity, shortest_move
from .impulses import (DEFAULT_DELTAS, DEFAULT_EI_TOLERANCE, MAX_SHAPER_MODES, SHAPERS, Shaper, check_shaper_modes,
                       check_tolerance, convolve, design_shaper, mode_shaper, percentage_vibration)
from .shaped import ShapedManoeuvre
from .study import sensitivity_columns, sensitivity_rows, study

__all__ = ["SHAPERS", "DEFAULT_EI_TOLERANCE", "MAX_SHAPER_MODES", "Shaper", "ShapedManoeuvre", "mode_shaper",
           "convolve", "design_shaper", "percentage_vibration", "residual", "compare", "Comparison",
           "sensitivity", "shortest_move", "DEFAULT_DELTAS",
           # the commands' and the API's helpers
           "check_tolerance", "check_shaper_modes", "check_fits", "study", "sensitivity_columns", "sensitivity_rows"]
