"""A record file read: its format by suffix, its time axis checked, what was done said
(docs/conventions.md, "Reading records"); and the readers of the formats' old names."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..parameters import ParameterError
from .clock import checked_time_axis, time_unit_of
from .files import RECORD_SUFFIXES, TEXT_SUFFIXES, RawRecord, read_text
from .lvm import lvm_file_raw
from .text import text_raw
from .uff import uff_raw

__all__ = ["read_raw", "read_record", "read_record_file", "read_csv_record", "read_uff_record", "read_lvm_record"]


def read_raw(path: Path, label: str, where: str, time_column=None, signal_column=None) -> RawRecord:
    """The samples of a record file by its suffix (:data:`~.files.RECORD_SUFFIXES`), before the time axis is
    checked; ``time_column`` and ``signal_column`` apply to delimited text only."""
    suffix = path.suffix.lower()
    if suffix in (".uff", ".unv"):
        for key, v in (("time_column", time_column), ("signal_column", signal_column)):
            if v is not None:
                raise ParameterError(f"{where}.{key}", f"applies to text records, not to the Universal File {label}")
        return uff_raw(path, label)
    if suffix == ".lvm":
        return lvm_file_raw(read_text(path, label), label, where, time_column, signal_column)
    if suffix in TEXT_SUFFIXES:
        return text_raw(read_text(path, label), label, where, time_column, signal_column)
    raise ParameterError(label, f"unknown record format {suffix or '(none)'!r} (known: {', '.join(RECORD_SUFFIXES)})")


def read_record(path, label: str | None = None, where: str = "record", *, time_column=None, signal_column=None,
                time_unit: str | None = None, signal_scale: float = 1.0):
    """``(time_s, signal, reading)`` of a record file: columns chosen, time in seconds, a few missed samples
    filled, the time axis checked; ``reading`` says what was done (docs/conventions.md, "Reading records").

    ``where`` names the manifest's record (``m.toml:record[2]``) in messages about its keys.
    """
    path = Path(path)
    label = label or path.name
    raw = read_raw(path, label, where, time_column, signal_column)
    unit, unit_from = time_unit_of(raw, time_unit, where)
    axis = checked_time_axis(raw, unit, label, where)
    scale = float(signal_scale)
    y = axis.y * scale if scale != 1.0 else axis.y
    tb = axis.time_base
    reading = {**raw.notes, "time_unit": unit, "time_unit_from": unit_from, "signal_scale": scale,
               "fs_median_hz": axis.fs_median_hz, "n_read": int(raw.t.size), "gaps": axis.gaps,
               "clock": {"fs_hz": 1.0 / tb.step_s, "drift_ppm": tb.drift_ppm, "jitter_step_rms_pct": tb.step_rms_pct,
                         "wander_max_steps": tb.jitter_max_s / tb.step_s}}
    return axis.t, y, reading


def read_record_file(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, signal)`` of a record file (CSV and other delimited text, UFF 58, LabVIEW ``.lvm``) read with
    the default rules; :func:`read_record` takes a record's keys and says what it did."""
    t, y, _ = read_record(path, label)
    return t, y


def read_csv_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, signal)`` of a delimited text record by the rules of :mod:`solver.columns` (a ``time_s``,
    ``tip_m`` CSV is the project's own); problems name ``label:LINE``."""
    t, y, _ = read_record(path, label)
    return t, y


def read_uff_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, tip_m)`` of the first time-response dataset 58 of a UFF file."""
    t, y, _ = read_record(path, label)
    return t, y


def read_lvm_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, signal)`` of a LabVIEW text measurement file (``.lvm``, writer version 1 or 2; the format and
    its steps: :mod:`.lvm`). Problems name ``label:LINE``."""
    t, y, _ = read_record(path, label)
    return t, y
