"""Every cap the solver, the command line and the REST API apply, in one settings object read once from the
environment (docs/conventions.md, "Limits").

Caps that protect the same thing are one field (the output samples of one simulation on this machine: the
simulator's and ``cablelink simulate``'s); caps that protect different things keep their own field named for
it (a classroom server's request, each of a robustness sweep's many runs). ``CABLELINK_LIMIT_<FIELD>`` (upper
case) overrides a field when the process starts, e.g. ``CABLELINK_LIMIT_REQUEST_SAMPLES=1000000``.

Pure Python (no numpy): ``cablelink --help`` may import it.
"""
from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

from .errors import ParameterError, check_known

__all__ = ["Limits", "LIMITS", "ENVIRONMENT_PREFIX", "check_samples", "check_steps"]

#: the environment variables' prefix: ``CABLELINK_LIMIT_RUN_SAMPLES`` sets :attr:`Limits.run_samples`
ENVIRONMENT_PREFIX = "CABLELINK_LIMIT_"


@dataclass(frozen=True)
class Limits:
    """The caps, each named for what it protects (its ``metadata["doc"]``: docs/conventions.md's "Limits" table,
    :func:`markdown_table`)."""

    model_modes: int = field(default=60, metadata={"doc": "modes of the time simulator's modal model "
                                                          "(solver.simulation, `cablelink simulate/shape --modes`)"})
    frequency_modes: int = field(default=200, metadata={"doc": "modes of the frequency solver (`cablelink freq --modes`, "
                                                               "solver.frequencies)"})
    request_modes: int = field(default=50, metadata={"doc": "modes one API request may ask for (frequencies, sweeps, "
                                                            "batches, a simulation's `options.modes`)"})
    run_samples: int = field(default=20_000_000, metadata={"doc": "output samples (duration x fs) of one simulation on "
                                                                  "this machine: the simulator's and `cablelink simulate`'s "
                                                                  "(six float64 columns: about 1 GB)"})
    run_steps: int = field(default=50_000_000, metadata={"doc": "integration steps (duration / max_step) of one simulation"})
    min_step_s: float = field(default=1e-6, metadata={"doc": "the smallest integration step of one simulation [s]"})
    sweep_run_samples: int = field(default=2_000_000, metadata={"doc": "output samples of each run of `cablelink shape` "
                                                                       "(a robustness sweep runs dozens)"})
    request_samples: int = field(default=200_000, metadata={"doc": "output samples (duration x fs) of one API "
                                                                   "simulation (a shared classroom server)"})
    request_steps: int = field(default=20_000, metadata={"doc": "integration steps (duration / max_step) of one API "
                                                                "simulation"})
    request_min_step_s: float = field(default=1e-4, metadata={"doc": "the smallest `options.max_step` of one API "
                                                                     "simulation [s]"})
    request_frame_fps: float = field(default=120.0, metadata={"doc": "the largest `options.frame_fps` of one API "
                                                                     "simulation [1/s]"})

    @classmethod
    def from_environment(cls, environ: Mapping[str, str] | None = None) -> "Limits":
        """The defaults with every ``CABLELINK_LIMIT_<FIELD>`` of ``environ`` (default: ``os.environ``) over them;
        a value that is not a positive number (a whole one for a count) is a ParameterError naming the variable."""
        environ = os.environ if environ is None else environ
        known = {f"{ENVIRONMENT_PREFIX}{f.name.upper()}": f for f in fields(cls)}
        check_known((k for k in environ if k.startswith(ENVIRONMENT_PREFIX)), known, what="limit")
        values: dict = {}
        for variable, f in known.items():
            if variable not in environ:
                continue
            text = environ[variable]
            try:
                value = float(text)
            except ValueError:
                raise ParameterError(variable, f"must be a number, got {text!r}") from None
            whole = f.type in (int, "int")
            if not (math.isfinite(value) and value > 0) or (whole and value != int(value)):
                raise ParameterError(variable, f"must be a positive {'whole ' if whole else ''}number, got {text!r}")
            values[f.name] = int(value) if whole else value
        return cls(**values)

    def check_modes(self, name: str, modes, cap: int) -> int:
        """``modes`` as an integer from 1 to ``cap`` (one of this object's mode caps), or a ParameterError naming
        ``name`` in the words every front end uses."""
        if isinstance(modes, bool) or not isinstance(modes, numbers.Integral):
            raise ParameterError(name, f"must be an integer from 1 to {cap}, got {modes!r}")
        if not 1 <= int(modes) <= cap:
            raise ParameterError(name, f"must be from 1 to {cap}, got {modes}")
        return int(modes)


def check_samples(duration: float, fs: float, cap: float, name: str = "fs") -> None:
    """The output samples ``duration x fs`` of one simulation within ``cap`` (a :class:`Limits` field), or a
    ParameterError naming ``name``, in the words every front end uses."""
    if duration * fs > cap:
        raise ParameterError(name, f"duration x fs = {duration * fs:.3g} samples is over the limit of {cap:.3g}")


def check_steps(duration: float, step: float, cap: float, min_step: float, name: str = "max_step") -> None:
    """An integration step ``step`` [s] of at least ``min_step`` that leaves at most ``cap`` steps in
    ``duration`` [s], or a ParameterError naming ``name``, in the words every front end uses."""
    if not step >= min_step:
        raise ParameterError(name, f"must be >= {min_step:g} s, got {step:g}")
    if duration / step > cap:
        raise ParameterError(name, f"duration / max_step = {duration / step:.3g} steps is over the limit of {cap:.3g}")


#: the limits of this process, read once when it starts
LIMITS = Limits.from_environment()


#: the markers around the generated limits table in docs/conventions.md
DOCS_BEGIN = "<!-- generated from solver/limits.py (tests/solver/test_parameter_table.py --write); do not edit -->"
DOCS_END = "<!-- end of the generated limits table -->"


def markdown_table() -> str:
    """The conventions' limits table (docs/conventions.md, "Limits"): each cap, its default, its variable."""
    lines = [DOCS_BEGIN, "| limit | default | environment variable | what it caps |", "|---|---|---|---|"]
    for f in fields(Limits):
        lines.append(f"| `{f.name}` | {f.default:g} | `{ENVIRONMENT_PREFIX}{f.name.upper()}` | {f.metadata['doc']} |")
    lines.append(DOCS_END)
    return "\n".join(lines)
