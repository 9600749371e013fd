r"""The beam-column of the link: its wavenumbers, bounded basis, tip conditions and determinant.

The one owner of these formulas (issue 22): :mod:`solver.frequency_equation` (one uniform link)
and :mod:`solver.segmented` (pieces of their own EI and rho) import them from here, so neither
writes them again. Each is written once for floats (``xp = math``: one configuration, no numpy
wrappers) and arrays (``xp = numpy``: a sweep), the same operations in the same order.

With the cables' compression ``P`` the link obeys ``EI Psi'''' + P Psi'' - rho w^2 Psi = 0``
(Eq. 22 with ``cable_pretension``); in ``xi = s/L``, ``lam = beta L`` (Eq. 29), ``p = P L^2/EI``::

    psi'''' + p psi'' - lam^4 psi = 0,
    psi = A sin(a xi) + B cos(a xi) + C exp(-g xi) + D' 2 exp(-g) sinh(g xi)/g,
    a^2 = (sqrt(p^2 + 4 lam^4) + p)/2,   g^2 = (sqrt(p^2 + 4 lam^4) - p)/2.

The derivation of the boundary conditions and of the 2x2 determinant (Eq. 35 generalised) is in
the docstring of :mod:`solver.frequency_equation`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .parameters import (Rig, axial_group, hub_group, inertia_group, mass_group, rig_tip_spring_and_axial_load,
                         stiffness_group, tip_spring_and_axial_load)

__all__ = ["Groups", "groups_of", "scalar_groups", "group_values", "frequency_hz", "wavenumbers", "beam_column_wavenumbers",
           "payload_inertia", "payload_mass_form", "tip_block", "tip_determinant", "tip_rows", "tip_conditions", "determinant", "determinant_scalar", "determinant_function"]


# --------------------------------------------------------------------------
# the non-dimensional groups


def group_values(EI, rho, L, mp, Jp, K_tip, P, k_hub, e, sqrt=math.sqrt):
    """``(p, Kt, kh, Mp, Gamma, eps, omega_scale)`` of physical parameters (floats, or arrays with
    ``sqrt = numpy.sqrt``): ``p = P L^2/EI``, ``Kt = K_tip L^3/EI``, ``kh = k_hub L/EI``, Eq. 39's
    ``Mp, Gamma``, ``eps = e/L`` and ``omega_scale = sqrt(EI/(rho L^4))`` [rad/s] so that
    ``omega = lam^2 omega_scale``. The one place the frequency equation's groups are formed."""
    return (axial_group(P, L, EI), stiffness_group(K_tip, L, EI), hub_group(k_hub, L, EI),
            mass_group(mp, rho, L), inertia_group(Jp, rho, L), e / L, sqrt(EI / (rho * L**4)))


