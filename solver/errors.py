"""The error every front end reports by the parameter's name; importable without numpy, so that
``cablelink --help`` starts without it (solver.parameters re-exports it)."""
from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable

__all__ = ["ParameterError", "SolverError", "refusal", "unknown_name", "check_known"]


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



class SolverError(ParameterError):
    """Valid parameters whose frequencies cannot be computed to full precision (never a wrong number)."""

def refusal(err: ParameterError) -> str:
    """The one sentence of a refusal, ``<name>: <reason>``: the CLI's line after ``cablelink: error:`` and the
    API's 422 ``msg``, the same words (docs/conventions.md, "Hints and refusals")."""
    return f"{err.name}: {err.reason}"


def unknown_name(field: str, name: str, known: Iterable[str], what: str = "parameter") -> ParameterError:
    """The one refusal of a name that is not known, in the same words from every front end (CLI, API, manifests):
    ``<field>: unknown <what> '<name>' (did you mean X? known: a, b, c)``, the guess when one is close (the same
    name in another case, else difflib's nearest)."""
    known = tuple(known)
    lower = {k.lower(): k for k in known}
    near = [lower[name.lower()]] if name.lower() in lower else \
        [lower[m] for m in difflib.get_close_matches(name.lower(), list(lower), n=1, cutoff=0.6)]
    hint = f"did you mean {near[0]}? " if near else ""
    return ParameterError(field, f"unknown {what} {name!r} ({hint}known: {', '.join(known)})")


def check_known(names: Iterable[str], known: Iterable[str], what: str = "parameter", *,
                field_of: Callable[[str], str] = lambda name: name) -> None:
    """Every name of ``names`` in ``known``, or :func:`unknown_name` of the first that is not (its field
    ``field_of(name)``: the name itself by default)."""
    known = tuple(known)
    for name in names:
        if name not in known:
            raise unknown_name(field_of(name), name, known, what)
