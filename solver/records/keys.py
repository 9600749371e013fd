"""The keys of a manifest's record checked one group at a time: its rig parameters, how its file is read, its
window, band and quantity against its samples, the instrument's rails, a list of frequencies."""
from __future__ import annotations

import math

import numpy as np

from ..errors import unknown_name
from ..parameters import INF_IS_NONE, PARAMETER_NAMES, ParameterError, Rig, check_number
from ..stations import stations_from_list
from .record import DEFAULT_LIST_SE_PCT, MAX_MODES_LIMIT, RECORD_QUANTITIES, Record

__all__ = ["RIG_PARAMS", "MIN_WINDOW_SAMPLES", "unknown_parameter", "check_params", "reading_keys", "record_options",
           "clip_range", "list_record", "check_span"]

#: the rig's parameters a ``[params]`` table may set (``cables`` is the record's own key)
RIG_PARAMS = tuple(n for n in PARAMETER_NAMES if n != "cables")
#: fewest samples an analysis window may hold
MIN_WINDOW_SAMPLES = 16


def unknown_parameter(where: str, key: str, known) -> ParameterError:
    """The refusal of an unknown parameter, with the nearest known name when one is near (the one checker's
    words, :func:`solver.errors.unknown_name`)."""
    return unknown_name(where, key, known)


def check_params(table, where: str, allow_cables: bool = False) -> dict:
    """The rig parameters of a ``[params]`` table checked; ``cables`` (true/false, the records' default) only
    where ``allow_cables`` (the manifest's ``[params]``; a record says it with its own ``cables``)."""
    if not isinstance(table, dict):
        raise ParameterError(where, "must be a table of parameters")
    out: dict[str, float | bool | tuple] = {}
    for key, value in table.items():
        if key == "stations":                  # a list of station tables (solver.stations, docs/conventions.md)
            out[key] = stations_from_list(value, f"{where}.stations")
            continue
        if key == "cables":
            if not allow_cables:
                raise ParameterError(f"{where}.cables", "cables belongs to the record itself (cables = true/false)")
            if not isinstance(value, bool):
                raise ParameterError(f"{where}.cables", f"must be true or false, got {value!r}")
            out[key] = value
            continue
        if key not in RIG_PARAMS:
            raise unknown_parameter(f"{where}.{key}", key, RIG_PARAMS)
        if key in INF_IS_NONE and (value is None or (isinstance(value, str) and value.lower() == "inf")):
            out[key] = math.inf
            continue
        out[key] = check_number(f"{where}.{key}", value)
    return out


def reading_keys(r, where: str) -> dict:
    """``time_column``, ``signal_column``, ``time_unit``, ``signal_scale`` of a file record, checked."""
    from ..columns import TIME_UNITS

    out: dict = {}
    for key in ("time_column", "signal_column"):
        if key in r:
            v = r[key]
            if isinstance(v, bool) or not isinstance(v, (int, str)) or (isinstance(v, str) and not v.strip()):
                raise ParameterError(f"{where}.{key}", f"must be a column name or a 0-based index, got {v!r}")
            out[key] = v
    if "time_unit" in r:
        u = r["time_unit"]
        if not isinstance(u, str) or u not in TIME_UNITS:
            raise ParameterError(f"{where}.time_unit", f"must be one of {', '.join(TIME_UNITS)}, got {u!r}")
        out["time_unit"] = u
    if "signal_scale" in r:
        scale = check_number(f"{where}.signal_scale", r["signal_scale"])
        if scale == 0:
            raise ParameterError(f"{where}.signal_scale", "must not be 0 (it multiplies the signal into SI units)")
        out["signal_scale"] = scale
    return out


def _window(r, where: str, t: np.ndarray, step: float) -> tuple[float | None, float | None]:
    """``t_start``, ``t_end`` [s] inside the record, the window holding at least :data:`MIN_WINDOW_SAMPLES`."""
    t0, t1 = float(t[0]), float(t[-1])
    span = f"the record spans {t0:.6g} to {t1:.6g} s"
    ts = check_number(f"{where}.t_start", r["t_start"]) if "t_start" in r else None
    te = check_number(f"{where}.t_end", r["t_end"]) if "t_end" in r else None
    if ts is not None and not (t0 - 0.5 * step <= ts < t1):
        raise ParameterError(f"{where}.t_start", f"{ts:.6g} s is outside the record ({span})")
    if te is not None and not (t0 < te <= t1 + 0.5 * step):
        raise ParameterError(f"{where}.t_end", f"{te:.6g} s is outside the record ({span})")
    lo, hi = (t0 if ts is None else ts), (t1 if te is None else te)
    if hi - lo < MIN_WINDOW_SAMPLES * step:
        raise ParameterError(f"{where}.t_end" if te is not None else f"{where}.t_start",
                             f"window {lo:.6g} to {hi:.6g} s holds fewer than {MIN_WINDOW_SAMPLES} samples ({span})")
    return ts, te