@dataclass(frozen=True)
class Groups:
    """Non-dimensional boundary data of one or many configurations (arrays).

    ``p`` compression ``P L^2/EI``; ``Kt`` tip spring ``K_tip L^3/EI``;
    ``kh`` hub stiffness ``k_hub L/EI`` (inf = clamped); ``Mp``, ``Gamma`` as
    Eq. 39; ``eps = e/L``; ``omega_scale = sqrt(EI/(rho L^4))`` so that
    ``omega = lam^2 omega_scale`` (:func:`group_values`).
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
        values = group_values(EI, rho, L, mp, Jp, K_tip, P, k_hub, e, np.sqrt)
        shape = np.broadcast_shapes(*(np.shape(v) for v in values))
        return cls(*(np.broadcast_to(np.asarray(v, float), shape).ravel().copy() for v in values))


_TWO_PI = 2 * math.pi


def frequency_hz(lam, omega_scale):
    """Eq. 29: the natural frequency [Hz] of the root ``lam = beta L``, ``f = lam^2 omega_scale/(2 pi)`` with
    ``omega_scale = sqrt(EI/(rho L^4))`` [rad/s] of :func:`group_values` (floats or broadcasting arrays). The
    one place this conversion is written."""
    return lam * lam * omega_scale / _TWO_PI


def groups_of(rig: Rig, *, cables: bool | None = None) -> Groups:
    """The :class:`Groups` of one rig (``cables`` overrides ``rig.cables``)."""
    if cables is not None and cables != rig.cables:
        rig = rig.replace(cables=cables)
    return Groups(*(np.array([x], dtype=float) for x in scalar_groups(rig)))


def scalar_groups(rig: Rig) -> tuple[float, float, float, float, float, float, float]:
    """:func:`group_values` of one rig as floats, in the order of :class:`Groups`' fields:
    ``(p, Kt, kh, Mp, Gamma, eps, omega_scale)``."""
    K_tip, P = rig_tip_spring_and_axial_load(rig)
    return group_values(rig.EI, rig.rho, rig.L, rig.mp, rig.Jp, K_tip, P, rig.k_hub, rig.e)


# --------------------------------------------------------------------------
# wavenumbers and the bounded basis


def beam_column_wavenumbers(lam4, p, xp=np):
    """Wavenumbers ``a, g`` of ``psi'''' + p psi'' - lam4 psi = 0`` (module docstring): ``a^4 - p a^2 =
    lam4 = g^4 + p g^2``; ``lam4 >= 0``, floats (``xp = math``) or arrays (``xp = numpy``).

    ``g^2 = 2 lam^4/(root + p)`` instead of ``(root - p)/2`` avoids cancelling for ``p >> lam^2``.
    The one place these are written (the uniform link and every piece of a segmented one).
    """
    sqrt = xp.sqrt
    root = sqrt(p * p + 4.0 * lam4)
    denom = root + p
    a = sqrt(0.5 * denom)
    if xp is math:
        g = math.sqrt(2.0 * lam4 / denom) if denom > 0 else 0.0
    else:
        g = np.sqrt(np.where(denom > 0, 2.0 * lam4 / np.where(denom > 0, denom, 1.0), 0.0))
    return a, g


def wavenumbers(lam, p):
    """``a, g`` of the beam-column at ``lam = beta L`` (arrays; :func:`beam_column_wavenumbers`)."""
    return beam_column_wavenumbers(np.asarray(lam, float) ** 4, p, np)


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


# --------------------------------------------------------------------------
# root and tip conditions, the determinant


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


def payload_inertia(Mp, Gamma, eps):
    """``(m11, m12, m22) = (Mp, Mp eps, Mp eps^2 + Gamma)``: the inertia on ``(psi(1), psi'(1))`` of a payload of
    mass Mp and inertia Gamma about its centre, offset eps beyond the tip along the tip tangent (Eqs. 23-24 with
    ``payload_offset``; floats or arrays)."""
    return Mp, Mp * eps, Mp * eps * eps + Gamma


def payload_mass_form(v, r, Mp, Gamma, eps):
    """``m11 v^2 + 2 m12 v r + m22 r^2 = Mp (v + eps r)^2 + Gamma r^2`` with :func:`payload_inertia`: the
    payload's share of a mode's mass, over ``rho L``, at the tip deflection ``v = psi(1)`` and slope
    ``r = psi'(1)`` (d/dxi); twice its kinetic energy over ``rho L omega^2`` (floats or arrays)."""
    m11, m12, m22 = payload_inertia(Mp, Gamma, eps)
    return m11 * v * v + 2.0 * m12 * v * r + m22 * r * r


def tip_block(lam4, Kt, Mp, Gamma, eps):
    """The payload's and the cables' terms at the tip: the symmetric 2x2 ``(b11, b12, b22)`` acting on
    ``(psi(1), psi'(1))``, ``b11 = Kt - lam^4 Mp``, ``b12 = -lam^4 Mp eps``, ``b22 = -lam^4 (Mp eps^2 + Gamma)``:
    the cables' tip spring Kt less ``lam^4`` times :func:`payload_inertia` (floats or arrays). The Wittrick-Williams
    count adds the block to its tip node.

    Read off :func:`tip_determinant`, the one transcription of the tip's terms, on unit solutions ``e_k``
    (derivative k equal to 1, the others 0) with ``p = 0``: ``b11 = -D(e0, e2)``, ``b12 = -D(e0, e3)``,
    ``b22 = -D(e1, e3)``. Each entry is the same rounding of the same products as the tip conditions' own (the
    products with the zeros vanish exactly), so the count and the determinants see one block."""
    zero = 0.0 * lam4                                   # (zeros of lam4's shape: floats or arrays)
    one = zero + 1.0
    m11, m12, m22 = payload_inertia(Mp, Gamma, eps)
    return (-tip_determinant(one, zero, zero, zero, zero, zero, one, zero, lam4, 0.0, Kt, m11, m12, m22),
            -tip_determinant(one, zero, zero, zero, zero, zero, zero, one, lam4, 0.0, Kt, m11, m12, m22),
            -tip_determinant(zero, one, zero, zero, zero, zero, zero, one, lam4, 0.0, Kt, m11, m12, m22))


def tip_determinant(f0, f1, f2, f3, h0, h1, h2, h3, lam4, p, Kt, m11, m12, m22):
    """``T1(f) T2(h) - T1(h) T2(f)``: the 2x2 determinant of the tip conditions on two solutions with
    derivatives ``f0..f3`` and ``h0..h3`` at xi = 1 (generalised Eq. 35), the payload given by its
    :func:`payload_inertia` ``(m11, m12, m22)``. The tip shear ``T1`` (Eq. 24) and moment ``T2`` (Eq. 23) of a
    solution ``d``, with the effects (:mod:`solver.frequency_equation`)::

        T1 = d3 + p d1 - (b11 d0 + b12 d1),    T2 = d2 + (b12 d0 + b22 d1),
        b11 = Kt - lam^4 m11,  b12 = -lam^4 m12,  b22 = -lam^4 m22,

    i.e. ``T1 = d3 + p d1 + lam^4 Mp (d0 + eps d1) - Kt d0`` and ``T2 = d2 - lam^4 (Mp eps d0 + (Mp eps^2 +
    Gamma) d1)``.

    The one transcription of the payload's and the cables' terms at the tip (floats or arrays): the uniform
    link's determinant calls it once per evaluation (its single configuration's inner loop, where a call per
    solution would cost 13 % more instructions per solve; docs/performance.md), the segmented link's twice;
    :func:`tip_rows` reads each solution's rows off it exactly (``T1(d) = D(d, e2)``, ``T2(d) = -D(d, e3)``
    with the unit vectors ``e2 = (0, 0, 1, 0)``, ``e3 = (0, 0, 0, 1)``: the other terms vanish exactly)."""
    nl4 = -lam4
    b11, b12, b22 = Kt + nl4 * m11, nl4 * m12, nl4 * m22     # (the roundings of Kt - lam4 m11, -(lam4 m12), ...)
    pb = p - b12
    return ((f3 + pb * f1 - b11 * f0) * (h2 + (b12 * h0 + b22 * h1))
            - (h3 + pb * h1 - b11 * h0) * (f2 + (b12 * f0 + b22 * f1)))


def tip_rows(d0, d1, d2, d3, lam4, p, Kt, m11, m12, m22):
    """The tip shear ``T1`` (Eq. 24) and moment ``T2`` (Eq. 23) of one solution with derivatives ``d0..d3`` at
    xi = 1, read off :func:`tip_determinant` against the unit solutions (``T1(d) = D(d, e2)``, ``T2(d) =
    -D(d, e3)``; floats or arrays)."""
    zero = 0.0 * d0
    one = zero + 1.0
    return (tip_determinant(d0, d1, d2, d3, zero, zero, one, zero, lam4, p, Kt, m11, m12, m22),
            -tip_determinant(d0, d1, d2, d3, zero, zero, zero, one, lam4, p, Kt, m11, m12, m22))


def tip_conditions(d0, d1, d2, d3, lam4, p, Kt, Mp, Gamma, eps):
    """:func:`tip_rows` of a payload given by its mass ``Mp``, inertia ``Gamma`` and offset ``eps``."""
    return tip_rows(d0, d1, d2, d3, lam4, p, Kt, *payload_inertia(Mp, Gamma, eps))


def determinant_function(p, Kt, c1, c2, Mp, Gamma, eps, xp=np):
    """``lam -> D``: the 2x2 determinant of the tip conditions on the root pair ``phi1, phi2`` at
    xi = 1 (generalised Eq. 35), for one configuration in floats (``xp = math``) or for arrays of
    configurations (``xp = numpy``, ``lam`` broadcast with them). The one transcription of the
    determinant: the sweep, a single configuration and the buckling search all evaluate it.

    At ``p = 0`` (the paper's model) the wavenumbers are ``lam`` itself, without square roots.
    """
    paper = not np.any(p) if xp is np else p == 0
    floats = xp is math
    sin, cos, exp, expm1 = xp.sin, xp.cos, xp.exp, xp.expm1     # bound once: the scalar path is call-bound
    wave, tip_det = beam_column_wavenumbers, tip_determinant
    m11, m12, m22 = payload_inertia(Mp, Gamma, eps)
    nc1 = -c1

    def det(lam):
        lam2 = lam * lam
        lam4 = lam2 * lam2
        if paper:
            a = g = lam
        else:
            a, g = wave(lam4, p, xp)
        s, c = sin(a), cos(a)
        E = exp(-g)
        m = -expm1(-2.0 * g)
        if floats:
            S = m / g if g > 0 else 2.0            # (1 - exp(-2 g))/g -> 2 as g -> 0
        else:
            S = np.where(g > 0, m / np.where(g > 0, g, 1.0), 2.0)
        pl = 2.0 - m
        a2, g2 = a * a, g * g
        q = nc1 * (a2 + g2) - c2 * g              # -(c1 (a^2 + g^2) + c2 g), the same rounding, one negation fewer
        ca = c2 * a
        # phi1 = 2E u1 - a u4, phi2 = q u1 + c2 a (u2 - u3) at xi = 1 (u1..u3 = sin, cos, e^-g xi; u4 of
        # value S, slope pl = 2 - m, u4'' = g m, u4''' = g^2 pl), their common factors taken out:
        #   phi1: 2E s - a S,  a (2E c - pl),  -a (a 2E s + g m),  -a (a^2 2E c + g^2 pl)
        #   phi2: u - w,  a v + g w,  -(a^2 u + g^2 w),  g^3 w - a^3 v,   u = q s + ca c, v = q c - ca s, w = ca E
        # (37 operations instead of 53: the single configuration's ~50 evaluations are operation- and
        # call-bound; docs/performance.md)
        E2 = 2.0 * E
        Es, Ec = E2 * s, E2 * c
        na = -a
        u, v, w = q * s + ca * c, q * c - ca * s, ca * E
        return tip_det(Es - a * S, a * (Ec - pl), na * (a * Es + g * m), na * (a2 * Ec + g2 * pl),
                       u - w, a * v + g * w, -(a2 * u + g2 * w), g2 * g * w - a2 * a * v,
                       lam4, p, Kt, m11, m12, m22)

    return det


def determinant(lam, G: Groups):
    """The frequency determinant (generalised Eq. 35) at ``lam`` (broadcast with G): :func:`determinant_function`."""
    c1, c2 = (0.0, 1.0) if np.isinf(G.kh).all() else _hub_weights(G.kh)
    return determinant_function(G.p, G.Kt, c1, c2, G.Mp, G.Gamma, G.eps, np)(np.asarray(lam, float))


def determinant_scalar(lam, p, Kt, c1, c2, Mp, Gamma, eps):
    """:func:`determinant` of one configuration at one ``lam`` in plain floats: :func:`determinant_function`."""
    return determinant_function(p, Kt, c1, c2, Mp, Gamma, eps, math)(lam)
