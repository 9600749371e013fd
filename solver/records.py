"""Measurement manifests and record files (CONVENTIONS.md, "Measurement manifest").

A manifest is TOML: an optional ``scenario``, an optional ``[params]`` table
and ``[[record]]`` tables, each with a ``name``, ``cables`` and either a
``file`` (CSV with ``time_s`` and ``tip_m`` columns, Universal File
Format dataset 58, ``.uff``/``.unv``, or LabVIEW text ``.lvm``) or
``frequencies_hz``. A parameter's
value comes from ``[record.params]``, then ``[params]``, then the scenario;
without a scenario a parameter given nowhere is an error.

Extensions (optional, per record): ``frequencies_se_hz`` (standard errors of
``frequencies_hz``; default :data:`DEFAULT_LIST_SE_PCT` % of each value, the
accuracy of an FFT peak pick), ``damping_ratio`` (a list beside
``frequencies_hz``), ``material`` (steel, copper, aluminium: used only by the
``material_density`` effect; otherwise inferred from the paper's EI scaling).
A file record may also give ``quantity`` (``displacement`` [m], ``velocity``
[m/s] or ``acceleration`` [m/s^2] at the tip; default displacement),
``t_start`` / ``t_end`` [s] (the analysis window, inside the record; without
``t_start`` a quiet stretch before the tap is skipped by the identification),
``fmin`` / ``fmax`` [Hz] (the band searched, fmax at most Nyquist) and
``max_modes`` (1 to 40); :attr:`Record.identify_options` hands them to
:func:`solver.identification.identify`.

A time column need not be exactly uniform: the step is fitted by least
squares (:mod:`solver.timebase`; a column rounded to 1 us or a
microcontroller's jittered stamps are accepted and their jitter reported in
:attr:`Record.time_base`); a reversal, a repeated stamp, a gap or a stamp
more than a quarter step off the fitted grid is refused with its line.

Every problem is a :class:`ParameterError` whose ``name`` is the file, the
file and line (``steel.csv:17``) or the manifest key
(``manifest.toml:record[2].params.Ei``), and whose reason says what is wrong.

``load_manifest(path, confine=True)`` refuses record (and scenario) paths that
leave the manifest's folder: absolute paths, ``..`` and symbolic links out.
The REST API must call it that way on an upload unpacked into a temporary
folder.
"""
from __future__ import annotations

from contextlib import contextmanager

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import unknown_name
from .parameters import INF_IS_NONE, MATERIALS, PARAMETER_NAMES, ParameterError, Rig, check_number, paper_material
from .scenario import _NAME as _SCENARIO_NAME
from .identification import QUANTITIES
from .timebase import TimeBase, check_time_base, fit_time_base
from .scenario import load_scenario

__all__ = [
    "Record", "Manifest", "load_manifest", "parse_manifest", "read_csv_record", "read_uff_record",
    "read_record_file", "read_lvm_record", "QUANTITIES", "DEFAULT_LIST_SE_PCT", "MAX_SAMPLES", "RECORD_SUFFIXES",
    "read_record", "check_rate", "RECORD_QUANTITIES", "RATE_RANGE_HZ",
]

DEFAULT_LIST_SE_PCT = 0.5
MAX_SAMPLES = 2_000_000
MAX_FILE_BYTES = 200_000_000
RECORD_SUFFIXES = (".csv", ".txt", ".tsv", ".dat", ".uff", ".unv", ".lvm")
_MANIFEST_KEYS = {"title", "source", "scenario", "params", "record", "description"}
_RECORD_KEYS = {"name", "file", "frequencies_hz", "frequencies_se_hz", "damping_ratio", "cables", "params",
                "material", "description", "quantity", "t_start", "t_end", "fmin", "fmax", "max_modes",
                "time_column", "signal_column", "time_unit", "signal_scale", "clip_range"}
_FILE_ONLY_KEYS = ("quantity", "t_start", "t_end", "fmin", "fmax", "max_modes", "time_column", "signal_column",
                   "time_unit", "signal_scale", "clip_range")
