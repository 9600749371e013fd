"""A record's time axis: the unit of its time column, a plausible sampling rate, stamps increasing, a few missed
samples filled and the uniform step fitted (:mod:`solver.timebase`), each refusal naming the file's line."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters import ParameterError
from ..timebase import TimeBase, check_time_base, fill_gaps
from .files import RawRecord, line_of

__all__ = ["RATE_RANGE_HZ", "MIN_SAMPLES", "check_rate", "time_unit_of", "TimeAxis", "checked_time_axis"]

#: plausible sampling rates [Hz] of a record: outside, the time column's unit is wrong (``time_unit``)
RATE_RANGE_HZ = (1.0, 1e6)
#: fewest samples a record may hold
MIN_SAMPLES = 8


def check_rate(raw_t: np.ndarray, unit: str, label: str, where: str, time_name: str) -> float:
    """The median sampling rate [Hz] of the time column ``raw_t`` read in ``unit``, or a ParameterError naming
    ``time_unit`` and the rate each unit would give when it is outside :data:`RATE_RANGE_HZ`."""
    from ..columns import TIME_UNITS

    step = float(np.median(np.diff(raw_t)))
    fs = 1.0 / (step * TIME_UNITS[unit])
    lo, hi = RATE_RANGE_HZ
    if lo <= fs <= hi:
        return fs
    rates = {u: 1.0 / (step * k) for u, k in TIME_UNITS.items()}
    good = [u for u, r in rates.items() if lo <= r <= hi]
    hint = f" ({' or '.join(good)} gives a plausible rate)" if good else ""
    raise ParameterError(f"{where}.time_unit", f"{label}: column {time_name!r} read in {unit} gives {fs:.3g} Hz "
                                               f"sampling, outside {lo:g} Hz - {hi:g} Hz; set time_unit: "
                                               + ", ".join(f"{u} gives {r:.3g} Hz" for u, r in rates.items()) + hint)


def time_unit_of(raw: RawRecord, time_unit: str | None, where: str) -> tuple[str, str]:
    """The unit of the time column and where it came from: the record's ``time_unit``, the file's header,
    else seconds."""
    from ..columns import TIME_UNITS

    if time_unit is not None:
        unit, unit_from = time_unit, "time_unit"
    elif raw.header_unit is not None:
        unit, unit_from = raw.header_unit, "header"
    else:
        unit, unit_from = "s", "default (seconds)"
    if unit not in TIME_UNITS:
        raise ParameterError(f"{where}.time_unit", f"must be one of {', '.join(TIME_UNITS)}, got {unit!r}")
    return unit, unit_from


@dataclass(frozen=True)
class TimeAxis:
    """The checked time axis of a record: times [s] on the filled grid, the signal, the gaps filled, the fitted
    time base and the median rate [Hz] of the stamps as read."""

    t: np.ndarray
    y: np.ndarray
    gaps: dict
    time_base: TimeBase
    fs_median_hz: float


def checked_time_axis(raw: RawRecord, unit: str, label: str, where: str) -> TimeAxis:
    """The time column in seconds, increasing, at a plausible rate, its few missed samples filled and within a
    quarter step of a uniform grid (:func:`solver.timebase.fill_gaps`, :func:`solver.timebase.check_time_base`)."""
    from ..columns import TIME_UNITS

    if raw.t.size < MIN_SAMPLES:
        raise ParameterError(label, f"has {raw.t.size} samples, too few for a record")
    bad = np.flatnonzero(np.diff(raw.t) <= 0)
    if bad.size:
        raise ParameterError(line_of(raw, int(bad[0]) + 1, label), f"{raw.time_name} is not increasing")
    fs = check_rate(raw.t, unit, label, where, raw.time_name)
    t = raw.t * TIME_UNITS[unit] if unit != "s" else raw.t
    t_filled, y, gaps, problem = fill_gaps(t, raw.y, raw.time_name)
    if problem is not None:
        raise ParameterError(line_of(raw, problem[0], label), problem[1])
    tb, problem = check_time_base(t_filled, raw.time_name)
    if problem is not None:
        i = int(np.searchsorted(t, t_filled[problem[0]], side="right")) - 1 if gaps["count"] else problem[0]
        raise ParameterError(line_of(raw, max(i, 0), label), problem[1])
    return TimeAxis(t_filled, y, gaps, tb, fs)
