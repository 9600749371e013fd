r"""The exact frequencies of a segmented link with located effects (issue 11).

A link of uniform pieces joined at junctions (:mod:`solver.link_layout`):
segment boundaries (EI, rho change) and stations (point mass ``m``, rotary
inertia ``J``, hinge ``k``). A rig without located effects never comes here:
:func:`solver.frequencies.natural_frequencies` keeps the single-segment path
of :mod:`solver.frequency_equation` (bit-identical).

Derivation (``xi = s/L``, reference EI, rho of the rig, ``lam^4 = rho w^2 L^4/EI``)
-----------------------------------------------------------------------------------
On piece k (EI factor ``f_k = EI_k/EI``, rho factor ``r_k``, length ``h_k``)
``f_k psi'''' + p psi'' - r_k lam^4 psi = 0``, i.e. the beam-column of
:mod:`solver.frequency_equation` with ``lam_k^4 = lam^4 r_k/f_k`` and
``p_k = p/f_k``; its solution is written in that module's bounded basis on
``[0, h_k]`` (:func:`_basis_table`): every function and derivative is O(1)
times powers of the wavenumbers on the whole piece, with no growth.

Unknowns (the "global matrix"): the two root solutions ``phi1, phi2`` of
piece 0 (the module's root pair, the hub condition
``c1 f_0 psi''(0) - c2 psi'(0) = 0`` with ``c1, c2`` of :func:`_hub_weights`),
then the 4 coefficients of each further piece. Rows: the 4 conditions of
each junction j between pieces j (left, at ``x = h_j``) and j + 1 (right, at
``x = 0``), from the station physics of :mod:`solver.link_layout` (moment
``f psi''``, transverse force ``f psi''' + p psi'``; ``M = m/(rho L)``,
``G = J/(rho L^3)``, ``c = EI/(k L)`` the hinge compliance, 0 when intact,
``S = k_g L^3/EI`` a transverse spring to ground)::

    psi_R = psi_L                                                     deflection
    psi'_R = psi'_L + c f_L psi''_L                                   hinge (moment continuous)
    f_R psi''_R = f_L psi''_L - lam^4 G psi'_R                        rotary inertia (outboard slope)
    f_R psi'''_R + p psi'_R = f_L psi'''_L + p psi'_L + (lam^4 M - S) psi_L   point mass, spring

solved for the outboard state by :func:`junction_state` (the one
transcription of the junction, used by every path), each row being
``state_R - junction_state(state_L) = 0``; then the 2 tip conditions
:func:`tip_conditions` on the last piece with ``(psi'', psi''')`` scaled by its
``f``. All entries are O(1) times powers of lam, continuous in lam and
without poles; the determinant's simple zeros are the natural frequencies.
A station at ``s = 0`` or ``s = L`` is a junction next to a piece of zero
length (which carries the state across); two stations at one ``s`` are two
junctions with a zero-length piece between them (hinge first, hub side);
with one piece and no junction the matrix is today's 2x2 tip matrix.

One junction (two pieces: a rig with one located effect) has its own
evaluation without the 6x6 matrix, :func:`_two_piece_determinant` (a rank-one
update of the 2x2 tip matrix, no ``exp(g h)`` formed), checked against the
global matrix to 200 modes by the tests; more junctions use
:func:`_layout_entries`. Both are written once for ``xp = math`` (one
configuration in plain floats; the global matrix eliminated in Python by
:func:`_det_dense`) and ``xp = numpy`` (arrays of configurations; LAPACK).

Counting (Wittrick-Williams across junctions, :func:`layout_count` in
:mod:`solver.segmented_count`; the pieces in :mod:`solver.segmented_layout`): each
piece is cut into sub-elements short enough that their clamped-clamped count
is 0 with the piece's own ``lam_k, p_k`` (the bounds of
:mod:`solver.frequency_equation`); the assembled dynamic stiffness carries
``-lam^4 M`` on a station's deflection, ``-lam^4 G`` on its (outboard)
slope, a hinge as two slope DOFs joined by ``k L/EI``, the hub spring and
the tip block; the count is its number of negative eigenvalues. A piece
shorter than ``_H_MIN`` (1e-4 L) is taken as rigid and massless in the count
only (an element that short has stiffness ~ 1/h^3 and rounds away the O(1)
information): the count may then be off by one only within ~1e-4 of a
root, where the brackets fail their check and the solver falls back to
bisection, or refuses (never a silent wrong root).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .frequency_equation import (
    _GRID_REFINEMENTS, BucklingError, Groups, _basis, _basis_table, _bracket_by_count,
    _check_modes, _grid_list, _isolated_roots,
    _hub_weights, _sign_changes, refine_roots, scalar_groups, tip_conditions,
)
from .beam_column import beam_column_wavenumbers as _wave    # wavenumbers a, g of a piece: one owner
from .beam_column import payload_inertia, tip_determinant
from .link_layout import LinkLayout, check_layout_matches, layout_of
from .parameters import Rig
# the pieces and the count live in their own modules (issue 22, item 4); their public names stay importable here
from .segmented_count import _count_one, layout_count
from .segmented_layout import LayoutGroups, layout_groups, pieces_of, supported_bound

__all__ = ["LayoutGroups", "layout_groups", "layout_determinant", "layout_count", "layout_eigenvalues",
           "layout_eigenvalues_scalar", "pieces_of", "junction_state", "global_determinant",
           "SegmentedModeShapes", "layout_mode_shapes", "check_stable_layout"]


# --------------------------------------------------------------------------
# the determinant (one transcription for floats and arrays)


def junction_state(d0, d1, d2, d3, fL, fR, p, lam4, M, G, c, S):
    """The state ``(psi, psi', psi'', psi''')`` just outboard of a junction from the state ``d0..d3``
    just inboard (floats or arrays): the station physics of :mod:`solver.link_layout` solved for
    the outboard side (moment ``f psi''``, transverse force ``f psi''' + p psi'``)::

        psi_R = psi_L
        psi'_R = psi'_L + c f_L psi''_L                                   (hinge, c = EI/(k L))
        f_R psi''_R = f_L psi''_L - lam^4 G psi'_R                        (rotary inertia)
        f_R psi'''_R + p psi'_R = f_L psi'''_L + p psi'_L + (lam^4 M - S) psi_L   (point mass, spring S)
    """
    e1 = d1 + c * fL * d2
    return d0, e1, (fL * d2 - lam4 * G * e1) / fR, (fL * d3 + p * d1 + (lam4 * M - S) * d0 - p * e1) / fR


def _piece_end(a, g, h, xp):
    """The bounded basis of a piece at its end ``x = h`` (wavenumbers ``a, g``): ``sin(a h)``,
    ``cos(a h)``, ``E = e^(-g h)``, ``m = 1 - e^(-2 g h)``, the value ``S = m/g`` of
    ``u4 = 2 e^(-g x) sinh(g x)/g`` (``2 h`` as g -> 0) and its slope ``pl = 2 - m``; floats
    (``xp = math``) or arrays (``xp = numpy``)."""
    ah = a * h
    m = -xp.expm1(-2.0 * g * h)
    if xp is math:
        S = m / g if g > 0 else 2.0 * h
    else:
        S = np.where(g > 0, m / np.where(g > 0, g, 1.0), 2.0 * h)
    return xp.sin(ah), xp.cos(ah), xp.exp(-g * h), m, S, 2.0 - m


def _root_pair_state(a, g, h0, c1, c2, xp):
    """States ``(psi, psi', psi'', psi''')`` at ``x = h_0`` of the root pair of piece 0 (wavenumbers
    ``a, g``; root condition ``c1 psi'' - c2 psi' = 0``, ``c1`` including the piece's EI factor):
    ``phi1 = 2E u1 - a u4``, ``phi2 = q u1 + c2 a (u2 - u3)``, ``E = e^(-g h0)``,
    ``q = -(c1 (a^2 + g^2) + c2 g)``, as :func:`solver.beam_column.determinant_function` does at h = 1."""
    s, c, E, m, S, pl = _piece_end(a, g, h0, xp)
    a2, g2 = a * a, g * g
    q = -c1 * (a2 + g2) - c2 * g                  # the same operations as determinant_function's (at h = 1)
    ca = c2 * a
    E2 = 2.0 * E
    Es, Ec = E2 * s, E2 * c                       # the common factors taken out as there
    na = -a
    u, v, w = q * s + ca * c, q * c - ca * s, ca * E
    return ((Es - a * S, a * (Ec - pl), na * (a * Es + g * m), na * (a2 * Ec + g2 * pl)),
            (u - w, a * v + g * w, -(a2 * u + g2 * w), g2 * g * w - a2 * a * v))


def _layout_entries(lam, p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, xp):
    """The non-zero entries ``{(row, column): value}`` of the global matrix and its size.

    Columns: the root pair of piece 0, then the 4 basis functions of each further piece. Rows:
    per junction the 4 components of ``state_R - junction_state(state_L)`` (equivalent to the
    module docstring's rows: :func:`junction_state` is their solution for the outboard side, an
    invertible map), then the 2 tip conditions. ``h, f, r`` (per piece) and ``M, G, c, S`` (per
    junction) are sequences of floats or arrays.
    """
    lam4 = lam * lam * lam * lam
    out = {}
    left = _root_pair_state(*_wave(lam4 * r[0] / f[0], p / f[0], xp), h[0], c1 * f[0], c2, xp)
    left_cols = (0, 1)
    col, row = 2, 0
    for j in range(len(h) - 1):
        k = j + 1
        a, g = _wave(lam4 * r[k] / f[k], p / f[k], xp)
        b0 = _basis_table(0.0, a, g, h[k], xp)
        for cc, d in zip(left_cols, left):
            for i, e in enumerate(junction_state(*d, f[j], f[k], p, lam4, M[j], G[j], c[j], S[j])):
                out[row + i, cc] = -e
        for fn in range(4):
            for i in range(4):
                out[row + i, col + fn] = b0[i][fn]
        bh = _basis_table(h[k], a, g, h[k], xp)
        left = [[bh[d][fn] for d in range(4)] for fn in range(4)]
        left_cols = tuple(range(col, col + 4))
        col += 4
        row += 4
    fN = f[-1]
    for cc, (d0, d1, d2, d3) in zip(left_cols, left):
        T1, T2 = tip_conditions(d0, d1, fN * d2, fN * d3, lam4, p, Kt, Mp, Gamma, eps)
        out[row, cc] = T1
        out[row + 1, cc] = T2
    return out, col


def _two_piece_determinant(lam, p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, xp):
    r"""The determinant of a link of two pieces (one junction) without the global matrix.

    The root pair's states at the junction, carried across it by :func:`junction_state`, are
    written in piece 1's basis with its growing function rescaled: near ``x = 0``,
    ``u4 = 2 e^(-g h) sinh(g x)/g``, so the coefficients ``(k0, k1, k2, z)`` of
    ``(sin, cos, e^(-g x), sinh(g x)/g)`` solve a 4x4 system of determinant
    ``-a (a^2 + g^2)^2`` (never 0 for lam > 0), by hand::

        k2 = (psi'' + a^2 psi)/(a^2 + g^2),  k1 = psi - k2,
        k0 = (g^2 r1 - r3)/(a (a^2 + g^2)),  z = r1 - a k0,   r1 = psi' + g k2,  r3 = psi''' + g^3 k2.

    At the tip the solution is ``beta + z u4(h)/(2E)``, ``E = e^(-g h)``: the tip matrix (2 x 2
    over the root pair) is ``B + t z^T/(2E)`` with ``B`` the tip conditions of the bounded part
    ``beta``, ``t`` those of ``u4``. Its determinant times ``2E > 0`` is::

        D = 2E det B + t1 (z1 B22 - z2 B21) + t2 (z2 B11 - z1 B12)
          = 2E D_tip(beta_1, beta_2) + D_tip(u4, z1 beta_2 - z2 beta_1)

    (exact: a rank-one update of a 2x2; ``D_tip`` is :func:`solver.beam_column.tip_determinant`, the tip
    conditions being linear in the state, so two calls of the one transcription of the tip's terms). Every term is bounded: no ``e^(g h)`` is formed, so
    nothing cancels at high modes. ``D`` is the global determinant divided by a positive
    function and the constant-sign determinant of the local solve: the same zeros, continuous,
    without poles.
    """
    return _two_piece(p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, xp)(lam)


def _two_piece(p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, xp):
    """``lam -> D`` of :func:`_two_piece_determinant` with the configuration's constants bound
    once (the scalar path calls it about 50 times per solve; the vector path once per step)."""
    h0, h1 = h
    f0, f1 = f
    M0, G0, C0, S0 = M[0], G[0], c[0], S[0]
    p0, p1 = p / f0, p / f1
    w0, w1 = r[0] / f0, r[1] / f1
    paper = xp is math and p == 0           # a = g = lam_k: no square roots (the paper's model)
    s0, s1 = (w0 ** 0.25, w1 ** 0.25) if paper else (None, None)
    c1f0 = c1 * f0
    m11, m12, m22 = payload_inertia(Mp, Gamma, eps)
    tip_det = tip_determinant

    def det(lam):
        lam4 = lam * lam * lam * lam
        if paper:
            a = g = lam * s0
        else:
            a, g = _wave(lam4 * w0, p0, xp)
        left = _root_pair_state(a, g, h0, c1f0, c2, xp)
        if paper:
            a = g = lam * s1
        else:
            a, g = _wave(lam4 * w1, p1, xp)
        # piece 1 at x = h1: sin, cos, e^(-g x) and u4 (value S = (1 - e^(-2 g h))/g, slope pl = 2 - g S)
        sn, cs, E, m, S, pl = _piece_end(a, g, h1, xp)
        a2 = a * a
        g2 = g * g
        a3, g3 = a2 * a, g2 * g
        ag = a2 + g2
        aag = a * ag
        cols = []
        for d0, d1, d2, d3 in left:
            e0, e1, e2, e3 = junction_state(d0, d1, d2, d3, f0, f1, p, lam4, M0, G0, C0, S0)
            k2 = (e2 + a2 * e0) / ag
            k1 = e0 - k2
            r1 = e1 + g * k2
            k0 = (g2 * r1 - (e3 + g3 * k2)) / aag
            P = k0 * sn + k1 * cs           # the bounded part k0 sin + k1 cos + k2 e^(-g x) at h1
            Q = k0 * cs - k1 * sn
            R = k2 * E
            cols.append((P + R, a * Q - g * R, f1 * (g2 * R - a2 * P), -f1 * (a3 * Q + g3 * R), r1 - a * k0))
        (b0, b1, b2, b3, z1), (c0, c1_, c2_, c3, z2) = cols
        # 2E det B + t1 (z1 B22 - z2 B21) + t2 (z2 B11 - z1 B12) = 2E D(beta_1, beta_2) + D(u4, z1 beta_2 - z2 beta_1)
        # (D: tip_determinant; the tip conditions are linear in the state)
        return (2.0 * E * tip_det(b0, b1, b2, b3, c0, c1_, c2_, c3, lam4, p, Kt, m11, m12, m22)
                + tip_det(S, pl, f1 * g * m, f1 * g2 * pl, z1 * c0 - z2 * b0, z1 * c1_ - z2 * b1, z1 * c2_ - z2 * b2,
                          z1 * c3 - z2 * b3, lam4, p, Kt, m11, m12, m22))

    return det


def _det_dense(A: list) -> float:
    """Determinant of a small dense matrix (list of row lists) by Gaussian elimination with
    partial pivoting, in plain floats."""
    n = len(A)
    det = 1.0
    for k in range(n):
        piv, best = k, abs(A[k][k])
        for i in range(k + 1, n):
            v = abs(A[i][k])
            if v > best:
                piv, best = i, v
        if best == 0.0:
            return 0.0
        if piv != k:
            A[k], A[piv] = A[piv], A[k]
            det = -det
        pr = A[k]
        pk = pr[k]
        det *= pk
        for i in range(k + 1, n):
            row = A[i]
            m = row[k] / pk
            if m:
                for jj in range(k + 1, n):
                    row[jj] -= m * pr[jj]
    return det


def layout_determinant(lam, LG: LayoutGroups):
    """The global determinant at ``lam`` (broadcast with the leading shape of ``LG``)."""
    lam = np.asarray(lam, float)
    B = LG.base
    c1, c2 = _hub_weights(B.kh)
    P = LG.n_pieces
    pieces = [[np.asarray(getattr(LG, n))[..., k] for k in range(P)] for n in ("h", "f", "r")]
    junctions = [[np.asarray(getattr(LG, n))[..., j] for j in range(P - 1)] for n in ("M", "G", "c", "S")]
    if P == 2:
        return _two_piece_determinant(lam, B.p, B.Kt, c1, c2, B.Mp, B.Gamma, B.eps, *pieces, *junctions, np)
    return global_determinant(lam, LG)


def global_determinant(lam, LG: LayoutGroups):
    """The determinant of the global matrix (any number of pieces; LAPACK), broadcast as
    :func:`layout_determinant`."""
    lam = np.asarray(lam, float)
    B = LG.base
    c1, c2 = _hub_weights(B.kh)
    P = LG.n_pieces
    pieces = [[np.asarray(getattr(LG, n))[..., k] for k in range(P)] for n in ("h", "f", "r")]
    junctions = [[np.asarray(getattr(LG, n))[..., j] for j in range(P - 1)] for n in ("M", "G", "c", "S")]
    entries, N = _layout_entries(lam, B.p, B.Kt, c1, c2, B.Mp, B.Gamma, B.eps, *pieces, *junctions, np)
    shape = np.broadcast_shapes(lam.shape, np.shape(B.p), *(np.shape(v) for v in entries.values()))
    A = np.zeros(shape + (N, N))
    for (i, j), v in entries.items():
        A[..., i, j] = v
    if N == 2:
        return A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    return np.linalg.det(A)


def _scalar_layout_determinant(groups: tuple, pieces: tuple):
    """``lam -> D`` of one configuration in plain floats: :func:`_layout_entries` with ``xp = math``."""
    p, Kt, kh, Mp, Gamma, eps = groups
    c1, c2 = _hub_weights(kh)
    h, f, r, M, G, c, S = pieces
    if len(h) == 2:
        return _two_piece(p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, math)

    def det(lam):
        entries, N = _layout_entries(lam, p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, math)
        A = [[0.0] * N for _ in range(N)]
        for (i, j), v in entries.items():
            A[i][j] = v
        return _det_dense(A)

    return det


# --------------------------------------------------------------------------
# roots


def check_stable_layout(LG: LayoutGroups) -> np.ndarray:
    """True where the static stiffness of the segmented link is positive definite (below buckling):
    :func:`layout_count` at w = 0 is 0 and the static determinant is not 0 (as
    :func:`solver.frequency_equation.check_stable`). Beyond :func:`supported_bound` times the stiffest
    segment's EI factor (the clamped-pinned load without springs to ground) every layout is buckled (no count
    needed)."""
    p = np.asarray(LG.base.p, float).reshape(LG.size)
    bound = supported_bound(np.asarray(LG.h, float).reshape(LG.size, -1), np.asarray(LG.S, float).reshape(LG.size, -1))
    stable = p < bound * np.asarray(LG.f, float).reshape(LG.size, -1).max(axis=1)
    loaded = np.flatnonzero((p > 0) & stable)
    if loaded.size:
        sub = LG.take(loaded)
        stable[loaded] = (layout_count(np.zeros(loaded.size), sub) == 0) & (layout_determinant(0.0, sub) != 0)
    return stable


def _raise_if_buckled(LG: LayoutGroups):
    stable = check_stable_layout(LG)
    if not stable.all():
        i = int(np.flatnonzero(~stable)[0])
        raise BucklingError("T0", f"the cables' compression P L^2/EI = {float(np.ravel(LG.base.p)[i]):.6g} buckles "
                                  f"the segmented link (see `cablelink freq` for its buckling pretension)")


def layout_eigenvalues(LG: LayoutGroups, modes: int, *, verify: bool = True) -> np.ndarray:
    """The first ``modes`` roots ``lam`` of every configuration of ``LG``: ``(LG.size, modes)``.

    The same guarantee as :func:`solver.frequency_equation.eigenvalues`: the first ``modes`` sign
    changes of :func:`layout_determinant` on a grid, accepted when :func:`layout_count` at the top
    of the last one is ``modes`` (else bracketed by bisection on the count), refined by
    :func:`solver.frequency_equation.refine_roots` (as the single configuration's roots).
    """
    _check_modes(modes)
    _raise_if_buckled(LG)
    return _isolated_roots(LG, modes, verify, det=layout_determinant, count=layout_count, scale=LG.scale,
                           subject="the frequency equation of the segmented link", hint="")


def layout_eigenvalues_scalar(rig: Rig, modes: int, layout: LinkLayout | None = None, *,
                              verify: bool = True) -> list:
    """The first ``modes`` roots of one rig with its layout (default ``layout_of(rig)``), as a list.

    Plain floats for the determinant (:func:`_scalar_layout_determinant`); the count at the top of
    the last bracket must be ``modes`` (else bracketing by the count alone); each root refined
    inside its bracket to ``4 eps lam`` (:func:`solver.frequency_equation.refine_roots` in floats)."""
    _check_modes(modes)
    if layout is None:
        layout = layout_of(rig)
    else:
        check_layout_matches(rig, layout)
    *groups, omega_scale = scalar_groups(rig)
    pieces = pieces_of(layout, rig.EI, rig.rho)
    h, f, r, M, G, c, S = pieces
    if groups[0] > 0:
        _raise_if_buckled(_one(groups, omega_scale, pieces))
    det = _scalar_layout_determinant(tuple(groups), pieces)
    top = max(max(fk / rk for hk, fk, rk in zip(h, f, r) if hk > 0) ** 0.25, 1.0)   # LayoutGroups.scale
    for refine in _GRID_REFINEMENTS:
        grid = [x * top for x in _grid_list(modes, refine)]
        brackets = _sign_changes(det, grid, modes)
        if len(brackets) == modes and (not verify or _count_one(brackets[-1][2], groups, pieces) == modes):
            break
    else:
        LG = _one(groups, omega_scale, pieces)
        lo, hi = _bracket_by_count(LG, modes, count=layout_count, scale=LG.scale)
        brackets = [(a, det(a), b, det(b)) for a, b in zip(lo[0].tolist(), hi[0].tolist())]
    return [refine_roots(det, lo, f_lo, hi, f_hi, math) for lo, f_lo, hi, f_hi in brackets]


def _one(groups, omega_scale, pieces) -> LayoutGroups:
    """The :class:`LayoutGroups` of one configuration."""
    return LayoutGroups(Groups(*(np.array([x], float) for x in (*groups, omega_scale))),
                        *(np.array([x], float).reshape(1, -1) for x in pieces))


# --------------------------------------------------------------------------
# mode shapes of the segmented link


@dataclass(frozen=True)
class SegmentedModeShapes:
    """Mass-normalised mode shapes of a segmented link: the interface of
    :class:`solver.mode_shapes.ModeShapes` (``lam``, ``omega``, ``frequencies_hz``, ``__call__``,
    ``tip``). Normalisation (the stations' and the payload's shares included)::

        int_0^L rho Psi^2 ds + sum_stations (m Psi(s)^2 + J Psi'(s+)^2)
            + mp (Psi(L) + e Psi'(L))^2 + Jp Psi'(L)^2 = 1   [1/kg],

    with ``Psi'(L)`` the payload's (outboard) slope. At a station the outboard piece is used
    (``Psi'`` jumps at a hinge).
    """

    rig: Rig
    lam: np.ndarray
    omega: np.ndarray
    _starts: tuple          # piece starts [xi]
    _pieces: tuple          # (h, a, g) per piece and mode: arrays (modes,)
    _coef: tuple            # per piece (modes, 4) coefficients of the piece's basis

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    def __call__(self, s, derivative: int = 0) -> np.ndarray:
        """``d^n Psi_i/ds^n`` at positions ``s`` [m]; array (modes, len(s)), n = 0..3."""
        L = self.rig.L
        xi = np.atleast_1d(np.asarray(s, float)) / L
        out = np.zeros((self.lam.size, xi.size))
        starts = np.array(self._starts)
        which = np.clip(np.searchsorted(starts, xi, side="right") - 1, 0, len(starts) - 1)
        for k in np.unique(which):
            # a zero-length piece is a point: its own station's outboard side
            sel = which == k
            h, a, g = self._pieces[k]
            x = np.clip(xi[sel] - starts[k], 0.0, h)
            b = _basis(x[None, :], a[:, None], g[:, None], h)          # (4 deriv, 4 fn, modes, n)
            out[:, sel] = np.einsum("mf,fmn->mn", self._coef[k], b[derivative])
        return out / L**derivative

    def tip(self):
        """``(Psi_i(L), Psi_i'(L))`` arrays (modes,), the slope the payload's."""
        L = self.rig.L
        return self(L)[:, 0], self(L, 1)[:, 0]


def layout_mode_shapes(rig: Rig, modes: int = 6, layout: LinkLayout | None = None) -> SegmentedModeShapes:
    """Frequencies and mass-normalised shapes of the first ``modes`` modes of the segmented link.

    Each shape is the null vector of the global matrix (:func:`_layout_entries`, rows scaled to
    unit norm, smallest right singular vector) at the exact root, written back into each piece's
    bounded basis."""
    if layout is None:
        layout = layout_of(rig)
    lam = np.array(layout_eigenvalues_scalar(rig, modes, layout))
    *groups, omega_scale = scalar_groups(rig)
    p, Kt, kh, Mp, Gamma, eps = groups
    c1, c2 = _hub_weights(kh)
    h, f, r, M, G, c, S = pieces_of(layout, rig.EI, rig.rho)
    P = len(h)
    starts = tuple(np.concatenate([[0.0], np.cumsum(h)[:-1]]).tolist())
    coef = [np.zeros((modes, 4)) for _ in range(P)]
    waves = [[None] * modes for _ in range(P)]
    for i, x in enumerate(lam.tolist()):
        entries, N = _layout_entries(x, p, Kt, c1, c2, Mp, Gamma, eps, h, f, r, M, G, c, S, math)
        A = np.zeros((N, N))
        for (row, col), v in entries.items():
            A[row, col] = v
        A /= np.linalg.norm(A, axis=1, keepdims=True)
        v = np.linalg.svd(A)[2][-1]
        lam4 = x**4
        for k in range(P):
            a, g = _wave(lam4 * r[k] / f[k], p / f[k], math)
            waves[k][i] = (a, g)
            if k == 0:       # the root pair phi1 = 2E u1 - a u4, phi2 = q u1 + c2 a (u2 - u3)
                E2 = 2.0 * math.exp(-g * h[0])
                q = -(c1 * f[0] * (a * a + g * g) + c2 * g)
                coef[0][i] = v[0] * np.array([E2, 0.0, 0.0, -a]) + v[1] * np.array([q, c2 * a, -c2 * a, 0.0])
            else:
                coef[k][i] = v[2 + 4 * (k - 1): 6 + 4 * (k - 1)]
    pieces = tuple((h[k], np.array([w[0] for w in waves[k]]), np.array([w[1] for w in waves[k]])) for k in range(P))
    shapes = SegmentedModeShapes(rig=rig, lam=lam, omega=lam**2 * omega_scale, _starts=starts, _pieces=pieces,
                                 _coef=tuple(coef))
    # mass normalisation: Gauss-Legendre panels finer than a half-wave on every piece
    L = rig.L
    xg, wg = np.polynomial.legendre.leggauss(24)
    mass = np.zeros(modes)
    for k in range(P):
        if h[k] <= 0:
            continue
        hk, a, g = pieces[k]
        panels = int(np.ceil(float(np.max(a)) * hk / np.pi)) + 2
        edges = np.linspace(0.0, hk, panels + 1)
        x = (0.5 * (edges[1:, None] - edges[:-1, None]) * (xg + 1) + edges[:-1, None]).ravel()
        w = (0.5 * (edges[1:, None] - edges[:-1, None]) * wg).ravel()
        psi = np.einsum("mf,fmn->mn", coef[k], _basis(x[None, :], a[:, None], g[:, None], hk)[0])
        mass += r[k] * rig.rho * L * (psi**2 @ w)
    for j, st_xi in enumerate(starts[1:]):
        k = j + 1                                  # the outboard piece of junction j
        hk, a, g = pieces[k]
        b = _basis(np.zeros(1)[None, :], a[:, None], g[:, None], hk)
        v0 = np.einsum("mf,fmn->m", coef[k], b[0])
        v1 = np.einsum("mf,fmn->m", coef[k], b[1]) / L
        mass += M[j] * rig.rho * L * v0**2 + G[j] * rig.rho * L**3 * v1**2
    tip_v, tip_r = shapes.tip()
    mass += rig.mp * (tip_v + rig.e * tip_r) ** 2 + rig.Jp * tip_r**2
    peak = np.max(np.abs(shapes(np.linspace(0.0, L, 64))), axis=1)
    sign = np.where(np.abs(tip_v) > 1e-9 * peak, np.sign(tip_v), np.sign(tip_r))
    scale = sign / np.sqrt(mass)
    return SegmentedModeShapes(rig=rig, lam=lam, omega=shapes.omega, _starts=starts, _pieces=pieces,
                               _coef=tuple(cf * scale[:, None] for cf in coef))
