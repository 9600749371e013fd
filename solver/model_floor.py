"""Calibration's relative model-error floor [%]: its default and its check, below both the manifest reader
(:mod:`solver.records`, which reads a manifest's ``model_floor_pct``) and the calibration
(:mod:`solver.calibration.observations`, which adds it to every frequency's standard error and says why 0.05 %),
so that neither imports the other for it."""
from __future__ import annotations

from .parameters import ParameterError, check_number

__all__ = ["DEFAULT_MODEL_FLOOR_PCT", "check_model_floor"]

#: default relative model-error floor [%] added to every frequency's standard error
#: (justified in :mod:`solver.calibration.observations`)
DEFAULT_MODEL_FLOOR_PCT = 0.05


def check_model_floor(value, name: str = "model_floor_pct") -> float:
    """The relative model-error floor [%] as a float in [0, 100), or a ParameterError naming ``name``."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise ParameterError(name, f"must be a number (a relative floor in %), got {value!r}") from None
    value = check_number(name, value)
    if not 0.0 <= value < 100.0:
        raise ParameterError(name, f"must be between 0 and 100 %, got {value:g}")
    return value
