"""The shaped manoeuvre (S1): a hub profile convolved with a shaper's impulses, a manoeuvre the simulator
accepts."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..manoeuvre import Manoeuvre
from .impulses import Shaper


# ---------------------------------------------------------------------------------------- (S1)
@dataclass(frozen=True)
class ShapedManoeuvre:
    """The profile ``base`` convolved with ``shaper`` (S1): a manoeuvre the simulator accepts.

    It has the interface of :class:`solver.manoeuvre.Manoeuvre` (``start``, ``end``, ``moving``,
    ``theta``, ``rate``, ``acceleration_derivatives``, ``to_dict``) and ``breakpoints``, the times
    where one shifted copy starts or ends: the simulator's steps do not straddle them, so the
    forcing of each step is one polynomial (exactly integrated for the quintic)."""

    base: Manoeuvre
    shaper: Shaper
    _shifts: np.ndarray = field(init=False, repr=False, compare=False)
    _copies: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_shifts", np.asarray(self.shaper.times_s, float))
        object.__setattr__(self, "_copies", tuple(zip(self.shaper.amplitudes, self.shaper.times_s)))

    # the attributes the simulator reads
    @property
    def profile(self) -> str:
        return self.base.profile

    @property
    def angle(self) -> float:
        return self.base.angle

    @property
    def start_angle(self) -> float:
        return self.base.start_angle

    @property
    def start(self) -> float:
        return self.base.start

    @property
    def end(self) -> float:
        return self.base.end + (self.shaper.duration_s if self.base.moving else 0.0)

    @property
    def move_time(self) -> float:
        """Duration of the shaped motion [s]: the profile's plus the time penalty."""
        return self.end - self.start

    @property
    def moving(self) -> bool:
        return self.base.moving

    @property
    def breakpoints(self) -> tuple:
        if not self.base.moving:
            return ()
        b = np.concatenate([self.base.start + self._shifts, self.base.end + self._shifts])
        b = np.unique(b)
        return tuple(float(v) for v in b[np.concatenate([[True], np.diff(b) > 1e-9])])

    def __call__(self, t):
        t = np.asarray(t, float)
        A = self.shaper.amplitudes
        th = np.zeros_like(t) + self.base.start_angle
        dth = np.zeros_like(t)
        ddth = np.zeros_like(t)
        for a, tj in zip(A, self._shifts):
            x, v, acc = self.base(t - tj)
            th += a * (x - self.base.start_angle)
            dth += a * v
            ddth += a * acc
        return th, dth, ddth

    def theta(self, t):
        t = np.asarray(t, float)
        th = np.zeros_like(t) + self.base.start_angle
        for a, tj in zip(self.shaper.amplitudes, self._shifts):
            th += a * (self.base.theta(t - tj) - self.base.start_angle)
        return th

    def rate(self, t: float) -> float:
        """theta' at one time (a float): the sum over the copies moving at ``t`` (each is 0 at its ends)."""
        s, e = self.base.start, self.base.end
        rate = self.base.rate
        out = 0.0
        for a, tj in self._copies:
            u = t - tj
            if s < u < e:
                out += a * rate(u)
        return out

    def acceleration_derivatives(self, t: float):
        """theta'' and its 1st to 3rd derivatives at ``t``, right-hand values: a copy whose start is
        within 1e-9 s of ``t`` counts as started, one whose end is as ended (the simulator reaches a
        breakpoint up to rounding)."""
        s, e = self.base.start, self.base.end
        derivs = self.base.acceleration_derivatives
        d0 = d1 = d2 = d3 = 0.0
        for a, tj in self._copies:
            u = t - tj
            if u < s - 1e-9 or u >= e - 1e-9:
                continue
            c0, c1, c2, c3 = derivs(u if u > s else s)
            d0 += a * c0
            d1 += a * c1
            d2 += a * c2
            d3 += a * c3
        return d0, d1, d2, d3

    def to_dict(self) -> dict:
        return {**self.base.to_dict(), "shaper": self.shaper.to_dict()}


def base_profile(manoeuvre) -> Manoeuvre:
    """The unshaped profile of a manoeuvre: a shaped one's base, else the manoeuvre itself (None: the paper's)."""
    return manoeuvre.base if isinstance(manoeuvre, ShapedManoeuvre) else (manoeuvre or Manoeuvre())