#: what a record's samples may measure: the identification's quantities and ``strain`` (dimensionless, a gauge's
#: reading: the same poles as the displacement, amplitudes in strain, not tip metres)
RECORD_QUANTITIES = QUANTITIES + ("strain",)
#: largest ``max_modes`` a record may ask for
MAX_MODES_LIMIT = 40
_RIG_PARAMS = tuple(n for n in PARAMETER_NAMES if n != "cables")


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


# calibration's relative model-error floor, validated by solver.calibration.check_model_floor
_MANIFEST_KEYS = _MANIFEST_KEYS | {"model_floor_pct"}


# --------------------------------------------------------------------------
# helpers


def _unknown(where: str, key: str, known) -> ParameterError:
    return unknown_name(where, key, known)


def _confined(base: Path, rel: str, where: str, confine: bool) -> Path:
    p = Path(rel)
    if not confine:
        return p if p.is_absolute() else base / p
    if p.is_absolute() or p.drive or str(rel).startswith(("/", "\\", "~")):
        raise ParameterError(where, f"{rel!r} is an absolute path; record files must lie in the manifest's folder")
    full = (base / p)
    try:
        resolved = full.resolve()
        root = base.resolve()
    except (OSError, RuntimeError) as err:
        raise ParameterError(where, f"{rel!r} cannot be resolved ({err})") from None
    if ".." in p.parts or not resolved.is_relative_to(root):
        raise ParameterError(where, f"{rel!r} leaves the manifest's folder")
    return full


def _check_params(table, where: str, allow_cables: bool = False) -> dict:
    """The rig parameters of a ``[params]`` table checked; ``cables`` (true/false, the records' default) only
    where ``allow_cables`` (the manifest's ``[params]``; a record says it with its own ``cables``)."""
    if not isinstance(table, dict):
        raise ParameterError(where, "must be a table of parameters")
    out: dict[str, float | bool] = {}
    for key, value in table.items():
        if key == "cables":
            if not allow_cables:
                raise ParameterError(f"{where}.cables", "cables belongs to the record itself (cables = true/false)")
            if not isinstance(value, bool):
                raise ParameterError(f"{where}.cables", f"must be true or false, got {value!r}")
            out[key] = value
            continue
        if key not in _RIG_PARAMS:
            raise _unknown(f"{where}.{key}", key, _RIG_PARAMS)
        if key in INF_IS_NONE and (value is None or (isinstance(value, str) and value.lower() == "inf")):
            out[key] = math.inf
            continue
        out[key] = check_number(f"{where}.{key}", value)
    return out


def infer_material(rig: Rig) -> str | None:
    """The material of the paper's EI scaling (EI = 0.1775 E/207 GPa), if the rig follows it."""
    return paper_material(rig.EI)


# --------------------------------------------------------------------------
# record files


@contextmanager
def _readable(label: str):
    """Errors of opening a record file, as one line naming it."""
    try:
        yield
    except FileNotFoundError:
        raise ParameterError(label, "cannot be read: no such file") from None
    except PermissionError:
        raise ParameterError(label, "cannot be read: permission denied") from None
    except UnicodeDecodeError:
        raise ParameterError(label, "cannot be read: not a UTF-8 text file") from None
    except OSError as err:
        raise ParameterError(label, f"cannot be read: {err.strerror or err}") from None


