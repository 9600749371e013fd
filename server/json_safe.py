"""JSON answers of every front end (CLI, API, reports) go through :func:`json_safe`."""
from __future__ import annotations

import json
import math
from json.encoder import encode_basestring_ascii as _string
from typing import Any

import numpy as np


def json_safe(obj: Any) -> Any:
    """JSON cannot hold inf/NaN: both become null (``k_hub = inf`` is "clamped"); arrays become lists."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if hasattr(obj, "tolist"):
        return json_safe(obj.tolist())
    return obj


def json_text(obj: Any) -> str:
    """``json.dumps(json_safe(obj), indent=2, allow_nan=False)``, the same text, fast for long lists of numbers.

    The standard library's encoder writes an indented answer in pure Python (its C encoder serves
    only ``indent=None``): 1.2 s for the 300 000 numbers of a 20 000-point sweep. Here a list of
    plain numbers is written by one ``join`` of ``float.__repr__`` (the very function ``json`` uses
    for a float, so the same digits); everything else falls back to ``json.dumps``, re-indented.
    """
    out: list[str] = []
    _write(obj, "\n", out)
    return "".join(out)


def _fallback(obj: Any, newline: str) -> str:
    return json.dumps(json_safe(obj), indent=2, allow_nan=False).replace("\n", newline)


def _write(obj: Any, newline: str, out: list) -> None:
    """Append ``obj`` at the indentation ``newline`` ("\\n" and the spaces before its own lines)."""
    inner = newline + "  "
    if type(obj) is dict and obj and all(type(k) is str for k in obj):
        out.append("{" + inner)
        for i, (key, value) in enumerate(obj.items()):
            out.append(("," + inner if i else "") + _string(key) + ": ")
            _write(value, inner, out)
        out.append(newline + "}")
    elif type(obj) in (list, tuple) and obj:
        numbers = _numbers(obj, "," + inner)
        if numbers is not None:
            out.append("[" + inner + numbers + newline + "]")
            return
        if all(type(row) is list and row for row in obj):       # a table (a sweep's rows): one join
            deeper = inner + "  "
            rows = [_numbers(row, "," + deeper) for row in obj]
            if None not in rows:
                out.append("[" + inner + ("," + inner).join(["[" + deeper + r + inner + "]" for r in rows]) + newline + "]")
                return
        out.append("[" + inner)
        for i, value in enumerate(obj):
            if i:
                out.append("," + inner)
            _write(value, inner, out)
        out.append(newline + "]")
    elif type(obj) is np.ndarray and obj.size:
        _write(obj.tolist(), newline, out)
    else:
        out.append(_fallback(obj, newline))


def _numbers(items, separator: str) -> str | None:
    """The items' JSON texts joined by ``separator`` if all are floats (non-finite written null,
    as :func:`json_safe` does) or plain ints; None otherwise."""
    try:
        text = separator.join(map(float.__repr__, items))
    except TypeError:               # an int (or anything else) among them
        if not all(type(x) is int or isinstance(x, float) for x in items):
            return None
        text = separator.join(float.__repr__(x) if isinstance(x, float) else int.__repr__(x) for x in items)
    if "n" in text:                 # nan, inf, -inf (a finite float's repr has no "n")
        text = separator.join("null" if t in ("nan", "inf", "-inf") else t for t in text.split(separator))
    return text
