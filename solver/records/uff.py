"""Universal File Format records (``.uff``, ``.unv``): the first time response of dataset 58."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..parameters import ParameterError
from .files import RawRecord, check_file, readable

__all__ = ["uff_raw"]


def uff_raw(path: Path, label: str) -> RawRecord:
    """The first dataset 58 with a time response (``func_type`` 1) of a Universal File, time in seconds."""
    import pyuff

    path = Path(path)
    label = label or path.name
    with readable(label):
        check_file(path, label)
        with open(path, "rb"):
            pass
    chosen = _time_response(_datasets_58(pyuff, path, label), label)
    data = chosen.get("data")
    if data is None:
        raise ParameterError(label, "dataset 58 holds no data")
    y = np.asarray(data, dtype=complex if np.iscomplexobj(data) else float)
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
    return RawRecord(t, y.astype(float), None, "time", "s", {"format": "Universal File dataset 58"})


def _datasets_58(pyuff, path: Path, label: str) -> list:
    """Every dataset 58 of the file, or a ParameterError naming the datasets it has instead."""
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
    return [sets] if isinstance(sets, dict) else list(sets)


def _time_response(sets: list, label: str) -> dict:
    """The first of ``sets`` holding a time response (``func_type`` 1)."""
    for s in sets:
        if int(s.get("func_type", 1)) == 1:
            return s
    raise ParameterError(label, "has no dataset 58 with a time response (func_type 1)")