def _check_file(path: Path, label: str) -> None:
    if path.is_dir():
        raise ParameterError(label, "is a folder, not a record file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ParameterError(label, f"is {size} bytes, more than the {MAX_FILE_BYTES} allowed")


def _read_text(path: Path, label: str) -> str:
    with _readable(label):
        _check_file(path, label)
        return path.read_bytes().decode("utf-8-sig")


def cell_number(cell: str, where: str, what: str = "", *, text: str | None = None) -> float:
    """A finite number from a record file's cell (``text``, the cell as Python reads it, default the cell),
    or a ParameterError naming ``where`` (``label:LINE``) and ``what`` (a column's name and a space)."""
    try:
        value = float(cell if text is None else text)
    except ValueError:
        raise ParameterError(where, f"{what}is not a number: {cell!r}") from None
    if not math.isfinite(value):
        raise ParameterError(where, f"{what}is {cell} (NaN or infinite)")
    return value


#: the columns of the project's own CSV record (docs/conventions.md), time and tip displacement; a file with other
#: columns is read by the rules of :mod:`solver.columns` (``time_column``, ``signal_column``)
RECORD_COLUMNS = ("time_s", "tip_m")
#: record files read as delimited text (:mod:`solver.columns`); ``.lvm`` too when it has no LabVIEW header
TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")
#: plausible sampling rates [Hz] of a record: outside, the time column's unit is wrong (``time_unit``)
RATE_RANGE_HZ = (1.0, 1e6)


@dataclass
class _Raw:
    """A record file's time column (in its own unit) and signal, before any check of the time axis."""

    t: np.ndarray
    y: np.ndarray
    lines: list | None                 # 1-based file line of each sample (None: samples are numbered)
    time_name: str = "time_s"
    header_unit: str | None = None      # the time unit the file states ("s" for formats in seconds)
    notes: dict = field(default_factory=dict)


def _text_raw(text: str, label: str, where: str, time_column, signal_column) -> _Raw:
    from .columns import choose_columns, read_text_table

    table = read_text_table(text, label)
    cols = choose_columns(table, time_column, signal_column, where)
    t, lines = table.column(cols["time"], cols["time_name"])
    y, _ = table.column(cols["signal"], cols["signal_name"])
    if y.size > MAX_SAMPLES:
        raise ParameterError(label, f"has more than {MAX_SAMPLES} samples")
    notes = {**table.notes(), "time_column": cols["time_name"], "signal_column": cols["signal_name"]}
    if cols["choice"]:
        notes["signal_choice"] = cols["choice"]
    return _Raw(t, y, lines, cols["time_name"], cols["header_unit"], notes)


def read_csv_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, signal)`` of a delimited text record by the rules of :mod:`solver.columns` (a ``time_s``,
    ``tip_m`` CSV is the project's own); problems name ``label:LINE``."""
    t, y, _ = read_record(path, label)
    return t, y


def _line_of(raw: _Raw, i: int, label: str) -> str:
    if raw.lines is not None and 0 <= i < len(raw.lines):
        return f"{label}:{raw.lines[i]}"
    return f"{label}:sample {i}"


def check_rate(raw_t: np.ndarray, unit: str, label: str, where: str, time_name: str) -> float:
    """The median sampling rate [Hz] of the time column ``raw_t`` read in ``unit``, or a ParameterError naming
    ``time_unit`` and the rate each unit would give when it is outside :data:`RATE_RANGE_HZ`."""
    from .columns import TIME_UNITS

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


def read_record(path, label: str | None = None, where: str = "record", *, time_column=None, signal_column=None,
                time_unit: str | None = None, signal_scale: float = 1.0):
    """``(time_s, signal, reading)`` of a record file: columns chosen, time in seconds, a few missed samples
    filled, the time axis checked; ``reading`` says what was done (docs/conventions.md, "Reading records").

    ``where`` names the manifest's record (``m.toml:record[2]``) in messages about its keys.
    """
    from .columns import TIME_UNITS
    from .timebase import fill_gaps

    path = Path(path)
    label = label or path.name
    suffix = path.suffix.lower()
    if suffix in (".uff", ".unv"):
        for key, v in (("time_column", time_column), ("signal_column", signal_column)):
            if v is not None:
                raise ParameterError(f"{where}.{key}", f"applies to text records, not to the Universal File {label}")
        raw = _uff_raw(path, label)
    elif suffix == ".lvm":
        text = _read_text(path, label)
        lines = text.splitlines()
        ends = [k for k, ln in enumerate(lines) if ln.strip().startswith(LVM_END_OF_HEADER)]
        if _lvm_has_header(text) and len(ends) == 1:
            # the file header only, no segment header (LabVIEW's one-header option): the columns after it,
            # the header's lines blanked so that messages keep the file's line numbers
            body = "\n".join([""] * (ends[0] + 1) + lines[ends[0] + 1:])
            raw = _text_raw(body, label, where, time_column, signal_column)
            raw.notes["format"] = "LabVIEW text with its file header only, read as columns"
        elif _lvm_has_header(text):
            for key, v in (("time_column", time_column), ("signal_column", signal_column)):
                if v is not None:
                    raise ParameterError(f"{where}.{key}", f"applies to text records; {label} is a LabVIEW "
                                                           "measurement with its header (time X_Value or X0, Delta_X)")
            raw = _lvm_raw(text, label)
        else:
            raw = _text_raw(text, label, where, time_column, signal_column)
            raw.notes["format"] = "LabVIEW text without its header block, read as columns"
    elif suffix in TEXT_SUFFIXES:
        raw = _text_raw(_read_text(path, label), label, where, time_column, signal_column)
    else:
        raise ParameterError(label, f"unknown record format {suffix or '(none)'!r} (known: {', '.join(RECORD_SUFFIXES)})")
    if time_unit is not None:
        unit, unit_from = time_unit, "time_unit"
    elif raw.header_unit is not None:
        unit, unit_from = raw.header_unit, "header"
    else:
        unit, unit_from = "s", "default (seconds)"
    if unit not in TIME_UNITS:
        raise ParameterError(f"{where}.time_unit", f"must be one of {', '.join(TIME_UNITS)}, got {unit!r}")
    if raw.t.size < 8:
        raise ParameterError(label, f"has {raw.t.size} samples, too few for a record")
    steps = np.diff(raw.t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        raise ParameterError(_line_of(raw, int(bad[0]) + 1, label), f"{raw.time_name} is not increasing")
    fs = check_rate(raw.t, unit, label, where, raw.time_name)
    t = raw.t * TIME_UNITS[unit] if unit != "s" else raw.t
    t_filled, y, gaps, problem = fill_gaps(t, raw.y, raw.time_name)
    if problem is not None:
        raise ParameterError(_line_of(raw, problem[0], label), problem[1])
    tb, problem = check_time_base(t_filled, raw.time_name)
    if problem is not None:
        i = int(np.searchsorted(t, t_filled[problem[0]], side="right")) - 1 if gaps["count"] else problem[0]
        raise ParameterError(_line_of(raw, max(i, 0), label), problem[1])
    scale = float(signal_scale)
    if scale != 1.0:
        y = y * scale
    reading = {**raw.notes, "time_unit": unit, "time_unit_from": unit_from, "signal_scale": scale,
               "fs_median_hz": fs, "n_read": int(raw.t.size), "gaps": gaps,
               "clock": {"fs_hz": 1.0 / tb.step_s, "drift_ppm": tb.drift_ppm, "jitter_step_rms_pct": tb.step_rms_pct,
                         "wander_max_steps": tb.jitter_max_s / tb.step_s}}
    return t_filled, y, reading


def read_uff_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, tip_m)`` of the first time-response dataset 58 of a UFF file."""
    t, y, _ = read_record(path, label)
    return t, y


def _uff_raw(path: Path, label: str) -> _Raw:
    import pyuff

    path = Path(path)
    label = label or path.name
    with _readable(label):
        _check_file(path, label)
        with open(path, "rb"):
            pass
    try:
        uff = pyuff.UFF(str(path))
        types = list(uff.get_set_types())
        if 58 not in [int(x) for x in types]:
            raise ParameterError(label, f"has no dataset 58 (time record); datasets: {sorted(set(int(x) for x in types)) or 'none'}")
        sets = uff.read_sets([i for i, x in enumerate(types) if int(x) == 58])
    except ParameterError:
        raise
    except Exception as err:  # pyuff raises anything on a malformed file
        raise ParameterError(label, f"is not a readable Universal File ({type(err).__name__}: {err})") from None
    if isinstance(sets, dict):
        sets = [sets]
    chosen = None
    for s in sets:
        if int(s.get("func_type", 1)) == 1:
            chosen = s
            break
    if chosen is None:
        raise ParameterError(label, "has no dataset 58 with a time response (func_type 1)")
    y = np.asarray(chosen.get("data"), dtype=complex if np.iscomplexobj(chosen.get("data")) else float)
    if np.iscomplexobj(y):
        raise ParameterError(label, "dataset 58 holds complex data, not a time record")
    x = chosen.get("x")
    if x is None or len(x) != len(y):
        x0 = float(chosen.get("abscissa_min", 0.0))
        dx = float(chosen.get("abscissa_inc", 0.0))
        x = x0 + dx * np.arange(len(y))
    t = np.asarray(x, float)
    nan = np.flatnonzero(~np.isfinite(y) | ~np.isfinite(t))
    if nan.size:
        raise ParameterError(f"{label}:sample {nan[0]}", "is NaN or infinite")
    return _Raw(t, y.astype(float), None, "time", "s", {"format": "Universal File dataset 58"})


LVM_END_OF_HEADER = "***End_of_Header***"


def read_lvm_record(path, label: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, signal)`` of a LabVIEW text measurement file (``.lvm``, writer version 1 or 2).

    The file header (first line ``LabVIEW Measurement``) ends with
    ``***End_of_Header***``; so does the first segment's header (``Channels``,
    ``Samples``, ``X0``, ``Delta_X``), followed by a row of column names and
    the data. Time is the ``X_Value`` column when the file has one
    (``X_Columns`` One or Multi), otherwise ``X0 + i Delta_X``. The channel is
    the column named ``tip_m`` if there is one, else the first channel. Only the
    first segment is read. ``Separator`` (Tab or Comma) and
    ``Decimal_Separator`` are honoured. Problems name ``label:LINE``.
    """
    t, y, _ = read_record(path, label)
    return t, y


def _lvm_has_header(text: str) -> bool:
    lines = text.splitlines()
    first = next((ln for ln in lines if ln.strip()), "")
    return first.strip().startswith("LabVIEW Measurement") and any(ln.strip().startswith(LVM_END_OF_HEADER)
                                                                   for ln in lines)


def _lvm_raw(text: str, label: str) -> _Raw:
    lines = text.splitlines()
    first = next((i for i, ln in enumerate(lines) if ln.strip()), 0)
    head = {}
    i = first + 1
    sep = "\t"
    while i < len(lines) and not lines[i].strip().startswith(LVM_END_OF_HEADER):
        parts = lines[i].split("\t")
        if parts and parts[0].strip():
            head[parts[0].strip()] = parts[1].strip() if len(parts) > 1 else ""
        i += 1
    if i >= len(lines):
        raise ParameterError(label, f"file header has no {LVM_END_OF_HEADER}")
    if head.get("Separator", "Tab").lower().startswith("comma"):
        sep = ","
    dec = head.get("Decimal_Separator", ".") or "."
    x_columns = head.get("X_Columns", "One").strip().lower()
    i += 1
    seg = {}
    seg_line = None
    while i < len(lines) and not lines[i].strip().startswith(LVM_END_OF_HEADER):
        parts = [c.strip() for c in lines[i].split(sep)]
        if parts and parts[0]:
            seg[parts[0]] = parts[1:]
            seg_line = seg_line or i + 1
        i += 1
    if i >= len(lines):
        raise ParameterError(label, f"has no segment header ending in {LVM_END_OF_HEADER} (a file header only)")
    i += 1
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines):
        raise ParameterError(label, "has no data after its headers")
    names = [c.strip() for c in lines[i].split(sep)]
    names_line = i + 1

    def num(cell, where):
        cell = cell.strip()
        return cell_number(cell, where, text=cell.replace(dec, ".") if dec != "." else cell)

    has_x = names and names[0] == "X_Value"
    if not has_x and x_columns != "no":
        raise ParameterError(f"{label}:{names_line}", f"expected the column names (X_Value, channels) after the "
                                                      f"segment header, got {lines[i][:60]!r}")
    chans = [(j, n) for j, n in enumerate(names) if n and n not in ("X_Value", "Comment")]
    if has_x and x_columns == "multi":
        chans = [(j, n) for j, n in chans if j > 0 and names[j - 1] == "X_Value"] or chans
    if not chans:
        raise ParameterError(f"{label}:{names_line}", "has no channel column")
    jc = next((j for j, n in chans if n == "tip_m"), chans[0][0])
    jx = max((j for j in range(jc) if names[j] == "X_Value"), default=None) if has_x else None
    t_read: list[float] = []
    y_read: list[float] = []
    data_lines: list[int] = []
    for k in range(i + 1, len(lines)):
        ln = lines[k]
        if not ln.strip():
            continue
        if ln.strip().startswith(LVM_END_OF_HEADER) or ln.split(sep)[0].strip() == "Channels":
            break                                  # a second segment: only the first is read
        cells = ln.split(sep)
        where = f"{label}:{k + 1}"
        if len(cells) <= jc:
            raise ParameterError(where, f"has {len(cells)} columns, the column names have {len(names)}")
        y_read.append(num(cells[jc], f"{where}: {names[jc]}"))
        if jx is not None and cells[jx].strip():
            t_read.append(num(cells[jx], f"{where}: X_Value"))
        data_lines.append(k + 1)
        if len(y_read) > MAX_SAMPLES:
            raise ParameterError(label, f"has more than {MAX_SAMPLES} samples")
    y = np.asarray(y_read, float)
    if jx is not None and len(t_read) == len(y_read) and len(t_read) > 0:
        t = np.asarray(t_read, float)
    else:
        try:
            col = jc - (1 if has_x else 0)
            def pick(key, default=None):
                vals = seg.get(key)
                if not vals:
                    if default is None:
                        raise ParameterError(f"{label}:{seg_line or names_line}", f"segment header has no {key} "
                                                                                  "and the data no X_Value column")
                    return default
                k = min(max(col, 0), len(vals) - 1)
                return num(vals[k] or vals[0], f"{label}: {key}")
            dx = pick("Delta_X")
            x0 = pick("X0", 0.0)
        except ParameterError:
            raise
        if not dx > 0:
            raise ParameterError(f"{label}: Delta_X", f"must be > 0, got {dx}")
        t = x0 + dx * np.arange(y.size)
    return _Raw(t, y, data_lines, "X_Value" if jx is not None else "time", "s",
                {"format": "LabVIEW measurement", "signal_column": names[jc]})


