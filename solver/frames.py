"""The link's rotating frame (Fig. 3), its one owner: the matrix that turns it with the hub.

The frame turns with the hub by the angle ``theta`` about the hub's axis: its ``x`` along the
undeformed link, its ``y`` across it (the deflection ``v``). A point at ``(x, y)`` in the rotating
frame is at ``R(theta) (x, y)`` in the fixed frame, with

    R(theta) = [[cos theta, -sin theta],
                [sin theta,  cos theta]].

The simulator's link frames (``X = s cos - v sin``, ``Y = s sin + v cos``) and the 3D explorer's
swept outline both use it.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["rotation", "to_fixed"]


def rotation(theta: float) -> np.ndarray:
    """``R(theta)`` (2, 2): rotating-frame coordinates to fixed-frame ones (``theta`` [rad], the hub angle)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def to_fixed(x, y, theta):
    """``(X, Y)`` [m] in the fixed frame of the rotating-frame point ``(x, y)`` [m] at hub angle ``theta``
    [rad] (arrays broadcast: e.g. stations ``(npts,)`` against angles ``(frames, 1)``)."""
    c, s = np.cos(theta), np.sin(theta)
    return x * c - y * s, x * s + y * c
