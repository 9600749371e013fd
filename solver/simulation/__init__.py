"""Modal time simulator: the manoeuvre, free vibration, taut and slack cables (issue 3).

The link in its own modes (:mod:`.model`, the equations of motion from the paper's energies,
Eqs. 3-11, with the rotating-frame sign of the Euler-Lagrange equation; a link with located effects
in the segmented link's modes, issue 22), the two cables as they are
(:mod:`.cables`: ``T_i = max(0, T0 + k (l_i - l0))``, the compression ``P = sum T_i L/l_i``), integrated
by exponential time differencing of second order in the eigenbasis of each regime of taut cables
(:mod:`.regimes`, :mod:`.etd`, :mod:`.fast`) with located taut/slack switches (:mod:`.events`).

Modules, one object or algorithm each:

=================  ==========================================================================
``run``            :func:`simulate`: checks, model, integrator, outputs, frames; scenario_settings
``model``          :class:`ModalModel`: the modal quantities of a rig, the equations of motion
``damping``        ``DEFAULT_ZETA`` (Fig. 8's decay), the damping ratios' check
``cables``         the cable law, the pull on the tip, the compression, the linearised spring
``regimes``        the linear part for each number of taut cables, in its eigenbasis
``propagators``    a regime's real-coordinate propagators (fused regular step, kink, dense kernels)
``phi``            the phi functions of exponential integrators
``schedule``       the step grid and the times no step straddles
``step_choice``    the default step choice by step doubling
``events``         switching functions' roots (cubic Hermite), the states after a switch
``etd``            the general integrator (ETD2RK in the complex eigenbasis; foreshortening)
``fast``           the fast integrator (the same in real coordinates, tip at (L, v(L)))
``dense``          dense output of either integrator's records
``torque``         the torque drive (theta a degree of freedom, LSODA)
``result``         :class:`SimulationResult`, the CSV columns, the free vibration's frequency
``backbone``       :func:`backbone`: frequency against amplitude
``validity``       the small-deflection limit (``SMALL_DEFLECTION_LIMIT``, 10 % of L)
``products``       a matrix product kept on one BLAS thread, a small cache
=================  ==========================================================================
"""
from __future__ import annotations

from .backbone import backbone
from .damping import DEFAULT_ZETA
from .model import ModalModel
from .result import CSV_COLUMNS, SimulationResult, free_vibration_frequency
from .run import scenario_settings, simulate
from .validity import SMALL_DEFLECTION_LIMIT, small_deflection_exceeded

__all__ = ["simulate", "SimulationResult", "ModalModel", "backbone", "CSV_COLUMNS", "DEFAULT_ZETA",
           "free_vibration_frequency", "scenario_settings", "SMALL_DEFLECTION_LIMIT",
           "small_deflection_exceeded"]