def read_record_file(path, label: str | None = None):
    """``(time_s, signal)`` of a record file (CSV and other delimited text, UFF 58, LabVIEW ``.lvm``) read with
    the default rules; :func:`read_record` takes a record's keys and says what it did."""
    t, y, _ = read_record(path, label)
    return t, y


# --------------------------------------------------------------------------
# manifest


def load_manifest(path, *, confine: bool = True, check_length: bool = True,
                  list_se_pct: float = DEFAULT_LIST_SE_PCT) -> Manifest:
    """The manifest at ``path`` with every record read and checked.

    ``confine`` (default) refuses record and scenario paths outside the
    manifest's folder; pass ``confine=False`` only for trusted local files.
    """
    path = Path(path)
    label = path.name
    text = _read_text(path, label)
    return parse_manifest(text, path.parent, label=label, confine=confine, check_length=check_length, path=path,
                          list_se_pct=list_se_pct)


def parse_manifest(text: str, base_dir, *, label: str = "manifest.toml", confine: bool = True,
                   check_length: bool = True, path=None, list_se_pct: float = DEFAULT_LIST_SE_PCT) -> Manifest:
    if not (isinstance(list_se_pct, (int, float)) and 0 < list_se_pct < 100):
        raise ParameterError("list_se_pct", f"must be between 0 and 100 %, got {list_se_pct!r}")
    base = Path(base_dir)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(label, f"is not valid TOML ({err})") from None
    for key in data:
        if key not in _MANIFEST_KEYS:
            raise ParameterError(f"{label}:{key}", f"unknown key (known: {', '.join(sorted(_MANIFEST_KEYS))})")
    scenario = data.get("scenario")
    base_rig = None
    if scenario is not None:
        if not isinstance(scenario, str) or not scenario:
            raise ParameterError(f"{label}:scenario", "must be a scenario name or a path")
        try:
            if _SCENARIO_NAME.match(scenario):
                try:
                    base_rig = load_scenario(scenario, allow_path=False).rig
                except ParameterError:
                    if not (base / f"{scenario}").is_file():
                        raise
                    base_rig = load_scenario(str(_confined(base, scenario, f"{label}:scenario", confine))).rig
            else:
                sp = _confined(base, scenario, f"{label}:scenario", confine)
                base_rig = load_scenario(str(sp)).rig
        except ParameterError as err:
            if err.name.startswith(label):
                raise
            raise ParameterError(f"{label}:scenario", f"{err.name}: {err.reason}") from None
    common = _check_params(data.get("params", {}), f"{label}:params", allow_cables=True)
    default_cables = common.pop("cables", None)       # [params] cables: every record's unless it says its own
    recs = data.get("record")
    if not recs:
        raise ParameterError(f"{label}:record", "no [[record]] tables")
    if not isinstance(recs, list):
        raise ParameterError(f"{label}:record", "must be an array of tables ([[record]])")
    records = []
    names = set()
    for i, r in enumerate(recs, start=1):
        where = f"{label}:record[{i}]"
        if not isinstance(r, dict):
            raise ParameterError(where, "must be a table")
        for key in r:
            if key not in _RECORD_KEYS:
                if key in _RIG_PARAMS:
                    raise ParameterError(f"{where}.{key}", "parameters go in [record.params]")
                near = difflib.get_close_matches(key, list(_RECORD_KEYS), n=1, cutoff=0.6)
                hint = f"did you mean {near[0]}? " if near else ""
                raise ParameterError(f"{where}.{key}", f"unknown key ({hint}known: {', '.join(sorted(_RECORD_KEYS))})")
        name = r.get("name", f"record-{i}")
        if not isinstance(name, str) or not name.strip():
            raise ParameterError(f"{where}.name", "must be a non-empty string")
        if name in names:
            raise ParameterError(f"{where}.name", f"duplicate record name {name!r}")
        names.add(name)
        if "cables" not in r:
            if default_cables is not None:
                cables = default_cables
            elif base_rig is None:
                raise ParameterError(f"{where}.cables", "missing (cables = true or false, in the record or in "
                                                        "[params]) and no scenario to take it from")
            else:
                cables = base_rig.cables
        else:
            cables = r["cables"]
        if not isinstance(cables, bool):
            raise ParameterError(f"{where}.cables", f"must be true or false, got {cables!r}")
        own = _check_params(r.get("params", {}), f"{where}.params")
        values = {**common, **own}
        if base_rig is None:
            # a rig without cables needs no cable bar (D) and no cable stiffness (k)
            needed = ("EI", "rho", "L", "mp", "Jp") + (("D", "k") if cables else ())
            missing = [n for n in needed if n not in values]
            if missing:
                raise ParameterError(f"{where}.params.{missing[0]}",
                                     f"missing: no scenario and not given in [params] or [record.params] "
                                     f"(missing: {', '.join(missing)})")
        try:
            rig = Rig.from_dict({**values, "cables": cables}, base=base_rig or Rig())
        except ParameterError as err:
            raise ParameterError(f"{where}.params.{err.name}", err.reason) from None
        material = r.get("material")
        if material is not None and material not in MATERIALS:
            raise ParameterError(f"{where}.material", f"unknown material {material!r} (known: {', '.join(MATERIALS)})")
        has_file, has_list = "file" in r, "frequencies_hz" in r
        if has_file == has_list:
            raise ParameterError(where, "needs exactly one of file or frequencies_hz")
        if has_list:
            for key in _FILE_ONLY_KEYS:
                if key in r:
                    raise ParameterError(f"{where}.{key}", "applies to a record file only, not to frequencies_hz")
            rec = _list_record(r, where, name, rig, material, i, list_se_pct)
        else:
            rel = r["file"]
            if not isinstance(rel, str) or not rel:
                raise ParameterError(f"{where}.file", "must be a file name")
            fp = _confined(base, rel, f"{where}.file", confine)
            t, y, reading = read_record(fp, rel, where, **_reading_keys(r, where))
            opts = _record_options(r, where, t)
            if check_length:
                lo = opts["t_start"] if opts["t_start"] is not None else t[0]
                hi = opts["t_end"] if opts["t_end"] is not None else t[-1]
                _check_length(np.array([lo, hi]), rig, rel)
            rec = Record(name=name, rig=rig, source=rel, time_s=t, tip_m=y, material=material, index=i,
                         time_base=fit_time_base(t), reading=reading, **opts)
        records.append(rec)
    floor = None
    if "model_floor_pct" in data:
        from .calibration import check_model_floor
        floor = check_model_floor(check_number(f"{label}:model_floor_pct", data["model_floor_pct"]),
                                  f"{label}:model_floor_pct")
    return Manifest(path=Path(path) if path else None, title=str(data.get("title", label)), scenario=scenario,
                    records=tuple(records), params=common, model_floor_pct=floor)


