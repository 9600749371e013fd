"""The step schedule: which step is taken from a time t, and which times no step straddles.

Steps stay on a fixed grid ``j h`` (default h = 20 ms) and never straddle the start or end of the
hub motion, the end of the run, nor a shaped command's ``breakpoints`` (where its forcing changes
polynomial: :mod:`cablelink.solver.shaping`). From the start of the motion to ``t_fine`` the step is
``h_move = h/2^j`` (the default step choice, :mod:`.step_choice`), on its own grid ``j h_move``, a
refinement of the grid of h. A step cut by a switch is followed by the remainder step back to the grid.
"""
from __future__ import annotations

import math

from ..manoeuvre import HubMotion

#: the default integration step [s]
DEFAULT_STEP = 0.02


def step_phases(man: HubMotion, t_end: float, h: float, h_move: float | None, t_fine: float | None):
    """``(h_move, t_fine, boundaries)``: the motion's step (default h) until ``t_fine`` (default the
    end of the motion), and the times no step straddles (start and end of the motion, t_fine, t_end,
    and a shaped command's ``breakpoints``, where its forcing changes polynomial: solver.shaping)."""
    h_move = h if h_move is None else h_move
    t_fine = man.end if t_fine is None else t_fine
    inner = getattr(man, "breakpoints", ())
    boundaries = sorted({b for b in (man.start, man.end, t_fine, *inner) if 0.0 < b < t_end} | {t_end})
    return h_move, t_fine, boundaries


def next_step(man: HubMotion, t: float, boundary: float, h: float, h_move: float, t_fine: float):
    """``(hs, tau)``: the step of the phase at ``t`` and the step taken from ``t``. Steps stay on the
    phase's global grid j hs (an event's remainder step ends on it) and end at ``boundary`` when it
    comes first (passed within 1e-12 as the boundaries are)."""
    hs = h_move if (man.moving and man.start <= t < t_fine - 1e-12) else h
    grid_next = hs * math.floor(t / hs + 1e-7) + hs
    tau = min(hs, boundary - t, grid_next - t)
    if boundary - (t + tau) < 1e-9:
        tau = boundary - t
    if abs(tau - hs) < 1e-12:
        tau = hs
    return hs, tau
