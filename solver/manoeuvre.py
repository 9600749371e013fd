"""Rest-to-rest hub manoeuvres theta(t) (paper Sect. 4, Fig. 7).

The hub turns from ``start_angle`` by ``angle`` in ``move_time`` seconds,
starting at ``start``, and is then held. Profiles (tau = (t - start)/move_time):

* ``quintic``   theta = angle (10 tau^3 - 15 tau^4 + 6 tau^5): zero velocity and
  acceleration at both ends (the default);
* ``cycloidal`` theta = angle (tau - sin(2 pi tau)/(2 pi)): zero velocity and
  acceleration at both ends, acceleration a full sine;
* ``hold``      the hub never moves (free vibration from initial conditions).

The default reproduces the paper's manoeuvre: 0 to 90 degrees in 1 s, then hold.
An unknown profile raises ``ParameterError("profile", ...)``.

:meth:`Manoeuvre.acceleration_derivatives` gives theta'' and its next three
time derivatives at a time, so the simulator can integrate the inertial
forcing exactly over a step (exact for the quintic, whose theta'' is cubic).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .limits import LIMITS
from .parameters import ParameterError, check_number

__all__ = ["HubMotion", "Manoeuvre", "PROFILES", "manoeuvre_from_table"]

PROFILES = ("quintic", "cycloidal", "hold")


class HubMotion(Protocol):
    """What the simulator reads of a hub motion: a :class:`Manoeuvre`, or a shaped command
    (:class:`cablelink.solver.shaping.ShapedManoeuvre`, which adds ``breakpoints``: the times its
    forcing changes polynomial, read by :func:`cablelink.solver.simulation.schedule.step_phases`)."""

    @property
    def start(self) -> float: ...
    @property
    def end(self) -> float: ...
    @property
    def moving(self) -> bool: ...
    @property
    def start_angle(self) -> float: ...

    def __call__(self, t): ...
    def theta(self, t): ...
    def rate(self, t: float) -> float: ...
    def acceleration_derivatives(self, t: float) -> tuple[float, float, float, float]: ...
    def to_dict(self) -> dict: ...




@dataclass(frozen=True)
class Manoeuvre:
    """A rest-to-rest hub motion followed by a hold.

    Parameters
    ----------
    profile : {"quintic", "cycloidal", "hold"}
    angle : float
        Rotation [rad] (default pi/2).
    move_time : float
        Duration of the motion [s] (default 1).
    start : float
        Time the motion starts [s] (default 0).
    start_angle : float
        Hub angle before the motion [rad] (default 0).
    """

    profile: str = "quintic"
    angle: float = math.pi / 2
    move_time: float = 1.0
    start: float = 0.0
    start_angle: float = 0.0

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ParameterError("profile", f"unknown profile {self.profile!r} (known: {', '.join(PROFILES)})")
        object.__setattr__(self, "angle", check_number("angle", self.angle))
        object.__setattr__(self, "move_time", check_number("move_time", self.move_time, positive=True))
        if self.move_time < LIMITS.min_step_s:      # (5e-324 s: t / move_time overflows)
            raise ParameterError("move_time", f"must be at least {LIMITS.min_step_s:g} s (the smallest integration "
                                              f"step), got {self.move_time:g}")
        object.__setattr__(self, "start", check_number("start", self.start))
        object.__setattr__(self, "start_angle", check_number("start_angle", self.start_angle))

    @property
    def end(self) -> float:
        """Time the hub stops [s]."""
        return self.start + (0.0 if self.profile == "hold" else self.move_time)

    @property
    def moving(self) -> bool:
        return self.profile != "hold" and self.angle != 0.0

    def __call__(self, t):
        """``(theta, theta', theta'')`` at times ``t`` (arrays like ``t``)."""
        t = np.asarray(t, dtype=float)
        th0 = self.start_angle
        if not self.moving:
            z = np.zeros_like(t)
            return z + th0, z, z
        T, A = self.move_time, self.angle
        tau = np.clip((t - self.start) / T, 0.0, 1.0)
        inside = (t > self.start) & (t < self.end)
        if self.profile == "quintic":
            dth = A / T * 30 * tau**2 * (1 - tau) ** 2
            ddth = A / T**2 * 60 * tau * (1 - tau) * (1 - 2 * tau)
        else:  # cycloidal
            w = 2 * math.pi
            dth = A / T * (1 - np.cos(w * tau))
            ddth = A / T**2 * w * np.sin(w * tau)
        return self._angle(tau), np.where(inside, dth, 0.0), np.where(inside, ddth, 0.0)

    def theta(self, t):
        """The hub angle alone at times ``t`` (``self(t)[0]`` without the rates)."""
        t = np.asarray(t, dtype=float)
        th0 = self.start_angle
        if not self.moving:
            return np.zeros_like(t) + th0
        return self._angle(np.clip((t - self.start) / self.move_time, 0.0, 1.0))

    def _angle(self, tau):
        """theta of the moving profile at normalised times ``tau`` in [0, 1] (an array)."""
        if self.profile == "quintic":
            th = ((6.0 * tau - 15.0) * tau + 10.0) * (tau * tau * tau)
        else:  # cycloidal
            w = 2 * math.pi
            th = tau - np.sin(w * tau) / w
        th *= self.angle
        th += self.start_angle
        return th

    def rate(self, t: float) -> float:
        """theta' at one time ``t`` (a float; ``self(t)[1]`` without arrays, 0 outside the motion)."""
        if not self.moving or t <= self.start or t >= self.end:
            return 0.0
        tau = (t - self.start) / self.move_time
        if self.profile == "quintic":
            return self.angle / self.move_time * 30 * tau * tau * (1 - tau) ** 2
        return self.angle / self.move_time * (1 - math.cos(2 * math.pi * tau))

    def acceleration_derivatives(self, t: float) -> tuple[float, float, float, float]:
        """theta'' and its 1st to 3rd time derivatives at ``t`` (right-hand values).

        Zero outside the motion. Steps of the simulator never straddle
        ``start`` or ``end``, so the Taylor polynomial built from these is the
        acceleration over a whole step (exactly, for the quintic).
        """
        if not self.moving or t < self.start or t >= self.end:
            return 0.0, 0.0, 0.0, 0.0
        T, A = self.move_time, self.angle
        tau = (t - self.start) / T
        if self.profile == "quintic":
            c = A / T**2 * 60
            # theta'' = c (tau - 3 tau^2 + 2 tau^3)
            return (c * (tau - 3 * tau**2 + 2 * tau**3), c / T * (1 - 6 * tau + 6 * tau**2),
                    c / T**2 * (-6 + 12 * tau), c / T**3 * 12.0)
        w = 2 * math.pi
        c = A / T**2 * w
        s, co = math.sin(w * tau), math.cos(w * tau)
        return c * s, c * w / T * co, -c * (w / T) ** 2 * s, -c * (w / T) ** 3 * co

    def to_dict(self) -> dict:
        return {"profile": self.profile, "angle": self.angle, "move_time": self.move_time,
                "start": self.start, "start_angle": self.start_angle}


def manoeuvre_from_table(table: dict | None, **overrides) -> Manoeuvre:
    """A :class:`Manoeuvre` from a scenario's ``[manoeuvre]`` table.

    Keys: ``profile``, ``angle_deg`` (or ``angle`` in rad), ``move_time``,
    ``start``, ``start_angle_deg``. ``overrides`` that are not None win.
    """
    table = dict(table or {})
    kw: dict[str, Any] = {}          # the Manoeuvre's keywords: a profile name and numbers
    known = {"profile", "angle", "angle_deg", "move_time", "start", "start_angle_deg", "start_angle"}
    for key in table:
        if key not in known:
            raise ParameterError(f"manoeuvre.{key}", f"unknown key (known: {', '.join(sorted(known))})")
    if "profile" in table:
        kw["profile"] = str(table["profile"])
    if "angle_deg" in table:
        kw["angle"] = math.radians(check_number("angle_deg", table["angle_deg"]))
    elif "angle" in table:
        kw["angle"] = table["angle"]
    if "start_angle_deg" in table:
        kw["start_angle"] = math.radians(check_number("start_angle_deg", table["start_angle_deg"]))
    elif "start_angle" in table:
        kw["start_angle"] = table["start_angle"]
    for key in ("move_time", "start"):
        if key in table:
            kw[key] = table[key]
    kw.update({k: v for k, v in overrides.items() if v is not None})
    return Manoeuvre(**kw)
