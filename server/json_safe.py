"""JSON answers of every front end (CLI, API, reports) go through :func:`json_safe`."""
from __future__ import annotations

import math
from typing import Any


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
