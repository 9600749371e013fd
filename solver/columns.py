r"""Delimited text records as loggers write them: the delimiter, the header, the time and signal columns.

A record file of text (``.csv``, ``.txt``, ``.tsv``, ``.dat``, a header-less
``.lvm``) is read in four steps, each stated in the record's ``reading``
notes (docs/conventions.md, "Reading records"):

1. **Text**: UTF-8, a byte-order mark dropped. Delimiter: tab, semicolon,
   comma or whitespace, the one that splits the first data lines into equal
   fields with the most numbers (at least two; a tie goes in that order, so
   ``0,5;1,5`` is two numbers with decimal commas); with tab, semicolon or whitespace a
   decimal comma (``0,005``) is read as a point.
2. **Data and header**: the data start at the first line from which
   :data:`DATA_RUN` consecutive lines split into the same fields, at least two
   of them numbers; lines before it that are not the header (an Arduino's
   ``Initializing...``, comments, a logger's banner) are skipped and counted.
   The header is the line just before the data if it has as many fields and is
   not numbers. Lines starting with ``#`` and blank lines are skipped anywhere.
3. **Columns**: ``time_column`` and ``signal_column`` (a name as the header
   writes it, case and surrounding blanks ignored, or a 0-based index) when
   given; otherwise the time is the one column whose header names time
   (:func:`time_header_unit`), or, when no header names it, the first of two
   numeric columns when it rises; the signal is ``tip_m`` if there is such a column, else the
   one other numeric column, else (several) the one with the most vibration
   energy (variance about a fitted line), said in the notes with every
   column's share. Columns of a magnitude (``Absolute``, ``norm``) are only
   taken when named: a rectified signal doubles frequencies.
4. **Time unit**: ``time_unit`` when given, else the unit the header writes
   (``Time (s)``, ``t [ms]``, ``time_us``, ``micros``, ``millis``), else
   seconds; never guessed from the numbers, which the caller only checks for a
   plausible rate (:func:`solver.records.check_rate`).

Every problem is a :class:`solver.parameters.ParameterError` naming the file
and line, or the manifest key and the fix.
"""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field

import numpy as np

from .parameters import ParameterError

__all__ = ["TIME_UNITS", "TextTable", "read_text_table", "time_header_unit", "choose_columns", "DATA_RUN"]

#: seconds per unit of a time column (manifest key ``time_unit``)
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: consecutive lines of equal fields (two numbers or more) that mark the start of the data
DATA_RUN = 3
_DELIMITERS = ("\t", ";", ",", None)           # None: runs of whitespace
_DELIMITER_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}
_UNIT_WORDS = {"s": "s", "sec": "s", "secs": "s", "seconds": "s", "second": "s", "ms": "ms", "msec": "ms",
               "millis": "ms", "milliseconds": "ms", "us": "us", "µs": "us", "μs": "us", "usec": "us", "micros": "us",
               "microseconds": "us", "ns": "ns", "nsec": "ns", "nanos": "ns", "nanoseconds": "ns"}
_TIME_WORDS = ("time", "t", "timestamp", "time stamp", "time_stamp", "timestamps", "zeit", "x_value", "elapsed",
               "elapsed time", "millis", "micros", "nanos", "seconds", "sec", "secs")
_MAGNITUDE = re.compile(r"\b(absolute|abs|magnitude|norm|total)\b", re.IGNORECASE)


def time_header_unit(name: str) -> tuple[bool, str | None]:
    """``(names_time, unit)`` of a column header: ``"Time (s)"`` -> (True, "s"), ``"micros"`` -> (True, "us"),
    ``"time_ms"`` -> (True, "ms"), ``"t"`` -> (True, None), ``"Acceleration x (m/s^2)"`` -> (False, None)."""
    low = name.strip().strip('"').strip().lower()
    unit = None
    m = re.search(r"[\(\[]\s*([a-zµμ]+)\s*[\)\]]\s*$", low)
    base = low
    if m:
        unit = _UNIT_WORDS.get(m.group(1))
        base = low[: m.start()].strip()
    else:
        m = re.match(r"^(.*?)[ _\-]([a-zµμ]+)$", low)
        if m and m.group(2) in _UNIT_WORDS and m.group(1).strip():
            unit, base = _UNIT_WORDS[m.group(2)], m.group(1).strip()
    if base in ("millis", "micros", "nanos", "seconds", "sec", "secs"):
        unit = unit or _UNIT_WORDS[base]
    names_time = base in _TIME_WORDS or base.startswith("time") and not base.startswith(("times of", "timer "))
    return bool(names_time), (unit if names_time else None)


def _fields(line: str, delimiter):
    if delimiter is None:
        return line.split()
    if '"' not in line:                   # the common case, ten times faster than the csv module
        return [c.strip() for c in line.split(delimiter)]
    return [c.strip() for c in next(csv.reader([line], delimiter=delimiter))]


