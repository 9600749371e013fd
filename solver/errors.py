"""The error every front end reports by the parameter's name; importable without numpy, so that
``cablelink --help`` starts without it (solver.parameters re-exports it)."""
from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A parameter is missing, unknown or outside its domain.

    ``name`` is the parameter's CONVENTIONS.md name, so front ends can report
    the field (CLI message, API 422 ``loc``).
    """

    def __init__(self, name: str, reason: str):
        self.name = name
        self.reason = reason
        super().__init__(f"{name}: {reason}")

    def __reduce__(self):   # keep name and reason across processes (the API's worker pool)
        return (self.__class__, (self.name, self.reason))