def _band(r, where: str, step: float) -> tuple[float | None, float | None]:
    """``fmin``, ``fmax`` [Hz] from 0 to the Nyquist frequency, in order."""
    nyquist = 0.5 / step
    fmin = check_number(f"{where}.fmin", r["fmin"]) if "fmin" in r else None
    fmax = check_number(f"{where}.fmax", r["fmax"]) if "fmax" in r else None
    if fmin is not None and not 0 <= fmin < nyquist:
        raise ParameterError(f"{where}.fmin", f"must be from 0 to the Nyquist frequency {nyquist:.6g} Hz, got {fmin:g}")
    if fmax is not None and not 0 < fmax <= nyquist:
        raise ParameterError(f"{where}.fmax", f"must be above 0 and at most the Nyquist frequency {nyquist:.6g} Hz, "
                                              f"got {fmax:g}")
    if fmin is not None and fmax is not None and fmax <= fmin:
        raise ParameterError(f"{where}.fmax", f"must be above fmin = {fmin:g} Hz, got {fmax:g}")
    return fmin, fmax


def record_options(r, where: str, t: np.ndarray) -> dict:
    """``quantity``, the window and the band of a file record, checked against its samples."""
    q = r.get("quantity", "displacement")
    if not isinstance(q, str) or q not in RECORD_QUANTITIES:
        raise ParameterError(f"{where}.quantity", f"must be one of {', '.join(RECORD_QUANTITIES)}, got {q!r}")
    step = float(t[-1] - t[0]) / max(t.size - 1, 1)
    ts, te = _window(r, where, t, step)
    fmin, fmax = _band(r, where, step)
    mm = r.get("max_modes")
    if mm is not None and (isinstance(mm, bool) or not isinstance(mm, int) or not 1 <= mm <= MAX_MODES_LIMIT):
        raise ParameterError(f"{where}.max_modes", f"must be an integer from 1 to {MAX_MODES_LIMIT}, got {mm!r}")
    return {"quantity": q, "t_start": ts, "t_end": te, "fmin": fmin, "fmax": fmax, "max_modes": mm,
            "clip_range": clip_range(r, where)}


def clip_range(r, where: str) -> tuple[float, float] | None:
    """``clip_range = [low, high]``: the instrument's rails in the file's units (ADC counts, g: before
    ``signal_scale``), returned in the signal's SI units; a sample on or beyond a rail is clipped."""
    if "clip_range" not in r:
        return None
    c = r["clip_range"]
    if not isinstance(c, list) or len(c) != 2:
        raise ParameterError(f"{where}.clip_range", f"must be a list [low, high] of the instrument's rails, got {c!r}")
    low, high = (check_number(f"{where}.clip_range[{j}]", v) for j, v in enumerate(c))
    if not low < high:
        raise ParameterError(f"{where}.clip_range", f"low must be below high, got [{low:g}, {high:g}]")
    scale = float(r.get("signal_scale", 1.0))
    a, b = sorted((low * scale, high * scale))
    return (a, b)


def _number_list(r, key: str, where: str, n: int | None, what: str) -> list[float]:
    """The list ``r[key]`` of finite numbers (``n`` of them when given)."""
    values = r[key]
    if not isinstance(values, list) or not values or (n is not None and len(values) != n):
        raise ParameterError(f"{where}.{key}", f"must be a non-empty list of {what}" if n is None
                             else f"must be a list of {n} {what}")
    out = [check_number(f"{where}.{key}[{j}]", v) for j, v in enumerate(values)]
    return out


def list_record(r, where, name, rig, material, i, list_se_pct=DEFAULT_LIST_SE_PCT) -> Record:
    """A record of ``frequencies_hz`` (with ``frequencies_se_hz``, default ``list_se_pct`` % of each, and
    ``damping_ratio``)."""
    f = _number_list(r, "frequencies_hz", where, None, "frequencies [Hz]")
    if any(v <= 0 for v in f):
        raise ParameterError(f"{where}.frequencies_hz", "frequencies must be > 0")
    if "frequencies_se_hz" in r:
        se = _number_list(r, "frequencies_se_hz", where, len(f), "standard errors")
        if any(v <= 0 for v in se):
            raise ParameterError(f"{where}.frequencies_se_hz", "standard errors must be > 0")
    else:
        se = [list_se_pct / 100.0 * v for v in f]
    zeta = None
    if "damping_ratio" in r:
        zeta = tuple(_number_list(r, "damping_ratio", where, len(f), "damping ratios"))
    return Record(name=name, rig=rig, source="frequencies_hz", frequencies_hz=tuple(f), frequencies_se_hz=tuple(se),
                  damping_ratio=zeta, material=material, index=i)


def check_span(t: np.ndarray, rig: Rig, label: str) -> None:
    """A ParameterError when the record's span is shorter than two cycles of the rig's lowest frequency."""
    from ..frequencies import natural_frequencies

    try:
        f1 = float(natural_frequencies(rig, 1)[0])
    except ParameterError:
        return
    duration = float(t[-1] - t[0])
    if duration < 2.0 / f1:
        raise ParameterError(label, f"record is {duration:.3g} s long, shorter than two cycles of the lowest "
                                    f"model frequency {f1:.4g} Hz ({2.0 / f1:.3g} s)")