def _number(cell: str, decimal_comma: bool):
    cell = cell.strip().strip('"').strip()
    if decimal_comma:
        cell = cell.replace(",", ".")
    try:
        return float(cell)
    except ValueError:
        return None


@dataclass
class TextTable:
    """The columns of a delimited text record, before any column is chosen."""

    label: str
    lines: list                       # every line of the file
    delimiter: str | None
    decimal_comma: bool
    header: list | None               # column names, or None
    header_line: int | None           # 1-based
    data_start: int                   # 0-based index into lines
    n_fields: int
    numeric: list                     # per column: numbers in the first data lines
    skipped: list = field(default_factory=list)     # 1-based lines skipped before the data (not the header)
    _split: list | None = field(default=None, repr=False)

    @property
    def names(self) -> list:
        return self.header if self.header is not None else [f"column {j}" for j in range(self.n_fields)]

    def column(self, j: int, name: str) -> tuple[np.ndarray, list]:
        """Column ``j`` as numbers and the 1-based line of each; a cell that is not a finite number is refused
        with its line. A last line cut short (a logger stopped mid-line) is left out."""
        out, where = [], []
        data = self._rows()
        for pos, (k, cells) in enumerate(data):
            if len(cells) != self.n_fields:
                if pos == len(data) - 1 and len(cells) < self.n_fields:
                    break
                raise ParameterError(f"{self.label}:{k + 1}", f"has {len(cells)} fields, the data above have "
                                                              f"{self.n_fields} ({_DELIMITER_NAMES[self.delimiter]}"
                                                              " separated)")
            v = _number(cells[j], self.decimal_comma)
            if v is None:
                raise ParameterError(f"{self.label}:{k + 1}", f"{name} is not a number: {cells[j]!r}")
            if not math.isfinite(v):
                raise ParameterError(f"{self.label}:{k + 1}", f"{name} is {cells[j]} (NaN or infinite)")
            out.append(v)
            where.append(k + 1)
        return np.asarray(out, float), where

    def _rows(self) -> list:
        """``(index, cells)`` of every data line, split once."""
        if self._split is None:
            self._split = [(k, _fields(ln, self.delimiter))
                           for k, ln in enumerate(self.lines[self.data_start:], start=self.data_start)
                           if ln.strip() and not ln.lstrip().startswith("#")]
        return self._split

    def notes(self) -> dict:
        return {"delimiter": _DELIMITER_NAMES[self.delimiter], "decimal_comma": self.decimal_comma,
                "header_line": self.header_line, "columns": self.names, "data_line": self.data_start + 1,
                "skipped_lines": len(self.skipped),
                "skipped_first": self.lines[self.skipped[0] - 1][:60] if self.skipped else None}


