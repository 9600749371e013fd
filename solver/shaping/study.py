"""One shaping study, the answer of `cablelink shape` and of the REST shaping resource: the shapers
designed, compared, swept and the shortest moves; the CSV's columns."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..manoeuvre import Manoeuvre
from ..parameters import ParameterError, Rig
from ..simulation import DEFAULT_ZETA, ModalModel
from .comparison import check_fits, compare, sensitivity, shortest_move
from .impulses import (DEFAULT_DELTAS, DEFAULT_EI_TOLERANCE, SHAPERS, check_shaper_modes, check_tolerance,
                       design_shaper)
from .shaped import ShapedManoeuvre, base_profile


# ---------------------------------------------------------------------------------------- one study
#: the CSV of ``cablelink shape``: the design error, then per shaper its residual (envelope), peak and (S2)
def sensitivity_columns(kinds) -> list:
    return ["delta_pct"] + [f"{k}_{c}" for k in kinds for c in ("residual_pct", "peak_pct", "closed_form_pct")]


def study(rig: Rig, kinds=SHAPERS, modes: int = 1, *, tolerance: float | None = None,
          manoeuvre: Manoeuvre | None = None, zeta=DEFAULT_ZETA, sim_modes: int = 8, axial_softening: bool = True,
          duration: float = 6.0, fs: float = 200.0, deltas=DEFAULT_DELTAS, shortest_tolerance_m: float | None = None,
          max_step: float | None = None) -> dict:
    """The ``cablelink shape`` answer: each shaper's design, its shaped and the unshaped move through the
    simulator with their residuals, the robustness sweep, optionally the shortest moves; and the tip
    series of the runs (at ``fs``). JSON-ready (lists and floats)."""
    kinds = list(kinds)
    if not kinds:
        raise ParameterError("shaper", "give at least one shaper")
    for k in kinds:
        if k not in SHAPERS:
            raise ParameterError("shaper", f"unknown shaper {k!r} (known: {', '.join(SHAPERS)})")
    model = ModalModel(rig, sim_modes, zeta=zeta, axial_softening=axial_softening)
    modes = check_shaper_modes(modes, model.n)
    vtol = None if tolerance is None else check_tolerance(tolerance)
    base = base_profile(manoeuvre)
    z = model.zeta[:modes]
    designs = [design_shaper(rig, k, modes, zeta=z, tolerance=vtol) for k in kinds]
    for sh in designs:
        check_fits(ShapedManoeuvre(base, sh), duration)
    sim = dict(fs=fs, max_step=max_step, frame_fps=1.0, frame_points=2)
    entries = []
    series: dict[str, Any] = {}     # time_s: a list; per run: its theta_rad and tip_m lists
    for sh in designs:
        cmp = compare(rig, sh, manoeuvre=base, duration=duration, model=model, **sim)
        entry = cmp.to_dict()
        if shortest_tolerance_m is not None:
            entry["shortest_move"] = _brief(shortest_move(rig, shortest_tolerance_m, shaper=sh, manoeuvre=base,
                                                          model=model, max_step=max_step))
        entries.append(entry)
        series.setdefault("time_s", cmp.unshaped.time_s.tolist())
        series.setdefault("unshaped", {"theta_rad": cmp.unshaped.theta_rad.tolist(), "tip_m": cmp.unshaped.tip_m.tolist()})
        series[sh.kind] = {"theta_rad": cmp.shaped.theta_rad.tolist(), "tip_m": cmp.shaped.tip_m.tolist()}
    sens = {"delta_pct": (100 * np.asarray(deltas, float)).tolist(), "residual_pct": {}, "peak_pct": {},
            "closed_form_pct": {}}
    for k in kinds:
        s = sensitivity(rig, k, modes, deltas=deltas, zeta=z, tolerance=vtol, manoeuvre=base, model=model,
                        max_step=max_step)
        for key in ("residual_pct", "peak_pct", "closed_form_pct"):
            sens[key][k] = s[key]
        sens["window_s"] = s["window_s"]
    answer = {"params": rig.to_dict(),
              "options": {"modes": model.n, "zeta": model.zeta.tolist(), "axial_softening": model.axial_softening,
                          "manoeuvre": {**base.to_dict(), "end": base.end}, "duration": duration, "fs": fs,
                          "shaper_modes": modes, "max_step": max_step,
                          "shaper_tolerance_pct": 100 * (DEFAULT_EI_TOLERANCE if vtol is None else vtol)},
              "design_frequencies_hz": list(designs[0].frequencies_hz),
              "shapers": entries, "sensitivity": sens, "series": series}
    if shortest_tolerance_m is not None:
        answer["shortest_move_unshaped"] = _brief(shortest_move(rig, shortest_tolerance_m, manoeuvre=base, model=model,
                                                                max_step=max_step))
    return answer


def _brief(sm: dict) -> dict:
    """A shortest-move answer without its scan."""
    return {k: v for k, v in sm.items() if k not in ("move_times_s", "residual_m_scan")}


def sensitivity_rows(answer: dict):
    """Header and rows of the ``cablelink shape`` CSV from a :func:`study` answer."""
    sens = answer["sensitivity"]
    kinds = list(sens["residual_pct"])
    cols = [sens["delta_pct"]]
    for k in kinds:
        cols += [sens["residual_pct"][k], sens["peak_pct"][k], sens["closed_form_pct"][k]]
    return sensitivity_columns(kinds), np.column_stack(cols)
