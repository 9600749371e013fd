"""LabVIEW text measurement files (``.lvm``, writer version 1 or 2), read in steps.

The file header (first line ``LabVIEW Measurement``) ends with ``***End_of_Header***``
(:func:`lvm_file_header`); so does the first segment's header (``Channels``, ``Samples``, ``X0``,
``Delta_X``: :func:`lvm_segment_header`), followed by a row of column names (:func:`lvm_column_names`,
:func:`lvm_channel`) and the data (:func:`lvm_samples`). Time is the ``X_Value`` column when the file has one
(``X_Columns`` One or Multi), otherwise ``X0 + i Delta_X`` (:func:`lvm_time`). Only the first segment is
read. ``Separator`` (Tab or Comma) and ``Decimal_Separator`` are honoured. Problems name ``label:LINE``.
A file with its file header only, or with no header, is read as delimited columns (:func:`lvm_file_raw`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters import ParameterError
from .files import MAX_SAMPLES, RawRecord, cell_number
from .text import text_raw

__all__ = ["LVM_END_OF_HEADER", "LvmLayout", "LvmChannel", "lvm_has_header", "lvm_file_header", "lvm_segment_header",
           "lvm_column_names", "lvm_channel", "lvm_number", "lvm_samples", "lvm_time", "lvm_raw", "lvm_file_raw"]

LVM_END_OF_HEADER = "***End_of_Header***"


@dataclass(frozen=True)
class LvmLayout:
    """What the file header says of the data: the cell separator, the decimal separator, ``X_Columns``."""

    separator: str = "\t"
    decimal: str = "."
    x_columns: str = "one"            # "one", "multi" or "no" (lower case)


@dataclass(frozen=True)
class LvmChannel:
    """The columns read: the channel's, its time column's (None: no ``X_Value`` for it), whether the names start
    with ``X_Value``."""

    signal: int
    time: int | None
    has_x: bool


def lvm_has_header(text: str) -> bool:
    """Whether the text starts with ``LabVIEW Measurement`` and has an end of header."""
    lines = text.splitlines()
    first = next((ln for ln in lines if ln.strip()), "")
    return first.strip().startswith("LabVIEW Measurement") and any(ln.strip().startswith(LVM_END_OF_HEADER)
                                                                   for ln in lines)


def _is_end(line: str) -> bool:
    return line.strip().startswith(LVM_END_OF_HEADER)


def lvm_file_header(lines: list[str], label: str) -> tuple[LvmLayout, int]:
    """The file header's layout and the index of the line after its end (its entries are tab separated)."""
    first = next((i for i, ln in enumerate(lines) if ln.strip()), 0)
    head = {}
    i = first + 1
    while i < len(lines) and not _is_end(lines[i]):
        parts = lines[i].split("\t")
        if parts and parts[0].strip():
            head[parts[0].strip()] = parts[1].strip() if len(parts) > 1 else ""
        i += 1
    if i >= len(lines):
        raise ParameterError(label, f"file header has no {LVM_END_OF_HEADER}")
    separator = "," if head.get("Separator", "Tab").lower().startswith("comma") else "\t"
    layout = LvmLayout(separator, head.get("Decimal_Separator", ".") or ".", head.get("X_Columns", "One").strip().lower())
    return layout, i + 1


def lvm_segment_header(lines: list[str], start: int, separator: str, label: str) -> tuple[dict, int | None, int]:
    """The first segment's header from line index ``start``: ``{key: its cells}``, the file line of its first
    entry (None: empty) and the index of the line after its end."""
    seg: dict[str, list[str]] = {}
    seg_line = None
    i = start
    while i < len(lines) and not _is_end(lines[i]):
        parts = [c.strip() for c in lines[i].split(separator)]
        if parts and parts[0]:
            seg[parts[0]] = parts[1:]
            seg_line = seg_line or i + 1
        i += 1
    if i >= len(lines):
        raise ParameterError(label, f"has no segment header ending in {LVM_END_OF_HEADER} (a file header only)")
    return seg, seg_line, i + 1


def lvm_column_names(lines: list[str], start: int, separator: str, label: str) -> tuple[list[str], int]:
    """The row of column names, the first non-blank line from index ``start``, and its index."""
    i = start
    while i < len(lines) and not lines[i].strip():
        i += 1
    if i >= len(lines):
        raise ParameterError(label, "has no data after its headers")
    return [c.strip() for c in lines[i].split(separator)], i


def lvm_channel(names: list[str], x_columns: str, where: str, row: str) -> LvmChannel:
    """The channel read (``tip_m`` if there is one, else the first) and its ``X_Value`` column; ``where`` and
    ``row`` (the names' line and its text) for the messages."""
    has_x = bool(names) and names[0] == "X_Value"
    if not has_x and x_columns != "no":
        raise ParameterError(where, f"expected the column names (X_Value, channels) after the "
                                    f"segment header, got {row[:60]!r}")
    chans = [(j, n) for j, n in enumerate(names) if n and n not in ("X_Value", "Comment")]
    if has_x and x_columns == "multi":
        chans = [(j, n) for j, n in chans if j > 0 and names[j - 1] == "X_Value"] or chans
    if not chans:
        raise ParameterError(where, "has no channel column")
    jc = next((j for j, n in chans if n == "tip_m"), chans[0][0])
    jx = max((j for j in range(jc) if names[j] == "X_Value"), default=None) if has_x else None
    return LvmChannel(jc, jx, has_x)


