"""The two cables as they are: lengths, tensions, their pull on the tip and along the link.

The one owner of the cable law in the simulator (and in the 3D scene, ``server/scene/objects.py``).

Geometry (docs/conventions.md, ``cable_pretension``): in the rotating frame the cables run from the
anchors ``(0, +D)`` (cable 1) and ``(0, -D)`` (cable 2) to the tip ``(x, y)``, ``y = v(L)``, ``x = L``
(or the foreshortened ``x = L - 1/2 int v'^2`` with ``foreshortening``)::

    l_i = sqrt(x^2 + (y -+ D)^2),   l0 = sqrt(L^2 + D^2)           [m]
    g_i = T0 + k (l_i - l0),        T_i = max(0, g_i)                [N]

``g_i`` is the tension before clipping, the switching function of the events: cable i is **taut**
where ``g_i > 0`` (a cable cannot push). Paper Eq. 5 is this law with T0 = 0 and one cable; Eq. 6
its linearisation.

Forces on the link (generalised through the tip's mode values ``a = Psi(L)`` and
``G_ij = int Psi_i' Psi_j' ds``):

* the transverse pull at the tip, ``-(T1 (y - D)/l1 + T2 (y + D)/l2)`` [N] (:func:`transverse_pull`
  is the bracket): the gradient of the cables' energy along y;
* the compression of the link, ``P = sum_i T_i x/l_i`` [N] (:func:`compression`; conventions:
  ``P(t) = sum_i T_i L/l_i``), the taut cables' pull along it, generalised force ``P G q``.

Linearised cable spring (the Hessian of the cables' energy at q = 0 with ``count`` cables taut,
each adds the same): with ``grad l = -+ D/l0 a`` and ``hess l = L^2/l0^3 a a^T - L/l0 G``,
``H_i = k grad l grad l^T + T0 hess l``, so ``K_r = kappa a a^T - mu G`` with::

    kappa = count (k D^2/l0^2 + T0 L^2/l0^3)   [N/m],   mu = count T0 L/l0   [N]

(count = 2: the conventions' ``K_tip = 2 (k D^2/l^2 + T0 L^2/l^3)``, ``P = 2 T0 L/l``).

The scalar functions take floats (the integrators' per-step arithmetic) and, except
:func:`cables_at`, arrays as well; :func:`cable_arrays` is the array twin of :func:`cables_at`.
"""
from __future__ import annotations

import math

import numpy as np

from ..parameters import cable_taut, taut_cables_spring


def rest_length(L: float, D: float) -> float:
    """Length l0 = sqrt(L^2 + D^2) [m] of each cable with the link straight."""
    return math.hypot(L, D)


def cables_at(x: float, y: float, D: float, T0: float, k: float, l0: float):
    """Both cables for the tip at (x, y) [m], floats: ``(d1, d2, l1, l2, g1, g2, T1, T2)``.

    ``d_i = y -+ D`` [m], the lengths ``l_i`` [m], the tensions before clipping ``g_i`` and the
    tensions ``T_i = max(0, g_i)`` [N] (see the module docstring).
    """
    d1, d2 = y - D, y + D
    xx = x * x
    l1, l2 = math.sqrt(xx + d1 * d1), math.sqrt(xx + d2 * d2)
    g1, g2 = T0 + k * (l1 - l0), T0 + k * (l2 - l0)
    return d1, d2, l1, l2, g1, g2, (g1 if cable_taut(g1) else 0.0), (g2 if cable_taut(g2) else 0.0)


def cable_arrays(x, y, D: float, T0: float, k: float, l0: float):
    """:func:`cables_at` for arrays of tips (x, y) [m]: ``(d1, d2, l1, l2, g1, g2, T1, T2)``, element-wise."""
    d1, d2 = y - D, y + D
    xx = x * x
    l1 = np.sqrt(xx + d1 * d1)
    l2 = np.sqrt(xx + d2 * d2)
    g1 = T0 + k * (l1 - l0)
    g2 = T0 + k * (l2 - l0)
    return d1, d2, l1, l2, g1, g2, np.where(cable_taut(g1), g1, 0.0), np.where(cable_taut(g2), g2, 0.0)


def transverse_pull(T1, T2, d1, d2, l1, l2):
    """``T1 (y - D)/l1 + T2 (y + D)/l2`` [N]: the cables' pull on the tip along -y (floats or arrays)."""
    return T1 * d1 / l1 + T2 * d2 / l2


def compression(T1, T2, l1, l2, x):
    """The link's compression ``P = T1 x/l1 + T2 x/l2`` [N] by the taut cables (floats or arrays)."""
    return T1 * x / l1 + T2 * x / l2


def linearised_spring(cables: bool, k: float, D: float, L: float, T0: float, l0: float, count: int,
                      axial_softening: bool = True) -> tuple[float, float]:
    """``(kappa [N/m], mu [N])`` of the linearised cable spring ``K_r = kappa a a^T - mu G`` (module docstring)
    with ``count`` cables taut; mu is 0 without the compression (``axial_softening`` off). The law is
    :func:`solver.parameters.taut_cables_spring` (the frequency solver's); ``l0`` is :func:`rest_length`, which
    that law forms itself."""
    if not cables:
        return 0.0, 0.0
    kappa, mu = taut_cables_spring(count, k, D, L, T0)
    return kappa, (mu if axial_softening else 0.0)


def cable_energy(T1, T2, l1, l2, k: float, T0: float, l0: float):
    """Energy [J] stored by the cables beyond the rest state: ``sum_i (T_i^2 - T0^2)/(2k)``
    (``int T dl`` of the law; with k = 0 the constant tension: ``T0 (l1 + l2 - 2 l0)``)."""
    if k > 0:
        return (T1**2 + T2**2) / (2 * k) - (2 * T0**2 / (2 * k))
    return T0 * (l1 + l2 - 2 * l0)
