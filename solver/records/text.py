"""Delimited text records (CSV, TSV, a logger's ``.txt``/``.dat``) read by the rules of :mod:`solver.columns`."""
from __future__ import annotations

from ..parameters import ParameterError
from .files import MAX_SAMPLES, RawRecord

__all__ = ["text_raw"]


def text_raw(text: str, label: str, where: str, time_column, signal_column) -> RawRecord:
    """The time and signal columns of a delimited text (``time_column``, ``signal_column``: a name, an index or
    None, chosen by :func:`solver.columns.choose_columns`); ``where`` names the manifest's record."""
    from ..columns import choose_columns, read_text_table

    table = read_text_table(text, label)
    cols = choose_columns(table, time_column, signal_column, where)
    t, lines = table.column(cols["time"], cols["time_name"])
    y, _ = table.column(cols["signal"], cols["signal_name"])
    if y.size > MAX_SAMPLES:
        raise ParameterError(label, f"has more than {MAX_SAMPLES} samples")
    notes = {**table.notes(), "time_column": cols["time_name"], "signal_column": cols["signal_name"]}
    if cols["choice"]:
        notes["signal_choice"] = cols["choice"]
    return RawRecord(t, y, lines, cols["time_name"], cols["header_unit"], notes)
