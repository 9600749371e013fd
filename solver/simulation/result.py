"""What :func:`~cablelink.solver.simulation.simulate` answers: the records, the CSV and JSON of docs/conventions.md.

``tip_m`` is the tip deflection v(L, t) [m] in the rotating frame, ``d_rtp_m`` the payload centre's
distance from its rigid-link place (signed as v(L)), ``tension1_N`` the cable anchored at (0, +D),
``axial_load_N`` the cables' compression P of the link (:mod:`.cables`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..parameters import Rig
from .validity import SMALL_DEFLECTION_LIMIT, small_deflection_exceeded

if TYPE_CHECKING:
    from .model import ModalModel

#: the CSV's columns (docs/conventions.md, ``cablelink simulate --csv``)
def csv_text(header, rows) -> str:
    """A CSV of the project's output files (docs/conventions.md): a header line, then numbers to 10
    significant digits (``%.10g``), one row per line."""
    lines = [",".join(header)]
    lines += [",".join(f"{v:.10g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def small_deflection_check(rig: Rig, tip_m) -> dict:
    """Whether a run stays in the small-deflection range (:mod:`.validity`): ``limit_m`` =
    SMALL_DEFLECTION_LIMIT x L [m], ``peak_tip_m`` the largest |v(L, t)| [m], ``within`` (bool)."""
    peak = float(np.max(np.abs(tip_m))) if np.size(tip_m) else 0.0
    return {"limit_m": SMALL_DEFLECTION_LIMIT * rig.L, "peak_tip_m": peak,
            "within": not small_deflection_exceeded(peak, rig.L)}


def small_deflection_hint(check: dict) -> dict | None:
    """The hint of a run beyond :func:`small_deflection_check`'s range (None within it): ``id``, ``cause``
    and ``what_to_do``, one sentence each (docs/conventions.md, "Hints and refusals")."""
    if check["within"]:
        return None
    pct = 100 * SMALL_DEFLECTION_LIMIT
    return {"id": "beyond_small_deflection",
            "cause": f"The tip deflects by up to {check['peak_tip_m']:.3g} m, more than {pct:.0f} % of the link's "
                     f"length ({check['limit_m']:.3g} m): the model assumes small deflections, so these numbers "
                     "do not describe the real motion.",
            "what_to_do": "Stiffen the rig (cables on, a larger k or EI), lighten the payload, or move the hub "
                          "more gently (a longer or smaller manoeuvre)."}


CSV_COLUMNS = ("time_s", "theta_rad", "tip_m", "d_rtp_m", "tension1_N", "tension2_N")


@dataclass
class SimulationResult:
    """Outputs of :func:`~cablelink.solver.simulation.simulate` (SI units; ``tip_m`` in the rotating frame)."""

    rig: Rig
    options: dict
    time_s: np.ndarray
    theta_rad: np.ndarray
    tip_m: np.ndarray
    d_rtp_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    axial_load_N: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    frames: dict
    modal_frequencies_hz: np.ndarray
    events: list = field(default_factory=list)
    steps: int = 0
    #: the modal model the run integrated (always given: :meth:`energy_J`, the shaper's residuals read it)
    model: ModalModel = field(kw_only=True)

    @property
    def energy_J(self) -> np.ndarray:
        """Link + payload + cables energy [J] at the output samples (rotating frame)."""
        e = self.__dict__.get("_energy")
        if e is None:
            e = self.__dict__["_energy"] = self.model.energy(self.q, self.qd)
        return e

    def to_csv_rows(self):
        """Header and rows of the CSV of docs/conventions.md."""
        cols = [self.time_s, self.theta_rad, self.tip_m, self.d_rtp_m, self.tension1_N, self.tension2_N]
        return list(CSV_COLUMNS), np.column_stack(cols)

    def to_csv(self) -> str:
        return csv_text(*self.to_csv_rows())

    def summary(self) -> dict:
        man_end = self.options.get("manoeuvre", {}).get("end", 0.0)
        free = self.time_s >= man_end
        f_free = free_vibration_frequency(self.time_s[free], self.tip_m[free])
        return {
            "peak_tip_m": float(np.max(np.abs(self.tip_m))) if self.tip_m.size else 0.0,
            "peak_d_rtp_m": float(np.max(np.abs(self.d_rtp_m))) if self.d_rtp_m.size else 0.0,
            "peak_tension1_N": float(np.max(self.tension1_N)) if self.tip_m.size else 0.0,
            "peak_tension2_N": float(np.max(self.tension2_N)) if self.tip_m.size else 0.0,
            "free_vibration_hz": f_free,
            "modal_frequencies_hz": self.modal_frequencies_hz.tolist(),
            "switch_events": len(self.events),
            "steps": self.steps,
            "small_deflection": small_deflection_check(self.rig, self.tip_m),
        }

    def hints(self) -> list[dict]:
        """What a reader of this run should know (docs/conventions.md, "Hints and refusals"): cables that do
        nothing (simulated as cables off), a deflection beyond the small-deflection range."""
        found = [self.options.get("cables_inert"), small_deflection_hint(small_deflection_check(self.rig, self.tip_m))]
        return [h for h in found if h]

    def to_json(self, *, frames: bool = True) -> dict:
        out = {
            "params": self.rig.to_dict(),
            "options": self.options,
            "summary": self.summary(),
            "columns": list(CSV_COLUMNS),
            "time_s": self.time_s.tolist(),
            "theta_rad": self.theta_rad.tolist(),
            "tip_m": self.tip_m.tolist(),
            "d_rtp_m": self.d_rtp_m.tolist(),
            "tension1_N": self.tension1_N.tolist(),
            "tension2_N": self.tension2_N.tolist(),
            "axial_load_N": self.axial_load_N.tolist(),
        }
        hints = self.hints()
        if hints:                     # the key only when there is a hint (docs/conventions.md, "Hints and refusals")
            out["hints"] = hints
        if frames:
            out["frames"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.frames.items()}
        return out

    def to_json_text(self, **kw) -> str:
        return json.dumps(self.to_json(**kw), allow_nan=False)


def free_vibration_frequency(t, y) -> float | None:
    """Dominant frequency [Hz] of a record: Hann-windowed, zero-padded FFT peak, parabolic interpolation."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if t.size < 16:
        return None
    y = y - np.mean(y)
    if not np.any(y):
        return None
    w = np.hanning(y.size)
    nfft = 1 << int(np.ceil(np.log2(16 * y.size)))
    A = np.abs(np.fft.rfft(y * w, nfft))
    i = int(np.argmax(A[1:-1])) + 1
    a, b, c = np.log(A[i - 1:i + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    dt = (t[-1] - t[0]) / (t.size - 1)
    return float((i + shift) / (nfft * dt))

