"""A record file as text, and its samples before any check of the time axis: the limits, the formats by suffix,
one line for every problem of opening a file, a cell read as a number (docs/conventions.md, "Reading records")."""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..parameters import ParameterError

__all__ = ["MAX_SAMPLES", "MAX_FILE_BYTES", "RECORD_SUFFIXES", "TEXT_SUFFIXES", "RECORD_COLUMNS", "RawRecord",
           "readable", "check_file", "read_text", "cell_number", "line_of"]

#: most samples a record may hold
MAX_SAMPLES = 2_000_000
#: largest record file read [bytes]
MAX_FILE_BYTES = 200_000_000
#: the record files read, by suffix
RECORD_SUFFIXES = (".csv", ".txt", ".tsv", ".dat", ".uff", ".unv", ".lvm")
#: record files read as delimited text (:mod:`solver.columns`); ``.lvm`` too when it has no LabVIEW header
TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")
#: the columns of the project's own CSV record (docs/conventions.md), time and tip displacement; a file with other
#: columns is read by the rules of :mod:`solver.columns` (``time_column``, ``signal_column``)
RECORD_COLUMNS = ("time_s", "tip_m")


@dataclass
class RawRecord:
    """A record file's time column (in its own unit) and signal, before any check of the time axis."""

    t: np.ndarray
    y: np.ndarray
    lines: list | None                 # 1-based file line of each sample (None: samples are numbered)
    time_name: str = "time_s"
    header_unit: str | None = None      # the time unit the file states ("s" for formats in seconds)
    notes: dict = field(default_factory=dict)


@contextmanager
def readable(label: str):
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


def check_file(path: Path, label: str) -> None:
    """A ParameterError naming ``label`` when ``path`` is a folder or larger than :data:`MAX_FILE_BYTES`."""
    if path.is_dir():
        raise ParameterError(label, "is a folder, not a record file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ParameterError(label, f"is {size} bytes, more than the {MAX_FILE_BYTES} allowed")


def read_text(path: Path, label: str) -> str:
    """The UTF-8 text of a file (a byte-order mark dropped), every problem one ParameterError naming ``label``."""
    with readable(label):
        check_file(path, label)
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


def line_of(raw: RawRecord, i: int, label: str) -> str:
    """Where sample ``i`` is: ``label:LINE`` when the file's lines are known, else ``label:sample i``."""
    if raw.lines is not None and 0 <= i < len(raw.lines):
        return f"{label}:{raw.lines[i]}"
    return f"{label}:sample {i}"
