"""An independent finite-element model of the link (Hermite cubic beam elements).

Kept apart from the exact solver on purpose: it shares only :class:`Rig` and
the cable linearisation, so the tests can check one against the other, and
the synthetic data of the calibration tests come from a different code path.

Per element of length h (DOFs v1, v1', v2, v2'):

* bending stiffness ``EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], ...]``;
* consistent mass ``rho h/420 [[156, 22h, 54, -13h], ...]``;
* geometric stiffness of the compression P, ``-P/(30 h) [[36, 3h, -36, 3h], ...]``.

The hub spring ``k_hub`` acts on the root rotation (clamped when infinite),
the tip carries the cable spring and the payload's mass matrix about the tip,
``[[mp, mp e], [mp e, mp e^2 + Jp]]``. The generalised eigenproblem is solved
as ``M x = (1/w^2) K x`` (``eigh(M, K)``) so that the low modes keep their
accuracy on fine meshes and with a stiff hub spring.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from .parameters import Rig, rig_tip_spring_and_axial_load

__all__ = ["BeamModel", "assemble", "fe_frequencies"]


def _element_matrices(EI, rho, P, h):
    k = EI / h**3 * np.array([
        [12, 6 * h, -12, 6 * h],
        [6 * h, 4 * h * h, -6 * h, 2 * h * h],
        [-12, -6 * h, 12, -6 * h],
        [6 * h, 2 * h * h, -6 * h, 4 * h * h],
    ])
    m = rho * h / 420.0 * np.array([
        [156, 22 * h, 54, -13 * h],
        [22 * h, 4 * h * h, 13 * h, -3 * h * h],
        [54, 13 * h, 156, -22 * h],
        [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
    ])
    kg = P / (30.0 * h) * np.array([
        [36, 3 * h, -36, 3 * h],
        [3 * h, 4 * h * h, -3 * h, -h * h],
        [-36, -3 * h, 36, -3 * h],
        [3 * h, -h * h, -3 * h, 4 * h * h],
    ])
    return k - kg, m


@dataclass(frozen=True)
class BeamModel:
    """Assembled matrices; ``dofs`` are the global DOF numbers kept (v0 removed).

    Global DOF ``2 j`` is the deflection and ``2 j + 1`` the slope at node j
    (node 0 at the hub, node n at the tip). ``K_linear`` excludes the cable
    spring and compression, for time integration with nonlinear cables.
    """

    K: np.ndarray
    M: np.ndarray
    K_bending: np.ndarray
    K_geometric_unit: np.ndarray
    dofs: np.ndarray
    n_elements: int
    nodes: np.ndarray

    @property
    def tip_index(self) -> int:
        """Position of the tip deflection in the reduced vectors."""
        return int(np.flatnonzero(self.dofs == 2 * self.n_elements)[0])


def assemble(rig: Rig, n_elements: int = 60, *, cables: bool | None = None,
             tip_spring: float | None = None, axial_load: float | None = None) -> BeamModel:
    """FE matrices of the rig, reduced to the free DOFs (v(0) = 0 always).

    ``tip_spring`` and ``axial_load`` override the cables' linearisation.
    """
    if cables is not None:
        rig = rig.replace(cables=cables)
    K_tip, P = rig_tip_spring_and_axial_load(rig)
    K_tip = K_tip if tip_spring is None else tip_spring
    P = P if axial_load is None else axial_load
    n = int(n_elements)
    h = rig.L / n
    size = 2 * (n + 1)
    Kb = np.zeros((size, size))
    Kg1 = np.zeros((size, size))
    M = np.zeros((size, size))
    kb, m = _element_matrices(rig.EI, rig.rho, 0.0, h)
    kg1 = kb - _element_matrices(rig.EI, rig.rho, 1.0, h)[0]   # geometric stiffness per newton
    for j in range(n):
        sl = slice(2 * j, 2 * j + 4)
        Kb[sl, sl] += kb
        Kg1[sl, sl] += kg1
        M[sl, sl] += m
    t = 2 * n
    M[t, t] += rig.mp
    M[t, t + 1] += rig.mp * rig.e
    M[t + 1, t] += rig.mp * rig.e
    M[t + 1, t + 1] += rig.mp * rig.e**2 + rig.Jp
    if np.isfinite(rig.k_hub):
        Kb[1, 1] += rig.k_hub
        keep = np.arange(1, size)
    else:
        keep = np.arange(2, size)
    K = Kb - P * Kg1
    K[t, t] += K_tip
    ix = np.ix_(keep, keep)
    return BeamModel(K=K[ix], M=M[ix], K_bending=Kb[ix], K_geometric_unit=Kg1[ix], dofs=keep,
                     n_elements=n, nodes=np.linspace(0.0, rig.L, n + 1))


def fe_frequencies(rig: Rig, modes: int = 5, n_elements: int = 60, **kwargs) -> np.ndarray:
    """The first ``modes`` natural frequencies [Hz] of the FE model."""
    model = assemble(rig, n_elements, **kwargs)
    # largest eigenvalues of M x = mu K x are 1/w^2 of the lowest modes
    mu = eigh(model.M, model.K, eigvals_only=True, subset_by_index=[model.K.shape[0] - modes, model.K.shape[0] - 1])
    omega = 1.0 / np.sqrt(mu[::-1])
    return omega / (2 * np.pi)
