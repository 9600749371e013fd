"""The simulator's options as one typed object (:class:`SimulationOptions`): what a request (the API's
``options``, the CLI's flags, the explorer) may set of :func:`solver.simulation.simulate`, checked once.

The rig, the manoeuvre, the duration, the output rate and the damping are given beside the options (every front
end has its own defaults for them: a scenario's); the initial state as arrays (``q0``, ``qd0``), the servo gains
and a prebuilt model are Python's only.
"""
from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from ..errors import ParameterError, check_known
from ..limits import LIMITS
from .run import simulate

__all__ = ["SimulationOptions", "DRIVES"]

#: the hub's drives: a prescribed angle, or a motor torque on Jm
DRIVES = ("angle", "torque")
#: the defaults are simulate()'s own (one default per value)
_DEFAULTS = {name: p.default for name, p in inspect.signature(simulate).parameters.items()}


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, f"must be true or false, got {value!r}")
    return value


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (math.isfinite(float(value)) and float(value) > 0):
        raise ParameterError(name, f"must be a number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class SimulationOptions:
    """The options of one simulation (:func:`solver.simulation.simulate`'s keywords of the same names), each
    field's meaning in its ``metadata["doc"]`` (the API's descriptions)."""

    modes: int = field(default=_DEFAULTS["modes"], metadata={
        "doc": "modes of the modal model (solver.limits: 1 to model_modes)"})
    profile: str | None = field(default=_DEFAULTS["profile"], metadata={
        "doc": "the hub profile replacing the scenario's (quintic, cubic, bang-bang, hold, ...)"})
    axial_softening: bool = field(default=_DEFAULTS["axial_softening"], metadata={
        "doc": "geometric softening by the cables' compression"})
    centrifugal: bool = field(default=_DEFAULTS["centrifugal"], metadata={
        "doc": "centrifugal stiffening of the rotating link"})
    rotating_frame: bool = field(default=_DEFAULTS["rotating_frame"], metadata={
        "doc": "the - rho v theta'^2 term of the rotating frame"})
    foreshortening: bool = field(default=_DEFAULTS["foreshortening"], metadata={
        "doc": "cable lengths from the foreshortened tip (the potential form of the softening)"})
    drive: str = field(default=_DEFAULTS["drive"], metadata={"doc": "a prescribed hub angle, or a motor torque on Jm"})
    max_step: float | None = field(default=_DEFAULTS["max_step"], metadata={
        "doc": "one integration step [s] throughout; null: the default step choice (0.2 % of the peak)"})
    initial_tip: float | None = field(default=_DEFAULTS["initial_tip"], metadata={
        "doc": "an initial deflection: mode 1 scaled to this tip deflection [m]"})
    frame_fps: float = field(default=_DEFAULTS["frame_fps"], metadata={
        "doc": "link-shape frames per second for the 3D explorer [1/s]"})
    frame_points: int = field(default=_DEFAULTS["frame_points"], metadata={
        "doc": "points along the link of each frame, >= 2"})

    def __post_init__(self):
        LIMITS.check_modes("modes", self.modes, LIMITS.model_modes)
        object.__setattr__(self, "modes", int(self.modes))
        if self.profile is not None and not isinstance(self.profile, str):
            raise ParameterError("profile", f"must be a profile's name, got {self.profile!r}")
        for name in ("axial_softening", "centrifugal", "rotating_frame", "foreshortening"):
            _flag(name, getattr(self, name))
        if self.drive not in DRIVES:
            raise ParameterError("drive", f"must be 'angle' or 'torque', got {self.drive!r}")
        if self.max_step is not None:
            object.__setattr__(self, "max_step", _positive("max_step", self.max_step))
        if self.initial_tip is not None:
            if isinstance(self.initial_tip, bool) or not isinstance(self.initial_tip, numbers.Real) \
                    or not math.isfinite(self.initial_tip):
                raise ParameterError("initial_tip", f"must be a finite number, got {self.initial_tip!r}")
            object.__setattr__(self, "initial_tip", float(self.initial_tip))
        object.__setattr__(self, "frame_fps", _positive("frame_fps", self.frame_fps))
        if isinstance(self.frame_points, bool) or not isinstance(self.frame_points, numbers.Integral) \
                or int(self.frame_points) < 2:
            raise ParameterError("frame_points", f"must be an integer >= 2, got {self.frame_points!r}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The options' names, in order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any], base: "SimulationOptions | None" = None) -> "SimulationOptions":
        """The options of ``options`` over ``base`` (default: the simulator's defaults); an unknown name is a
        ParameterError naming it (:func:`solver.errors.unknown_name`), a wrong value one naming its option."""
        check_known(options, cls.names(), what="simulation option")
        return cls(**{**(asdict(base) if base is not None else {}), **options})

    def keywords(self) -> dict[str, Any]:
        """The keywords of :func:`solver.simulation.simulate`."""
        return asdict(self)
