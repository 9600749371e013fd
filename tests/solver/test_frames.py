"""solver/frames.py: the rotating frame's matrix, against what a rotation must do."""
from __future__ import annotations

import math

import numpy as np

from cablelink.solver.frames import rotation, to_fixed


def test_rotation_is_proper_and_turns_x_onto_y_at_a_quarter_turn():
    for th in (0.0, 0.3, -2.0, math.pi):
        R = rotation(th)
        assert np.allclose(R.T @ R, np.eye(2), atol=1e-15) and math.isclose(np.linalg.det(R), 1.0, rel_tol=1e-15)
    assert np.allclose(rotation(math.pi / 2) @ [1.0, 0.0], [0.0, 1.0], atol=1e-16)      # the link along +y
    assert np.allclose(rotation(math.pi / 2) @ [0.0, 1.0], [-1.0, 0.0], atol=1e-16)     # +v points to -x
    assert np.allclose(rotation(0.4) @ rotation(0.7), rotation(1.1), atol=1e-15)


def test_to_fixed_is_the_matrix_applied_to_each_point():
    s, v = np.linspace(0.0, 0.6, 5), np.array([0.0, 1e-3, -2e-3, 4e-3, 5e-3])
    theta = np.array([0.0, 0.5, 1.5])[:, None]
    X, Y = to_fixed(s[None, :], v[None, :] * np.ones((3, 1)), theta)
    for i, th in enumerate(theta[:, 0]):
        assert np.allclose(np.column_stack([X[i], Y[i]]), (rotation(th) @ np.vstack([s, v])).T, atol=1e-15)
    assert np.allclose(np.hypot(X, Y), np.hypot(s, v)[None, :], atol=1e-15)              # lengths kept
