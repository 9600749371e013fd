"""A manifest's records and the manifest itself, as :func:`~.manifest.parse_manifest` answers them."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..identification import QUANTITIES
from ..parameters import Rig, paper_material
from ..timebase import TimeBase

__all__ = ["Record", "Manifest", "RECORD_QUANTITIES", "MAX_MODES_LIMIT", "DEFAULT_LIST_SE_PCT", "infer_material"]

#: default standard error of a ``frequencies_hz`` list [% of each value], the accuracy of an FFT peak pick
DEFAULT_LIST_SE_PCT = 0.5
#: what a record's samples may measure: the identification's quantities and ``strain`` (dimensionless, a gauge's
#: reading: the same poles as the displacement, amplitudes in strain, not tip metres)
RECORD_QUANTITIES = QUANTITIES + ("strain",)
#: largest ``max_modes`` a record may ask for
MAX_MODES_LIMIT = 40


@dataclass(frozen=True)
class Record:
    """One record of a manifest: its declared rig and either samples or frequencies."""

    name: str
    rig: Rig
    source: str                       # file name as written, or "frequencies_hz"
    time_s: np.ndarray | None = None
    tip_m: np.ndarray | None = None
    frequencies_hz: tuple | None = None
    frequencies_se_hz: tuple | None = None
    damping_ratio: tuple | None = None
    material: str | None = None
    index: int = 0
    quantity: str = "displacement"    # what the samples measure: displacement [m], velocity [m/s], acceleration [m/s^2]
    t_start: float | None = None      # analysis window [s] (None: the whole record, the tap found automatically)
    t_end: float | None = None
    fmin: float | None = None         # band of identification [Hz] (None: 0 and the band found in the spectrum)
    fmax: float | None = None
    max_modes: int | None = None      # most components kept (None: identification's default)
    clip_range: tuple[float, float] | None = None  # the instrument's rails in the signal's SI units (None: found)
    time_base: TimeBase | None = None  # the fitted uniform time axis and the stamps' jitter
    reading: dict | None = None        # how the file was read: columns, time unit, scale, gaps (read_record)

    @property
    def identify_options(self) -> dict:
        """Keyword arguments of :func:`solver.identification.identify` this record asks for (a strain record
        is identified as a displacement: a gauge's strain is a fixed combination of the modal coordinates, so
        its poles are theirs and its amplitudes stay strain)."""
        out: dict[str, object] = {"quantity": "displacement" if self.quantity == "strain" else self.quantity,
                                  "t_start": self.t_start, "t_end": self.t_end, "fmin": self.fmin, "fmax": self.fmax}
        if self.max_modes is not None:
            out["max_modes"] = self.max_modes
        if self.clip_range is not None:
            out["clip_range"] = self.clip_range
        return out

    @property
    def has_samples(self) -> bool:
        return self.time_s is not None


@dataclass(frozen=True)
class Manifest:
    path: Path | None
    title: str
    scenario: str | None
    records: tuple
    params: dict = field(default_factory=dict)
    model_floor_pct: float | None = None      # calibration's relative model-error floor [%] (issue 11)


def infer_material(rig: Rig) -> str | None:
    """The material of the paper's EI scaling (EI = 0.1775 E/207 GPa), if the rig follows it."""
    return paper_material(rig.EI)
