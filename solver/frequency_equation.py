r"""The exact frequency equation of the link (Eqs. 26-35) and its effects.

Derivation (paper's notation, motor locked, ``v(s, t) = Psi(s) sin(w t)``)
--------------------------------------------------------------------------
With the cables' compression ``P`` (``cable_pretension``; 0 in the paper),
Eq. 22 becomes the beam-column equation ``EI Psi'''' + P Psi'' - rho w^2 Psi = 0``.
In ``xi = s/L`` with ``lam = beta L``, ``beta^4 = rho w^2/EI`` (Eq. 29) and
``p = P L^2/EI``::

    psi'''' + p psi'' - lam^4 psi = 0,
    psi = A sin(a xi) + B cos(a xi) + C exp(-g xi) + D' 2 exp(-g) sinh(g xi)/g,
    a^2 = (sqrt(p^2 + 4 lam^4) + p)/2,   g^2 = (sqrt(p^2 + 4 lam^4) - p)/2.

For p = 0, a = g = lam and this is Eq. 30 rewritten in a basis that neither
overflows nor cancels (the paper's sinh/cosh reach 1e27 by mode 20 and their
difference is what matters); the last function tends to 2 xi as g -> 0, so
the basis stays independent down to the static case under compression.

Boundary conditions (the paper's Eqs. 23-25 at zero effects):

* root, Eq. 25 / ``hub_compliance``: ``psi(0) = 0``, ``psi''(0) = kh psi'(0)``
  with ``kh = k_hub L/EI`` (``kh = inf``: ``psi'(0) = 0``);
* tip moment, Eq. 23 / ``payload_offset`` (``eps = e/L``):
  ``T2 = psi'' - lam^4 (Mp eps psi + (Mp eps^2 + Gamma) psi') = 0``;
* tip shear, Eq. 24 / ``cable_pretension``:
  ``T1 = psi''' + p psi' + lam^4 Mp (psi + eps psi') - Kt psi = 0``
  with ``Mp = mp/(rho L)``, ``Gamma = Jp/(rho L^3)``, ``Kt = K_tip L^3/EI``.

Two combinations ``phi1, phi2`` of the basis satisfy the root conditions
exactly (the paper's Eqs. 33-34 do the same for the clamped root); the tip
conditions on them give the 2x2 determinant of Eq. 35, whose simple zeros
are the natural frequencies. Every root is bracketed and *counted* with the
Wittrick-Williams algorithm (:func:`eigen_count`), so none is missed or
doubled, then refined to machine precision by Chandrupatla's method,
vectorised over configurations and modes.

A link with located effects (a point mass, a hinge, segments of their own
EI and rho; issue 11) is solved by :mod:`solver.segmented`, which reuses this
module's basis, root pair, :func:`tip_conditions`, sub-element stiffness and
bracketing; rigs without them never leave this module.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .limits import LIMITS
from .parameters import (ParameterError, Rig, inertia_group, mass_group, rig_tip_spring_and_axial_load, stiffness_group,
                         tip_spring_and_axial_load)

__all__ = [
    "Groups", "BucklingError", "groups_of", "wavenumbers", "determinant", "eigen_count",
    "eigenvalues", "eigenvalues_scalar", "scalar_groups", "SolverError", "EIGEN_MODES_MAX",
]

EIGEN_MODES_MAX = LIMITS.frequency_modes     # (solver.limits: also `cablelink freq --modes`)
_EPS = float(np.finfo(float).eps)     # a Python float: numpy scalars would slow the scalar paths down


class BucklingError(ParameterError):
    """The cables' compression is at or past the link's buckling load."""


class SolverError(ParameterError):
    """Valid parameters whose frequencies cannot be computed to full precision (never a wrong number)."""


@dataclass(frozen=True)
class Groups:
    """Non-dimensional boundary data of one or many configurations (arrays).

    ``p`` compression ``P L^2/EI``; ``Kt`` tip spring ``K_tip L^3/EI``;
    ``kh`` hub stiffness ``k_hub L/EI`` (inf = clamped); ``Mp``, ``Gamma`` as
    Eq. 39; ``eps = e/L``; ``omega_scale = sqrt(EI/(rho L^4))`` so that
    ``omega = lam^2 omega_scale``.
    """

    p: np.ndarray
    Kt: np.ndarray
    kh: np.ndarray
    Mp: np.ndarray
    Gamma: np.ndarray
    eps: np.ndarray
    omega_scale: np.ndarray

    @property
    def size(self) -> int:
        return int(np.size(self.p))

    def take(self, index) -> "Groups":
        return Groups(*(np.asarray(getattr(self, f))[index] for f in self.__dataclass_fields__))

    @classmethod
    def from_arrays(cls, *, EI, rho, L, mp, Jp, D, k, cables, k_hub, T0, e) -> "Groups":
        """Groups from (broadcastable) arrays of physical parameters."""
        EI, rho, L, mp, Jp, k_hub, e = np.broadcast_arrays(*(np.asarray(x, float) for x in (EI, rho, L, mp, Jp, k_hub, e)))
        K_tip, P = tip_spring_and_axial_load(cables, k, D, L, T0)
        shape = np.broadcast_shapes(EI.shape, np.shape(K_tip))
        b = lambda x: np.broadcast_to(np.asarray(x, float), shape).ravel().copy()
        return cls(
            p=b(P * L**2 / EI), Kt=b(stiffness_group(K_tip, L, EI)), kh=b(k_hub * L / EI),
            Mp=b(mass_group(mp, rho, L)), Gamma=b(inertia_group(Jp, rho, L)), eps=b(e / L),
            omega_scale=b(np.sqrt(EI / (rho * L**4))),
        )


def groups_of(rig: Rig, *, cables: bool | None = None) -> Groups:
    """The :class:`Groups` of one rig (``cables`` overrides ``rig.cables``)."""
    if cables is not None and cables != rig.cables:
        rig = rig.replace(cables=cables)
    return Groups(*(np.array([x], dtype=float) for x in scalar_groups(rig)))


def scalar_groups(rig: Rig) -> tuple[float, float, float, float, float, float, float]:
    """The groups of one rig as floats, in the order of :class:`Groups`' fields:
    ``(p, Kt, kh, Mp, Gamma, eps, omega_scale)``."""
    K_tip, P = rig_tip_spring_and_axial_load(rig)
    return (P * rig.L**2 / rig.EI, stiffness_group(K_tip, rig.L, rig.EI), rig.k_hub * rig.L / rig.EI,
            mass_group(rig.mp, rig.rho, rig.L), inertia_group(rig.Jp, rig.rho, rig.L), rig.e / rig.L,
            math.sqrt(rig.EI / (rig.rho * rig.L**4)))


# --------------------------------------------------------------------------
# basis functions


def wavenumbers(lam, p):
    """``a, g`` of the beam-column (see module docstring); ``lam, p >= 0``."""
    lam4 = np.asarray(lam, float) ** 4
    root = np.sqrt(p * p + 4.0 * lam4)
    a = np.sqrt(0.5 * (root + p))
    # g^2 = 2 lam^4/(root + p) avoids cancelling root - p for p >> lam^2
    denom = root + p
    g = np.sqrt(np.where(denom > 0, 2.0 * lam4 / np.where(denom > 0, denom, 1.0), 0.0))
    return a, g


def _basis_table(x, a, g, h, xp):
    """Values and derivatives 0..3 of the four basis functions, as ``[derivative][function]``.

    Functions ``sin(a x), cos(a x), exp(-g x), exp(-g (h-x)) (1 - exp(-2 g x))/g`` on [0, h];
    ``xp`` is ``math`` (floats) or ``numpy`` (arrays): one formula for both paths.
    """
    s, c = xp.sin(a * x), xp.cos(a * x)
    e_root = xp.exp(-g * x)
    e_tip = xp.exp(-g * (h - x))
    m = -xp.expm1(-2.0 * g * x)          # 1 - exp(-2 g x), accurate for small g x
    pl = 2.0 - m                          # 1 + exp(-2 g x)
    if xp is math:
        shape_fn = m / g if g > 0 else 2.0 * x
    else:
        shape_fn = np.where(g > 0, m / np.where(g > 0, g, 1.0), 2.0 * x)   # -> 2x as g -> 0
    a2, g2 = a * a, g * g
    return [
        [s, c, e_root, e_tip * shape_fn],
        [a * c, -a * s, -g * e_root, e_tip * pl],
        [-a2 * s, -a2 * c, g2 * e_root, e_tip * g * m],
        [-a2 * a * c, a2 * a * s, -g2 * g * e_root, e_tip * g2 * pl],
    ]


def _basis(x, a, g, h=1.0):
    """:func:`_basis_table` as an array ``(4 derivatives, 4 functions) + shape``."""
    x, a, g = np.broadcast_arrays(np.asarray(x, float), np.asarray(a, float), np.asarray(g, float))
    return np.array(_basis_table(x, a, g, h, np))


def _root_coefficients(a, g, kh):
    """Coefficients (2 solutions x 4 basis functions) satisfying the root conditions.

    ``phi1 = 2 e^-g u1 - a u4`` and ``phi2 = q u1 + c2 a (u2 - u3)`` with
    ``q = -(c1 (a^2 + g^2) + c2 g)``, where the root condition is written
    ``c1 psi''(0) - c2 psi'(0) = 0``, ``c1 = 1/(1 + kh)``, ``c2 = kh/(1 + kh)``.
    """
    c1, c2 = _hub_weights(kh)
    zero = np.zeros_like(a)
    phi1 = np.stack([2.0 * np.exp(-g), zero, zero, -a])
    phi2 = np.stack([-(c1 * (a * a + g * g) + c2 * g), c2 * a, -c2 * a, zero])
    return phi1, phi2


def _hub_weights(kh):
    """``c1, c2`` of the root condition (floats or arrays)."""
    if isinstance(kh, float) or np.ndim(kh) == 0:
        kh = float(kh)
        return (0.0, 1.0) if math.isinf(kh) else (1.0 / (1.0 + kh), kh / (1.0 + kh))
    clamped = np.isinf(kh)
    safe = np.where(clamped, 0.0, kh)
    return np.where(clamped, 0.0, 1.0 / (1.0 + safe)), np.where(clamped, 1.0, safe / (1.0 + safe))


def _tip_determinant(lam, a, g, p, Kt, c1, c2, Mp, Gamma, eps, S, xp):
    """The 2x2 determinant of the tip conditions on ``phi1, phi2`` at xi = 1.

    Written once for floats (``xp = math``) and arrays (``xp = numpy``): the
    sweep and the single-configuration path share this formula. ``S`` is
    ``(1 - exp(-2 g))/g`` (-> 2 as g -> 0).
    """
    s, c = xp.sin(a), xp.cos(a)
    E = xp.exp(-g)
    m = -xp.expm1(-2.0 * g)
    pl = 2.0 - m
    a2, g2 = a * a, g * g
    q = -(c1 * (a2 + g2) + c2 * g)
    ca = c2 * a
    E2 = 2.0 * E
    # phi1 = 2E u1 - a u4 ; phi2 = q u1 + c2 a (u2 - u3): values and derivatives at xi = 1
    f0 = E2 * s - a * S
    f1 = E2 * a * c - a * pl
    f2 = -E2 * a2 * s - a * g * m
    f3 = -E2 * a2 * a * c - a * g2 * pl
    h0 = q * s + ca * (c - E)
    h1 = q * a * c + ca * (-a * s + g * E)
    h2 = -q * a2 * s + ca * (-a2 * c - g2 * E)
    h3 = -q * a2 * a * c + ca * (a2 * a * s + g2 * g * E)
    lam4 = lam * lam * lam * lam
    T1f, T2f = tip_conditions(f0, f1, f2, f3, lam4, p, Kt, Mp, Gamma, eps)
    T1h, T2h = tip_conditions(h0, h1, h2, h3, lam4, p, Kt, Mp, Gamma, eps)
    return T1f * T2h - T1h * T2f


def tip_conditions(d0, d1, d2, d3, lam4, p, Kt, Mp, Gamma, eps):
    """Tip shear ``T1`` (Eq. 24) and moment ``T2`` (Eq. 23) of a solution with
    derivatives ``d0..d3`` at xi = 1, with the effects (module docstring)."""
    T1 = d3 + p * d1 + lam4 * Mp * (d0 + eps * d1) - Kt * d0
    T2 = d2 - lam4 * (Mp * eps * d0 + (Mp * eps * eps + Gamma) * d1)
    return T1, T2


def determinant(lam, G: Groups):
    """The frequency determinant (generalised Eq. 35) at ``lam`` (broadcast with G)."""
    lam = np.asarray(lam, float)
    if not G.p.any() and lam.all():             # the paper's model: a = g = lam > 0 (sweep fast path)
        a = g = lam
        S = -np.expm1(-2.0 * lam) / lam
    else:
        a, g = wavenumbers(lam, G.p)
        safe = np.where(g > 0, g, 1.0)
        S = np.where(g > 0, -np.expm1(-2.0 * g) / safe, 2.0)
    c1, c2 = (0.0, 1.0) if np.isinf(G.kh).all() else _hub_weights(G.kh)
    return _tip_determinant(lam, a, g, G.p, G.Kt, c1, c2, G.Mp, G.Gamma, G.eps, S, np)


def determinant_scalar(lam, p, Kt, c1, c2, Mp, Gamma, eps):
    """:func:`determinant` of one configuration at one ``lam > 0`` in plain floats (fast)."""
    lam4 = lam**4
    root = math.sqrt(p * p + 4.0 * lam4)
    a = math.sqrt(0.5 * (root + p))
    g = math.sqrt(2.0 * lam4 / (root + p))
    S = -math.expm1(-2.0 * g) / g if g > 0 else 2.0
    return _tip_determinant(lam, a, g, p, Kt, c1, c2, Mp, Gamma, eps, S, math)


# --------------------------------------------------------------------------
# Wittrick-Williams count

# A sub-element of length h has no clamped-clamped eigenvalue below lam when
# lam h < 4.7300 (1/2)^(1/4) and p h^2 <= 2 pi^2: its Rayleigh quotient is at
# least (1 - p h^2/(4 pi^2)) (4.7300/h)^4 >= (4.7300/h)^4 / 2. Then J_m = 0 and
# the count is the number of negative eigenvalues of the assembled matrix.
_LAM_H_MAX = 4.730040745 * 0.5**0.25 * 0.99
#: p_cr of the clamped-pinned link, 20.1907: no tip spring or hub spring can raise the static
#: buckling load above it (the tip rotation is never restrained), so any larger p is buckled without
#: a count (whose cost grows as sqrt(p): a fuzzer's p = 1e12 took minutes)
P_CLAMPED_PINNED = 20.190728556
_P_H2_MAX = 2.0 * math.pi**2 * 0.99


def _element_rows(b0, bh, p):
    """Displacement rows ``B`` (psi(0), psi'(0), psi(h), psi'(h)) and end-force rows ``F``
    (shear and moment in the sign of the energy's variation) of the basis."""
    B = [b0[0], b0[1], bh[0], bh[1]]
    F = [[d3 + p * d1 for d1, d3 in zip(b0[1], b0[3])], [-d for d in b0[2]],
         [-(d3 + p * d1) for d1, d3 in zip(bh[1], bh[3])], list(bh[2])]
    return B, F


def _element_stiffness(lam, p, h):
    """Dynamic stiffness (4x4, DOFs psi(0), psi'(0), psi(h), psi'(h)) of a sub-element: F B^-1."""
    a, g = wavenumbers(lam, p)
    B, F = _element_rows(_basis(0.0, a, g, h), _basis(h, a, g, h), p)
    B = np.moveaxis(np.array(B), (0, 1), (-2, -1))
    F = np.moveaxis(np.array(F), (0, 1), (-2, -1))
    K = np.linalg.solve(np.swapaxes(B, -1, -2), np.swapaxes(F, -1, -2))  # (F B^-1)^T
    return 0.5 * (K + np.swapaxes(K, -1, -2))


def _element_stiffness_scalar(lam, p, h):
    """:func:`_element_stiffness` of one point in plain floats (nested lists)."""
    lam4 = lam**4
    root = math.sqrt(p * p + 4.0 * lam4)
    a = math.sqrt(0.5 * (root + p))
    g = math.sqrt(2.0 * lam4 / (root + p)) if root + p > 0 else 0.0
    B, F = _element_rows(_basis_table(0.0, a, g, h, math), _basis_table(h, a, g, h, math), p)
    # solve B^T X = F^T by Gaussian elimination with partial pivoting; X = K (symmetric).
    # Written out (no lambdas, generators or sum()): the same operations in the same order.
    B0, B1, B2, B3 = B
    F0, F1, F2, F3 = F
    M = [[B0[i], B1[i], B2[i], B3[i], F0[i], F1[i], F2[i], F3[i]] for i in range(4)]
    for col in range(4):
        piv, best = col, abs(M[col][col])
        for r in range(col + 1, 4):
            v = abs(M[r][col])
            if v > best:
                piv, best = r, v
        M[col], M[piv] = M[piv], M[col]
        prow = M[col]
        pivot = prow[col]
        for r in range(col + 1, 4):
            row = M[r]
            f = row[col] / pivot
            if f:     # (columns left of col are never read again)
                M[r] = [x - f * y for x, y in zip(row, prow)]
    (m00, m01, m02, m03, r04, r05, r06, r07), (_, d1, m12, m13, r14, r15, r16, r17), \
        (_, _, d2, m23, r24, r25, r26, r27), (_, _, _, d3, r34, r35, r36, r37) = M
    x3 = [r34 / d3, r35 / d3, r36 / d3, r37 / d3]
    x2 = [(r - m23 * y3) / d2 for r, y3 in zip((r24, r25, r26, r27), x3)]
    x1 = [(r - (m12 * y2 + m13 * y3)) / d1 for r, y2, y3 in zip((r14, r15, r16, r17), x2, x3)]
    x0 = [(r - (m01 * y1 + m02 * y2 + m03 * y3)) / m00 for r, y1, y2, y3 in zip((r04, r05, r06, r07), x1, x2, x3)]
    k01, k02, k03 = 0.5 * (x0[1] + x1[0]), 0.5 * (x0[2] + x2[0]), 0.5 * (x0[3] + x3[0])
    k12, k13, k23 = 0.5 * (x1[2] + x2[1]), 0.5 * (x1[3] + x3[1]), 0.5 * (x2[3] + x3[2])
    return [[x0[0], k01, k02, k03], [k01, x1[1], k12, k13], [k02, k12, x2[2], k23], [k03, k13, k23, x3[3]]]


def _negatives_2x2(s11, s12, s22):
    """Negative eigenvalues of a symmetric 2x2 (floats or arrays)."""
    det = s11 * s22 - s12 * s12
    if isinstance(det, float) or np.ndim(det) == 0:
        return 1 if det < 0 else (2 if s11 < 0 else 0) if det > 0 else int(s11 < 0) + int(s22 < 0)
    return np.where(det < 0, 1, np.where(det > 0, np.where(s11 < 0, 2, 0), (s11 < 0).astype(int) + (s22 < 0)))


def _nonzero(x):
    """Guard a pivot that is exactly zero (a measure-zero coincidence)."""
    if isinstance(x, float) or np.ndim(x) == 0:
        return x if x != 0 else _EPS
    return np.where(x == 0, _EPS, x)


def eigen_count(lam, G: Groups) -> np.ndarray:
    """Number of natural frequencies strictly below ``lam`` (Wittrick-Williams).

    ``lam`` broadcasts with the arrays of ``G``. The link is cut into equal
    sub-elements short enough that none has a clamped-clamped eigenvalue
    below ``lam`` (so every J_m = 0); the count is then the number of negative
    pivots of the assembled dynamic stiffness, eliminated node by node from the
    root to the tip (block LDL^T, Sylvester's law of inertia), with the hub
    spring at the root and the payload and cable terms at the tip.
    """
    if np.ndim(lam) == 0 and G.size == 1:   # one point: plain floats, several times cheaper
        return np.array([_count_point(float(lam), *(float(getattr(G, f)[0]) for f in _COUNT_FIELDS))])
    lam = np.asarray(lam, float)
    shape = np.broadcast_shapes(lam.shape, G.p.shape)
    lam = np.broadcast_to(lam, shape).ravel()
    Gb = Groups(*(np.broadcast_to(getattr(G, f), shape).ravel() for f in G.__dataclass_fields__))
    n_sub = _sub_elements(float(np.max(lam)), float(np.max(Gb.p)))
    Ke = _element_stiffness(lam, Gb.p, 1.0 / n_sub)
    count = _eliminate(Ke, Gb.kh, _tip_block(lam, Gb.Kt, Gb.Mp, Gb.Gamma, Gb.eps), n_sub)
    return np.asarray(count).reshape(shape)


_COUNT_FIELDS = ("p", "Kt", "kh", "Mp", "Gamma", "eps")


def _sub_elements(lam_max: float, p_max: float) -> int:
    return int(max(1, math.ceil(lam_max / _LAM_H_MAX), math.ceil(math.sqrt(p_max / _P_H2_MAX))))


def _tip_block(lam, Kt, Mp, Gamma, eps):
    """The payload and cable terms on (psi(1), psi'(1)) of the dynamic stiffness."""
    lam4 = lam**4
    return Kt - lam4 * Mp, -lam4 * Mp * eps, -lam4 * (Mp * eps * eps + Gamma)


def _count_point(lam: float, p: float, Kt: float, kh: float, Mp: float, Gamma: float, eps: float) -> int:
    """:func:`eigen_count` of one configuration at one point, in plain floats."""
    n_sub = _sub_elements(lam, p)
    Ke = _element_stiffness_scalar(lam, p, 1.0 / n_sub)
    return _eliminate(Ke, kh, _tip_block(lam, Kt, Mp, Gamma, eps), n_sub)


def _eliminate(Ke, kh, tip, n_sub):
    """Negative pivots of the assembled matrix (floats or arrays, see eigen_count)."""
    if isinstance(Ke, list):
        (A11, A12, _, _), (_, A22, b21, b22), (_, _, C11, C12), (_, _, _, C22) = Ke
        b11, b12 = Ke[0][2], Ke[0][3]
        clamped = math.isinf(kh)
        s0 = A22 + (0.0 if clamped else kh)
        count = 0 if clamped else int(s0 < 0)
        s0_inv = 0.0 if clamped else 1.0 / _nonzero(s0)
    else:
        A11, A12, A22 = Ke[..., 0, 0], Ke[..., 0, 1], Ke[..., 1, 1]
        b11, b12, b21, b22 = Ke[..., 0, 2], Ke[..., 0, 3], Ke[..., 1, 2], Ke[..., 1, 3]
        C11, C12, C22 = Ke[..., 2, 2], Ke[..., 2, 3], Ke[..., 3, 3]
        clamped = np.isinf(kh)
        s0 = A22 + np.where(clamped, 0.0, kh)
        count = ((~clamped) & (s0 < 0)).astype(int)
        s0_inv = np.where(clamped, 0.0, 1.0 / _nonzero(s0))
    # node 0 keeps only psi'(0) (psi(0) = 0), coupled to node 1 by the row (b21, b22)
    S11 = C11 - s0_inv * b21 * b21
    S12 = C12 - s0_inv * b21 * b22
    S22 = C22 - s0_inv * b22 * b22
    for node in range(1, n_sub + 1):
        if node < n_sub:
            S11, S12, S22 = S11 + A11, S12 + A12, S22 + A22
        else:
            S11, S12, S22 = S11 + tip[0], S12 + tip[1], S22 + tip[2]
        count = count + _negatives_2x2(S11, S12, S22)
        if node == n_sub:
            break
        det = _nonzero(S11 * S22 - S12 * S12)
        i11, i12, i22 = S22 / det, -S12 / det, S11 / det
        x11 = i11 * b11 + i12 * b21      # X = S^-1 B; next S = C - B^T X
        x12 = i11 * b12 + i12 * b22
        x21 = i12 * b11 + i22 * b21
        x22 = i12 * b12 + i22 * b22
        S11 = C11 - (b11 * x11 + b21 * x21)
        S12 = C12 - (b11 * x12 + b21 * x22)
        S22 = C22 - (b12 * x12 + b22 * x22)
    return count


# --------------------------------------------------------------------------
# roots


def _chandrupatla(f, x1, x2, f1, f2, maxiter=100):
    """Vectorised Chandrupatla root refinement on brackets with ``f1 f2 < 0``.

    ``f(x, index)`` evaluates the function of the rows ``index``. Converges to
    a few ulps (inverse quadratic steps, bisection safeguard).
    """
    x1, x2, f1, f2 = (np.array(v, float) for v in (x1, x2, f1, f2))
    x3, f3 = x2.copy(), f2.copy()
    # first step by regula falsi (kept off the ends) instead of bisection: saves two iterations
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(f1 / (f1 - f2), 0.05, 0.95)
    t = np.where(np.isfinite(t), t, 0.5)
    active = np.ones(x1.shape, bool)
    for _ in range(maxiter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        xt = x1[idx] + t[idx] * (x2[idx] - x1[idx])
        ft = f(xt, idx)
        same = np.sign(ft) == np.sign(f1[idx])
        x3[idx] = np.where(same, x1[idx], x2[idx])
        f3[idx] = np.where(same, f1[idx], f2[idx])
        x2[idx] = np.where(same, x2[idx], x1[idx])
        f2[idx] = np.where(same, f2[idx], f1[idx])
        x1[idx], f1[idx] = xt, ft
        a1, a2, a3 = x1[idx], x2[idx], x3[idx]
        b1, b2, b3 = f1[idx], f2[idx], f3[idx]
        xm = np.where(np.abs(b1) < np.abs(b2), a1, a2)
        tol = 4.0 * _EPS * np.abs(xm) + 1e-300
        width = np.abs(a2 - a1)
        tl = tol / np.where(width > 0, width, 1.0)
        done = (tl > 0.5) | (b1 == 0) | (width == 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = (a1 - a2) / (a3 - a2)
            ph = (b1 - b2) / (b3 - b2)
            iq = (ph * ph < xi) & ((1 - ph) ** 2 < 1 - xi)
            t_iq = b1 / (b2 - b1) * b3 / (b2 - b3) + (a3 - a1) / (a2 - a1) * b1 / (b3 - b1) * b2 / (b3 - b2)
        tn = np.where(iq & np.isfinite(t_iq), t_iq, 0.5)
        t[idx] = np.clip(tn, tl, 1 - tl)
        x1[idx] = np.where(done & (b1 != 0), xm, x1[idx])
        active[idx] = ~done
    return np.where(np.abs(f1) <= np.abs(f2), x1, x2)


def _upper_bound(n):
    """lam_n never exceeds the n-th clamped-clamped root (constraint theorem)."""
    return (np.asarray(n, float) + 0.5) * math.pi + 0.05


def check_stable(G: Groups) -> np.ndarray:
    """True where the static stiffness is positive definite (below buckling)."""
    stable = G.p < P_CLAMPED_PINNED
    loaded = np.flatnonzero((G.p > 0) & stable)
    if loaded.size:
        stable[loaded] = eigen_count(np.zeros(loaded.size), G.take(loaded)) == 0
        # exactly singular (at buckling) is unstable too
        stable[loaded] &= determinant(np.zeros(loaded.size), G.take(loaded)) != 0
    return stable


# a step incommensurate with pi: asymptotic roots such as (n - 1/2) pi must not fall on the grid
_GRID_STEP = 0.7707
_GRID_FIRST = _GRID_STEP * 0.5 ** np.arange(3, 0, -1)


#: the grids tried before the count alone brackets the roots: close roots (a heavy payload's pair,
#: steel with cables near k = 1000 N/m) share a cell of the coarse grid and need the 4x finer one
_GRID_REFINEMENTS = (1, 4)


def _grid(modes: int, refine: int = 1) -> np.ndarray:
    top = float(_upper_bound(modes))
    step = _GRID_STEP / refine
    return np.concatenate([_GRID_FIRST / refine, np.arange(1, int(np.ceil(top / step)) + 1) * step])


def _grid_brackets(G: Groups, modes: int, grid: np.ndarray, verify: bool, det=None, count=None):
    """The first ``modes`` sign changes of the determinant on ``grid``; ``found`` where they are
    proven to isolate every root (the count at the top of the last one is ``modes``).
    Returns ``found, lo, hi, f_lo, f_hi`` (the determinant at the ends, for the refinement).
    ``det(lam, G)`` and ``count(lam, G)`` default to :func:`determinant` and :func:`eigen_count`
    (the segmented link, :mod:`solver.segmented`, passes its own)."""
    det = determinant if det is None else det
    eigen_count_ = eigen_count if count is None else count
    n_cfg = G.size
    values = det(grid[None, :], G.take((slice(None), None)))   # (n_cfg, n_grid)
    change = np.signbit(values[:, :-1]) != np.signbit(values[:, 1:])
    change &= (values[:, :-1] != 0) & (values[:, 1:] != 0)
    csum = np.cumsum(change, axis=1)
    found = csum[:, -1] >= modes
    rows, cols = np.nonzero(change & (csum <= modes))
    lo = np.zeros((n_cfg, modes))
    hi = np.zeros((n_cfg, modes))
    which = csum[rows, cols] - 1
    lo[rows, which] = grid[cols]
    hi[rows, which] = grid[cols + 1]
    f_lo = np.zeros((n_cfg, modes))
    f_hi = np.zeros((n_cfg, modes))
    f_lo[rows, which] = values[rows, cols]
    f_hi[rows, which] = values[rows, cols + 1]
    if verify:
        idx = np.flatnonzero(found)
        if idx.size:
            found[idx] = eigen_count_(hi[idx, -1], G.take(idx)) == modes
    return found, lo, hi, f_lo, f_hi


def _raise_if_buckled(G: Groups):
    stable = check_stable(G)
    if not stable.all():
        i = int(np.flatnonzero(~stable)[0])
        raise BucklingError("T0", f"the cables' compression P L^2/EI = {G.p[i]:.6g} buckles the link")


def eigenvalues(G: Groups, modes: int, *, verify: bool = True) -> np.ndarray:
    """The first ``modes`` roots ``lam = beta L`` of every configuration in ``G``.

    Returns an array ``(G.size, modes)``. Brackets are the first ``modes``
    sign changes of :func:`determinant` on a grid in (0, lam_max); the
    Wittrick-Williams count at the top of the last bracket must be exactly
    ``modes``: the brackets are disjoint and each holds at least one root, so
    each then holds exactly one and no root lies outside them (none missed or
    doubled). Configurations that fail are bracketed by bisection on the count
    itself. Raises :class:`BucklingError` for a configuration past buckling.
    """
    _check_modes(modes)
    _raise_if_buckled(G)
    return _isolated_roots(G, modes, verify)


def _isolated_roots(G, modes: int, verify: bool, *, det=None, count=None, scale=None,
                    subject: str = "the frequency equation",
                    hint: str = " (a root below lam = 1e-4 or an extreme ratio of parameters)") -> np.ndarray:
    """The first ``modes`` roots of every configuration of ``G``, the guarantee of :func:`eigenvalues`:
    grid brackets proven by the count at the top of the last one, else bracketing by the count alone,
    then Chandrupatla. ``det(lam, G)`` and ``count(lam, G)`` default to :func:`determinant` and
    :func:`eigen_count`; ``scale`` (per configuration) stretches the grid and the count's upper bound
    (the segmented link, :mod:`solver.segmented`, passes its own three); ``subject`` and ``hint`` word
    the error of a determinant that lost its digits."""
    det_at = determinant if det is None else det
    n_cfg = G.size
    lo, hi = np.zeros((n_cfg, modes)), np.zeros((n_cfg, modes))
    f_lo, f_hi = np.zeros((n_cfg, modes)), np.zeros((n_cfg, modes))
    todo = np.arange(n_cfg)
    for refine in _GRID_REFINEMENTS:
        grid = _grid(modes, refine) if scale is None else _grid(modes, refine) * float(np.max(scale))
        found, *ends = _grid_brackets(G.take(todo), modes, grid, verify, det=det, count=count)
        done = todo[found]
        lo[done], hi[done], f_lo[done], f_hi[done] = (e[found] for e in ends)
        todo = todo[~found]
        if todo.size == 0:
            break
    pair = G.take(np.repeat(np.arange(n_cfg), modes))
    x1, x2 = lo.ravel(), hi.ravel()

    def f(x, index):
        return det_at(x, pair.take(index) if index.size != x1.size else pair)

    f1, f2 = f_lo.ravel(), f_hi.ravel()        # the grid's values: its sign changes are the brackets
    if todo.size:
        lo[todo], hi[todo] = _bracket_by_count(G.take(todo), modes, count=count,
                                               scale=None if scale is None else scale[todo])
        rows = (todo[:, None] * modes + np.arange(modes)).ravel()
        f1[rows], f2[rows] = f(x1[rows], rows), f(x2[rows], rows)
        lost = rows[np.signbit(f1[rows]) == np.signbit(f2[rows])]
        if lost.size:                          # the determinant lost its digits (extreme values)
            raise SolverError("params", f"{subject} cannot be solved to full precision for "
                                        f"configuration {int(lost[0]) // modes}{hint}")
    return _chandrupatla(f, x1, x2, f1, f2).reshape(n_cfg, modes)


def eigenvalues_scalar(p: float, Kt: float, kh: float, Mp: float, Gamma: float, eps: float, modes: int, *,
                       verify: bool = True) -> list:
    """The first ``modes`` roots of one configuration given by its groups (floats), as a list.

    The same guarantee as :func:`eigenvalues`: sign changes of the determinant on the grid, the
    Wittrick-Williams count at the top of the last bracket equal to ``modes`` (else bracketing by
    the count alone), each root refined inside its bracket until the bracket is ``4 eps lam`` wide.
    """
    _check_modes(modes)
    c1, c2 = _hub_weights(kh)
    if not _stable_scalar(p, Kt, kh, c1, c2, Mp, Gamma, eps):
        raise BucklingError("T0", f"the cables' compression P L^2/EI = {p:.6g} buckles the link")
    det = _scalar_determinant(p, Kt, c1, c2, Mp, Gamma, eps)
    for refine in _GRID_REFINEMENTS:
        brackets = _sign_changes(det, _grid_list(modes, refine), modes)
        if len(brackets) == modes and (not verify or _count_point(brackets[-1][2], p, Kt, kh, Mp, Gamma, eps) == modes):
            break
    else:
        G = Groups(*(np.array([v], dtype=float) for v in (p, Kt, kh, Mp, Gamma, eps, 1.0)))
        lo, hi = _bracket_by_count(G, modes)
        brackets = [(a, det(a), b, det(b)) for a, b in zip(lo[0].tolist(), hi[0].tolist())]
    return [_refine_scalar(det, *bracket) for bracket in brackets]


def _sign_changes(det, grid: list, modes: int) -> list:
    """The first ``modes`` sign changes of ``det`` on ``grid``: ``(lo, det(lo), hi, det(hi))``."""
    brackets = []
    x_prev, f_prev = grid[0], det(grid[0])
    for x in grid[1:]:
        fx = det(x)
        if fx != 0 and f_prev != 0 and (fx < 0) != (f_prev < 0):
            brackets.append((x_prev, f_prev, x, fx))
            if len(brackets) == modes:
                break
        x_prev, f_prev = x, fx
    return brackets


def _stable_scalar(p, Kt, kh, c1, c2, Mp, Gamma, eps) -> bool:
    """:func:`check_stable` of one configuration in plain floats."""
    if not p < P_CLAMPED_PINNED:
        return False
    if p > 0:
        return _count_point(0.0, p, Kt, kh, Mp, Gamma, eps) == 0 and determinant_scalar(0.0, p, Kt, c1, c2, Mp, Gamma, eps) != 0
    return True


_GRID_LISTS: dict = {}


def _grid_list(modes: int, refine: int = 1) -> list:
    grid = _GRID_LISTS.get((modes, refine))
    if grid is None:
        grid = _GRID_LISTS[modes, refine] = _grid(modes, refine).tolist()
    return grid


def _scalar_determinant(p, Kt, c1, c2, Mp, Gamma, eps):
    """``lam -> D``: the determinant of one configuration at ``lam > 0`` in plain floats.

    :func:`_tip_determinant` written out with the configuration's constants bound once (about
    30 % cheaper than :func:`determinant_scalar`), the same operations in the same order: for
    ``p > 0`` the same floats as :func:`determinant_scalar`; at ``p = 0`` the wavenumbers are
    ``lam`` itself, as in :func:`determinant` (the sweep).
    """
    exp, expm1, sin, cos, sqrt = math.exp, math.expm1, math.sin, math.cos, math.sqrt
    pp = p * p
    Mpe = Mp * eps
    Gm = Mp * eps * eps + Gamma
    paper = p == 0

    def det(lam):
        if paper:
            a = g = lam
        else:
            lam4 = lam**4
            root = sqrt(pp + 4.0 * lam4)
            a = sqrt(0.5 * (root + p))
            g = sqrt(2.0 * lam4 / (root + p))
        s, c = sin(a), cos(a)
        E = exp(-g)
        m = -expm1(-2.0 * g)
        S = m / g if g > 0 else 2.0
        pl = 2.0 - m
        a2, g2 = a * a, g * g
        q = -(c1 * (a2 + g2) + c2 * g)
        ca = c2 * a
        E2 = 2.0 * E
        nE2a2 = -E2 * a2                 # (the products below are grouped as Python reads the originals)
        nqa2 = -q * a2
        f0 = E2 * s - a * S
        f1 = E2 * a * c - a * pl
        f2 = nE2a2 * s - a * g * m
        f3 = nE2a2 * a * c - a * g2 * pl
        h0 = q * s + ca * (c - E)
        h1 = q * a * c + ca * (-a * s + g * E)
        h2 = nqa2 * s + ca * (-a2 * c - g2 * E)
        h3 = nqa2 * a * c + ca * (a2 * a * s + g2 * g * E)
        lam4 = lam * lam * lam * lam
        lam4Mp = lam4 * Mp
        # tip_conditions of (f) and (h)
        T1f = f3 + p * f1 + lam4Mp * (f0 + eps * f1) - Kt * f0
        T2f = f2 - lam4 * (Mpe * f0 + Gm * f1)
        T1h = h3 + p * h1 + lam4Mp * (h0 + eps * h1) - Kt * h0
        T2h = h2 - lam4 * (Mpe * h0 + Gm * h1)
        return T1f * T2h - T1h * T2f

    return det


_NO_DIGITS = ("the frequency equation cannot be solved to full precision for these values "
              "(a root below lam = 1e-4 or an extreme ratio of parameters)")


def _refine_scalar(det, lo, f_lo, hi, f_hi, maxiter=100):
    """The root of ``det`` in the bracket ``lo < hi`` (``f_lo f_hi < 0``), to a bracket ``4 eps lam`` wide.

    Anderson-Bjorck (regula falsi, the retained end's value scaled down when the same end is
    kept twice: superlinear, and a bracket at every step) on ``det(lam)/lam^6``: the same zeros
    and signs, but the polynomial growth of the determinant (its tip terms, up to ``lam^10``)
    is mostly divided out, which leaves a nearly sinusoidal function (6.4 steps per root instead
    of 8.0 on random rigs). Each point is kept ``2 eps lam`` inside the bracket, so the bracket
    closes on the root: the same stopping rule as brentq (``rtol = 4 eps``).
    """
    if f_lo == 0 or f_hi == 0:
        return lo if f_lo == 0 else hi
    if not (f_lo < 0 < f_hi or f_hi < 0 < f_lo):     # no sign change (or NaN): the determinant lost its digits
        raise SolverError("params", _NO_DIGITS)
    if hi - lo <= 4.0 * _EPS * hi:
        return lo if abs(f_lo) <= abs(f_hi) else hi
    a, fa = lo, f_lo / (lo * lo * lo) ** 2
    b, fb = hi, f_hi / (hi * hi * hi) ** 2
    eps2 = 2.0 * _EPS
    for _ in range(maxiter):
        c = b - fb * (b - a) / (fb - fa)
        tol = eps2 * abs(c)
        if a < b:
            if not c >= a + tol:          # (also a NaN)
                c = a + tol if c == c else 0.5 * (a + b)
            elif c > b - tol:
                c = b - tol
        elif not c >= b + tol:
            c = b + tol if c == c else 0.5 * (a + b)
        elif c > a - tol:
            c = a - tol
        fc = det(c)
        if fc == 0.0:
            return c
        if fc != fc:
            raise SolverError("params", _NO_DIGITS)
        fc /= (c * c * c) ** 2
        if (fc < 0) == (fb < 0):
            m = 1.0 - fc / fb
            fa *= m if m > 0 else 0.5
        else:
            a, fa = b, fb
        b, fb = c, fc
        if abs(b - a) <= 2.0 * tol:
            return b if abs(fb) <= abs(fa) else a
    # not converged (values near overflow): Brent's method on what is left of the bracket
    from .roots import brent_root

    try:
        return brent_root(det, min(a, b), max(a, b), xtol=1e-300, rtol=4.0 * _EPS, maxiter=200)
    except (ValueError, RuntimeError):
        raise SolverError("params", _NO_DIGITS) from None


def _check_modes(modes):
    if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or not 1 <= modes <= EIGEN_MODES_MAX:
        raise ParameterError("modes", f"must be a whole number from 1 to {EIGEN_MODES_MAX}, got {modes!r}")


def _bracket_by_count(G: Groups, modes: int, count=None, scale=None):
    """Brackets isolating each root by bisection on the Wittrick-Williams count.

    ``count(lam, G)`` defaults to :func:`eigen_count`; ``scale`` (per configuration) multiplies
    the upper bound :func:`_upper_bound` (the segmented link's stiffest, lightest segment)."""
    count_at = eigen_count if count is None else count
    n_cfg = G.size
    n = np.tile(np.arange(1, modes + 1), n_cfg)
    cfg = np.repeat(np.arange(n_cfg), modes)
    Gp = G.take(cfg)
    hi = _upper_bound(n) if scale is None else _upper_bound(n) * np.repeat(np.asarray(scale, float), modes)
    c_hi = count_at(hi, Gp)
    # the determinant vanishes at lam = 0 itself: start just above it, where the count is 0
    lo = np.full(n.size, 1e-3)
    c_lo = count_at(lo, Gp)
    while np.any(c_lo > 0):
        lo = np.where(c_lo > 0, lo * 1e-3, lo)
        c_lo = count_at(lo, Gp)
    if np.any(c_hi < n):
        raise SolverError("params", "the frequencies of these values cannot be bracketed (extreme ratio of parameters)")
    for _ in range(200):
        todo = np.flatnonzero((c_lo != n - 1) | (c_hi != n))
        if todo.size == 0:
            break
        mid = 0.5 * (lo[todo] + hi[todo])
        c = count_at(mid, Gp.take(todo))
        upper = c >= n[todo]
        hi[todo[upper]], c_hi[todo[upper]] = mid[upper], c[upper]
        lo[todo[~upper]], c_lo[todo[~upper]] = mid[~upper], c[~upper]
    else:
        raise SolverError("params", "two frequencies of these values coincide to machine precision")
    return lo.reshape(n_cfg, modes), hi.reshape(n_cfg, modes)