def _reading_keys(r, where: str) -> dict:
    """``time_column``, ``signal_column``, ``time_unit``, ``signal_scale`` of a file record, checked."""
    from .columns import TIME_UNITS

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


def _record_options(r, where: str, t: np.ndarray) -> dict:
    """``quantity``, the window and the band of a file record, checked against its samples."""
    q = r.get("quantity", "displacement")
    if not isinstance(q, str) or q not in RECORD_QUANTITIES:
        raise ParameterError(f"{where}.quantity", f"must be one of {', '.join(RECORD_QUANTITIES)}, got {q!r}")
    step = float(t[-1] - t[0]) / max(t.size - 1, 1)
    t0, t1 = float(t[0]), float(t[-1])
    span = f"the record spans {t0:.6g} to {t1:.6g} s"
    ts = check_number(f"{where}.t_start", r["t_start"]) if "t_start" in r else None
    te = check_number(f"{where}.t_end", r["t_end"]) if "t_end" in r else None
    if ts is not None and not (t0 - 0.5 * step <= ts < t1):
        raise ParameterError(f"{where}.t_start", f"{ts:.6g} s is outside the record ({span})")
    if te is not None and not (t0 < te <= t1 + 0.5 * step):
        raise ParameterError(f"{where}.t_end", f"{te:.6g} s is outside the record ({span})")
    lo, hi = (t0 if ts is None else ts), (t1 if te is None else te)
    if hi - lo < 16 * step:
        raise ParameterError(f"{where}.t_end" if te is not None else f"{where}.t_start",
                             f"window {lo:.6g} to {hi:.6g} s holds fewer than 16 samples ({span})")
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
    mm = r.get("max_modes")
    if mm is not None and (isinstance(mm, bool) or not isinstance(mm, int) or not 1 <= mm <= MAX_MODES_LIMIT):
        raise ParameterError(f"{where}.max_modes", f"must be an integer from 1 to {MAX_MODES_LIMIT}, got {mm!r}")
    return {"quantity": q, "t_start": ts, "t_end": te, "fmin": fmin, "fmax": fmax, "max_modes": mm,
            "clip_range": _clip_range(r, where)}