def lvm_number(cell: str, where: str, decimal: str) -> float:
    """A cell read with the file's decimal separator."""
    cell = cell.strip()
    return cell_number(cell, where, text=cell.replace(decimal, ".") if decimal != "." else cell)


def lvm_samples(lines: list[str], start: int, layout: LvmLayout, channel: LvmChannel, names: list[str],
                label: str) -> tuple[np.ndarray, list[float], list[int]]:
    """The channel's samples of the first segment from line index ``start``, the ``X_Value`` times read (those
    not blank) and the file line of each sample; a second segment ends the reading."""
    sep, jc, jx = layout.separator, channel.signal, channel.time
    t_read: list[float] = []
    y_read: list[float] = []
    data_lines: list[int] = []
    for k in range(start, len(lines)):
        ln = lines[k]
        if not ln.strip():
            continue
        if _is_end(ln) or ln.split(sep)[0].strip() == "Channels":
            break                                  # a second segment: only the first is read
        cells = ln.split(sep)
        where = f"{label}:{k + 1}"
        if len(cells) <= jc:
            raise ParameterError(where, f"has {len(cells)} columns, the column names have {len(names)}")
        y_read.append(lvm_number(cells[jc], f"{where}: {names[jc]}", layout.decimal))
        if jx is not None and cells[jx].strip():
            t_read.append(lvm_number(cells[jx], f"{where}: X_Value", layout.decimal))
        data_lines.append(k + 1)
        if len(y_read) > MAX_SAMPLES:
            raise ParameterError(label, f"has more than {MAX_SAMPLES} samples")
    return np.asarray(y_read, float), t_read, data_lines


def lvm_time(n: int, t_read: list[float], seg: dict, channel: LvmChannel, decimal: str, label: str,
             header_line: int) -> np.ndarray:
    """The time [s] of ``n`` samples: the ``X_Value`` column when every sample has one, else ``X0 + i Delta_X``
    of the channel's entry of the segment header (``header_line`` names it when ``Delta_X`` is missing)."""
    if channel.time is not None and len(t_read) == n and n > 0:
        return np.asarray(t_read, float)
    col = channel.signal - (1 if channel.has_x else 0)

    def entry(key: str, default: float | None = None) -> float:
        vals = seg.get(key)
        if not vals:
            if default is None:
                raise ParameterError(f"{label}:{header_line}", f"segment header has no {key} "
                                                               "and the data no X_Value column")
            return default
        k = min(max(col, 0), len(vals) - 1)
        return lvm_number(vals[k] or vals[0], f"{label}: {key}", decimal)

    dx = entry("Delta_X")
    x0 = entry("X0", 0.0)
    if not dx > 0:
        raise ParameterError(f"{label}: Delta_X", f"must be > 0, got {dx}")
    return x0 + dx * np.arange(n)


def lvm_raw(text: str, label: str) -> RawRecord:
    """The first segment of a LabVIEW measurement with its headers: the steps above in order."""
    lines = text.splitlines()
    layout, i = lvm_file_header(lines, label)
    seg, seg_line, i = lvm_segment_header(lines, i, layout.separator, label)
    names, i = lvm_column_names(lines, i, layout.separator, label)
    channel = lvm_channel(names, layout.x_columns, f"{label}:{i + 1}", lines[i])
    y, t_read, data_lines = lvm_samples(lines, i + 1, layout, channel, names, label)
    t = lvm_time(y.size, t_read, seg, channel, layout.decimal, label, seg_line or i + 1)
    return RawRecord(t, y, data_lines, "X_Value" if channel.time is not None else "time", "s",
                     {"format": "LabVIEW measurement", "signal_column": names[channel.signal]})


def lvm_file_raw(text: str, label: str, where: str, time_column, signal_column) -> RawRecord:
    """An ``.lvm`` file of any of its three forms: with its headers (:func:`lvm_raw`; ``time_column`` and
    ``signal_column`` refused), with its file header only or with none (read as delimited columns)."""
    lines = text.splitlines()
    ends = [k for k, ln in enumerate(lines) if _is_end(ln)]
    has_header = lvm_has_header(text)
    if has_header and len(ends) == 1:
        # the file header only, no segment header (LabVIEW's one-header option): the columns after it,
        # the header's lines blanked so that messages keep the file's line numbers
        body = "\n".join([""] * (ends[0] + 1) + lines[ends[0] + 1:])
        raw = text_raw(body, label, where, time_column, signal_column)
        raw.notes["format"] = "LabVIEW text with its file header only, read as columns"
        return raw
    if has_header:
        for key, v in (("time_column", time_column), ("signal_column", signal_column)):
            if v is not None:
                raise ParameterError(f"{where}.{key}", f"applies to text records; {label} is a LabVIEW "
                                                       "measurement with its header (time X_Value or X0, Delta_X)")
        return lvm_raw(text, label)
    raw = text_raw(text, label, where, time_column, signal_column)
    raw.notes["format"] = "LabVIEW text without its header block, read as columns"
    return raw