def read_text_table(text: str, label: str) -> TextTable:
    """The delimiter, header and data start of a delimited text record (steps 1-2 of the module's rules)."""
    lines = text.lstrip("\ufeff").splitlines()
    content = [k for k, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    best = None
    for delimiter in _DELIMITERS:
        parsed = {}

        def shape(k, delimiter=delimiter, parsed=parsed):
            if k not in parsed:
                cells = _fields(lines[k], delimiter)
                comma = delimiter != "," and any("," in c for c in cells) and not any("." in c for c in cells)
                nums = [_number(c, comma) is not None for c in cells]
                parsed[k] = (len(cells), nums, comma)
            return parsed[k]

        for pos in range(len(content)):
            run = content[pos:pos + DATA_RUN]
            if len(run) < min(DATA_RUN, len(content)):
                break
            shapes = [shape(k) for k in run]
            n, nums, comma = shapes[0]
            if n >= 2 and sum(nums) >= 2 and all(s[0] == n and s[1] == nums for s in shapes):
                if best is None or sum(nums) > sum(best[3]):     # most numeric columns; ties: tab, ;, comma, blanks
                    best = (delimiter, n, pos, nums, comma)
                break
    if best is None:
        raise ParameterError(label, "has no data: no run of lines with two or more numbers in equal columns "
                                    "(comma, tab, semicolon or whitespace separated)")
    delimiter, n, pos, nums, comma = best
    start = content[pos]
    header, header_line = None, None
    if pos > 0:
        prev = content[pos - 1]
        cells = _fields(lines[prev], delimiter)
        if len(cells) == n and not any(_number(c, comma) is not None for c in cells):
            header = [c.strip().strip('"').strip() for c in cells]
            header[0] = header[0].lstrip("\ufeff")
            header_line = prev + 1
    skipped = [k + 1 for k in content[:pos] if header_line is None or k + 1 != header_line]
    return TextTable(label=label, lines=lines, delimiter=delimiter, decimal_comma=comma, header=header,
                     header_line=header_line, data_start=start, n_fields=n, numeric=nums, skipped=skipped)


def _resolve(table: TextTable, value, key: str, where: str) -> int:
    """The index of the column ``value`` (a name or a 0-based index) names, or a ParameterError with the fix."""
    names = table.names
    listed = ", ".join(f"{j}: {n}" for j, n in enumerate(names))
    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise ParameterError(f"{where}.{key}", f"must be a column name or a 0-based index, got {value!r}")
    if isinstance(value, int):
        if not 0 <= value < len(names):
            raise ParameterError(f"{where}.{key}", f"{table.label} has no column {value} (it has {len(names)}: "
                                                   f"{listed}); set {key} to one of them")
        return value
    want = value.strip().lower()
    hits = [j for j, n in enumerate(table.header or []) if n.strip().lower() == want]
    if not hits:
        raise ParameterError(f"{where}.{key}", f"{table.label} has no column {value!r} (columns {listed}); "
                                               f"set {key} to one of them or a 0-based index")
    return hits[0]


def _energy(y: np.ndarray) -> float:
    """Vibration energy of a column: its variance about a fitted straight line (an offset or a slow drift
    is no vibration)."""
    i = np.arange(y.size, dtype=float)
    if y.size < 3:
        return 0.0
    coef = np.polyfit(i, y, 1)
    return float(np.var(y - np.polyval(coef, i)))


def _rises(table: TextTable) -> bool:
    t = table.column(0, table.names[0])[0]
    return t.size > 1 and bool(np.all(np.diff(t) > 0))


def choose_columns(table: TextTable, time_column=None, signal_column=None, where: str = "record") -> dict:
    """The time and signal columns (step 3) and the unit the header gives the time (step 4):
    ``{"time": j, "signal": j, "time_name", "signal_name", "header_unit", "choice"}``, ``choice`` a sentence
    when the signal was picked among several columns."""
    names = table.names
    numeric = [j for j in range(table.n_fields) if table.numeric[j]]
    listed = ", ".join(f"{j}: {n}" for j, n in enumerate(names))
    if time_column is not None:
        jt = _resolve(table, time_column, "time_column", where)
    else:
        named = [j for j, n in enumerate(table.header or []) if time_header_unit(n)[0] and j in numeric]
        if "time_s" in (table.header or []):
            named = [table.header.index("time_s")]
        if len(named) == 1:
            jt = named[0]
        elif len(named) > 1:
            raise ParameterError(f"{where}.time_column", f"{table.label} has {len(named)} time columns "
                                                         f"({', '.join(names[j] for j in named)}); set time_column")
        elif table.n_fields == 2 and numeric == [0, 1] and _rises(table):
            jt = 0                        # two columns, the first rising: time (a header naming no time aside)
        else:
            raise ParameterError(f"{where}.time_column", f"{table.label}: no column names the time (columns "
                                                         f"{listed}); set time_column (a name or a 0-based index)")
    if not table.numeric[jt]:
        raise ParameterError(f"{where}.time_column", f"column {names[jt]!r} of {table.label} is not numbers "
                                                     f"(line {table.data_start + 1}: "
                                                     f"{table.lines[table.data_start][:50]!r}); set time_column "
                                                     "to the column of times in s, ms, us or ns")
    choice = None
    if signal_column is not None:
        js = _resolve(table, signal_column, "signal_column", where)
        if js == jt:
            raise ParameterError(f"{where}.signal_column", f"is the time column {names[jt]!r}; set it to another")
    else:
        others = [j for j in numeric if j != jt]
        if table.header is not None and "tip_m" in table.header:
            others = [table.header.index("tip_m")]
        plain = [j for j in others if not _MAGNITUDE.search(names[j])] or others
        if not plain:
            raise ParameterError(f"{where}.signal_column", f"{table.label} has no numeric column beside the time "
                                                           f"(columns {listed})")
        if len(plain) == 1:
            js = plain[0]
        else:
            energy = {j: _energy(table.column(j, names[j])[0]) for j in plain}
            js = max(plain, key=lambda j: energy[j])
            total = sum(energy.values()) or 1.0
            left = [names[j] for j in others if j not in plain]
            choice = (f"signal column {names[js]!r} taken of {len(plain)}: the most vibration energy (variance about "
                      "a line: " + ", ".join(f"{names[j]} {100 * energy[j] / total:.0f} %" for j in plain) + ")"
                      + (f"; {', '.join(left)} left out (a magnitude rectifies the signal)" if left else "")
                      + "; set signal_column to choose another")
    if not table.numeric[js]:
        raise ParameterError(f"{where}.signal_column", f"column {names[js]!r} of {table.label} is not numbers; "
                                                       "set signal_column to a numeric column")
    header_unit = time_header_unit(names[jt])[1] if table.header is not None else None
    return {"time": jt, "signal": js, "time_name": names[jt], "signal_name": names[js], "header_unit": header_unit,
            "choice": choice}