def _clip_range(r, where: str) -> tuple[float, float] | None:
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


def _list_record(r, where, name, rig, material, i, list_se_pct=DEFAULT_LIST_SE_PCT) -> Record:
    f = r["frequencies_hz"]
    if not isinstance(f, list) or not f:
        raise ParameterError(f"{where}.frequencies_hz", "must be a non-empty list of frequencies [Hz]")
    f = [check_number(f"{where}.frequencies_hz[{j}]", v) for j, v in enumerate(f)]
    if any(v <= 0 for v in f):
        raise ParameterError(f"{where}.frequencies_hz", "frequencies must be > 0")
    if "frequencies_se_hz" in r:
        se = r["frequencies_se_hz"]
        if not isinstance(se, list) or len(se) != len(f):
            raise ParameterError(f"{where}.frequencies_se_hz", f"must be a list of {len(f)} standard errors")
        se = [check_number(f"{where}.frequencies_se_hz[{j}]", v) for j, v in enumerate(se)]
        if any(v <= 0 for v in se):
            raise ParameterError(f"{where}.frequencies_se_hz", "standard errors must be > 0")
    else:
        se = [list_se_pct / 100.0 * v for v in f]
    zeta = None
    if "damping_ratio" in r:
        z = r["damping_ratio"]
        if not isinstance(z, list) or len(z) != len(f):
            raise ParameterError(f"{where}.damping_ratio", f"must be a list of {len(f)} damping ratios")
        zeta = tuple(check_number(f"{where}.damping_ratio[{j}]", v) for j, v in enumerate(z))
    return Record(name=name, rig=rig, source="frequencies_hz", frequencies_hz=tuple(f), frequencies_se_hz=tuple(se),
                  damping_ratio=zeta, material=material, index=i)


def _check_length(t: np.ndarray, rig: Rig, label: str):
    from .frequencies import natural_frequencies

    try:
        f1 = float(natural_frequencies(rig, 1)[0])
    except ParameterError:
        return
    duration = float(t[-1] - t[0])
    if duration < 2.0 / f1:
        raise ParameterError(label, f"record is {duration:.3g} s long, shorter than two cycles of the lowest "
                                    f"model frequency {f1:.4g} Hz ({2.0 / f1:.3g} s)")
