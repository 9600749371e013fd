"""Measured records: the structural components of every record of a manifest, and the band they were sought in."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..parameters import ParameterError, Rig

__all__ = ["MeasuredRecord", "measured_records", "record_band"]


@dataclass
class MeasuredRecord:
    """One record's structural components (ascending) and what they came from."""

    name: str
    rig: Rig
    freqs: np.ndarray          # structural modes, ascending [Hz]
    se: np.ndarray             # their standard errors [Hz]
    zeta: np.ndarray           # damping ratios (NaN if unknown)
    material: str | None = None
    source: str = ""
    harmonics_hz: list = field(default_factory=list)
    identification: object = None
    time_s: np.ndarray | None = None
    tip_m: np.ndarray | None = None
    band_hz: tuple | None = None       # (fmin, fmax) the identification searched [Hz]
    interference_hz: list = field(default_factory=list)   # undamped lines flagged (mains hum), not modes
    reading: dict | None = None        # how the record file was read (solver.records.read_record)


def measured_records(manifest, progress: Callable | None = None) -> list[MeasuredRecord]:
    """Identify every record of a :class:`solver.records.Manifest` (frequency lists as given).

    A file record's ``quantity``, window (``t_start``, ``t_end``), band
    (``fmin``, ``fmax``) and ``max_modes`` go to the identification
    (:attr:`solver.records.Record.identify_options`).
    """
    from ..identification import identify
    from ..records import infer_material

    out = []
    n = len(manifest.records)
    for i, rec in enumerate(manifest.records):
        if progress:
            progress(f"identifying {rec.name}", i / max(n, 1) * 0.3)
        material = rec.material or infer_material(rec.rig)
        if rec.has_samples:
            sub = None
            if progress:
                def sub(stage, frac, i=i, name=rec.name):
                    progress(f"identifying {name}: {stage}", (i + frac) / max(n, 1) * 0.3)
            ident = identify(rec.time_s, rec.tip_m, label=rec.source, progress=sub, **rec.identify_options)
            if rec.quantity == "strain":        # identified as a displacement (same poles), amplitudes in strain
                ident = replace(ident, quantity="strain")
            modes = ident.structural
            if not modes:
                raise ParameterError(rec.source, "no mode found in the record (signal below the noise?)")
            out.append(MeasuredRecord(
                name=rec.name, rig=rec.rig, freqs=np.array([m.frequency_hz for m in modes]),
                se=np.array([max(m.frequency_se_hz, 1e-9 * m.frequency_hz) for m in modes]),
                zeta=np.array([m.damping_ratio for m in modes]), material=material, source=rec.source,
                harmonics_hz=[m.frequency_hz for m in ident.harmonics], identification=ident,
                time_s=rec.time_s, tip_m=rec.tip_m, band_hz=tuple(ident.band_hz),
                interference_hz=[m.frequency_hz for m in ident.interference], reading=rec.reading))
        else:
            f = np.array(rec.frequencies_hz, float)
            order = np.argsort(f)
            z = np.array(rec.damping_ratio, float)[order] if rec.damping_ratio else np.full(f.size, np.nan)
            out.append(MeasuredRecord(name=rec.name, rig=rec.rig, freqs=f[order],
                                      se=np.array(rec.frequencies_se_hz, float)[order], zeta=z,
                                      material=material, source=rec.source))
    return out


def record_band(rec) -> tuple[float, float]:
    """The band [Hz] in which a record's modes were sought: ``rec.band_hz`` (manifest ``fmin``/``fmax``),
    else the identification's default (0 to 0.45 fs, :func:`solver.identification.identify`), else all."""
    band = getattr(rec, "band_hz", None)
    if band is not None:
        return float(band[0]), float(band[1])
    ident = rec.identification
    if ident is not None:
        return 0.0, 0.45 * float(ident.fs)
    return 0.0, math.inf
