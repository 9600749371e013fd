r"""The Wittrick-Williams count of the link's natural frequencies below a given ``lam`` (Eq. 35's roots counted).

The link is cut into equal sub-elements short enough that none has a clamped-clamped eigenvalue
below ``lam`` (so every J_m = 0); the count is then the number of negative pivots of the assembled
dynamic stiffness (Sylvester's law of inertia), with the hub spring at the root and the payload and
cable terms at the tip. Each sub-element's dynamic stiffness is ``F B^-1`` of the beam-column basis
of :mod:`solver.beam_column`, one elimination for floats (one point) and arrays (many): a count at one
point and a count at many run the same code. :mod:`solver.frequency_equation` proves its brackets with it and
:mod:`solver.segmented` reuses its sub-element stiffness and bounds.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import SolverError
from .beam_column import Groups, _basis_table, beam_column_wavenumbers, tip_block

__all__ = ["eigen_count", "P_CLAMPED_PINNED"]

_EPS = float(np.finfo(float).eps)     # a Python float: numpy scalars would slow the scalar paths down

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
    """Dynamic stiffness ``F B^-1`` of sub-elements (:func:`_element_stiffness_of`; ``lam``, ``p``, ``h``
    broadcast) as an array ``shape + (4, 4)``."""
    lam, p, h = np.broadcast_arrays(np.asarray(lam, float), np.asarray(p, float), np.asarray(h, float))
    K = _element_stiffness_points(lam.ravel(), p.ravel(), h.ravel())
    return np.moveaxis(np.array(K), (0, 1), (-2, -1)).reshape(lam.shape + (4, 4))


#: below this many points the array path's ~150 numpy calls cost more than the float path point by point
#: (0.2-0.35 ms for 1-100 points against 0.02-0.03 ms per point; docs/performance.md)
_FEW_POINTS = 10


def _element_stiffness_points(lam, p, h):
    """:func:`_element_stiffness_of` of 1-d arrays ``lam``, ``p`` (``h`` broadcast) as nested lists of arrays;
    a few points go through the same function in floats, one by one."""
    if lam.size > _FEW_POINTS:
        return _element_stiffness_of(lam, p, h, np)
    each = [_element_stiffness_of(x, q, y, math)
            for x, q, y in zip(lam.tolist(), p.tolist(), np.broadcast_to(h, lam.shape).tolist())]
    return [[np.array([K[i][j] for K in each], float) for j in range(4)] for i in range(4)]


def _element_stiffness_scalar(lam, p, h):
    """:func:`_element_stiffness_of` of one point in plain floats (nested lists)."""
    return _element_stiffness_of(lam, p, h, math)


def _element_stiffness_of(lam, p, h, xp):
    """:func:`_element_stiffness_eliminated`, with a pivot of exactly 0 on the float path (every digit lost: an
    extreme ratio of parameters, as the API's fuzzing finds) said as a SolverError, not a ZeroDivisionError."""
    try:
        return _element_stiffness_eliminated(lam, p, h, xp)
    except ZeroDivisionError:
        raise SolverError("params", "the frequency equation cannot be solved to full precision for these values "
                                    "(the count's sub-element lost every digit: an extreme ratio of parameters)") from None


def _element_stiffness_eliminated(lam, p, h, xp):
    """Dynamic stiffness (4x4, DOFs psi(0), psi'(0), psi(h), psi'(h)) of a sub-element of length ``h``: ``F B^-1``
    of the basis' displacement rows ``B`` and end-force rows ``F`` (:func:`_element_rows`), as nested lists of
    floats (``xp = math``, one point) or of arrays (``xp = numpy``, 1-d ``lam``, ``p`` of one shape).

    One transcription for both: ``B^T X = F^T`` solved by Gaussian elimination with partial pivoting, written
    out (no lambdas, generators or sum(): the scalar path is call-bound); floats and arrays differ only in
    how a row is stored (a list; one array over the points) and how the pivot row is found and swapped
    (per point for arrays, :func:`_swap_pivot_rows`).
    """
    a, g = beam_column_wavenumbers(lam * lam * lam * lam, p, xp)
    B, F = _element_rows(_basis_table(0.0, a, g, h, xp), _basis_table(h, a, g, h, xp), p)
    B0, B1, B2, B3 = B
    F0, F1, F2, F3 = F
    M = [[B0[i], B1[i], B2[i], B3[i], F0[i], F1[i], F2[i], F3[i]] for i in range(4)]
    floats = xp is math
    if not floats:
        M = np.array(M)                  # (row, column, point): a row operation is one array operation
    for col in range(3):                 # (the last row has nothing below it)
        if floats:                       # partial pivoting, the first of equals (:func:`_swap_pivot_rows`)
            piv, best = col, abs(M[col][col])
            for r in range(col + 1, 4):
                v = abs(M[r][col])
                if v > best:
                    piv, best = r, v
            M[col], M[piv] = M[piv], M[col]
        else:
            _swap_pivot_rows(M, col)
        prow = M[col]
        pivot = prow[col]
        for r in range(col + 1, 4):
            row = M[r]
            f = row[col] / pivot
            if floats:                   # (columns left of col are never read again)
                if f:
                    M[r] = [x - f * y for x, y in zip(row, prow)]
            elif np.any(f):
                M[r] = row - f * prow
    (m00, m01, m02, m03, r04, r05, r06, r07), (_, d1, m12, m13, r14, r15, r16, r17), \
        (_, _, d2, m23, r24, r25, r26, r27), (_, _, _, d3, r34, r35, r36, r37) = M
    x3 = [r34 / d3, r35 / d3, r36 / d3, r37 / d3]
    x2 = [(r - m23 * y3) / d2 for r, y3 in zip((r24, r25, r26, r27), x3)]
    x1 = [(r - (m12 * y2 + m13 * y3)) / d1 for r, y2, y3 in zip((r14, r15, r16, r17), x2, x3)]
    x0 = [(r - (m01 * y1 + m02 * y2 + m03 * y3)) / m00 for r, y1, y2, y3 in zip((r04, r05, r06, r07), x1, x2, x3)]
    k01, k02, k03 = 0.5 * (x0[1] + x1[0]), 0.5 * (x0[2] + x2[0]), 0.5 * (x0[3] + x3[0])
    k12, k13, k23 = 0.5 * (x1[2] + x2[1]), 0.5 * (x1[3] + x3[1]), 0.5 * (x2[3] + x3[2])
    return [[x0[0], k01, k02, k03], [k01, x1[1], k12, k13], [k02, k12, x2[2], k23], [k03, k13, k23, x3[3]]]


def _swap_pivot_rows(M, col: int):
    """Partial pivoting of an array ``M`` (row, column, point), per point: swap into row ``col`` the row
    ``>= col`` of the largest ``|M[r][col]|``, the first of equals (as the float path's loop beside it)."""
    piv = col + np.argmax(np.abs(M[col:, col]), axis=0)      # argmax: the first of equals
    if np.any(piv != col):
        points = np.arange(M.shape[2])
        pivot_rows = M[piv, :, points].T
        M[piv, :, points] = M[col].T
        M[col] = pivot_rows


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
    Ke = _element_stiffness_points(lam, Gb.p, 1.0 / n_sub)
    count = _eliminate(Ke, Gb.kh, _tip_block(lam, Gb.Kt, Gb.Mp, Gb.Gamma, Gb.eps), n_sub)
    return np.asarray(count).reshape(shape)


_COUNT_FIELDS = ("p", "Kt", "kh", "Mp", "Gamma", "eps")


def _sub_elements(lam_max: float, p_max: float) -> int:
    return int(max(1, math.ceil(lam_max / _LAM_H_MAX), math.ceil(math.sqrt(p_max / _P_H2_MAX))))


def _tip_block(lam, Kt, Mp, Gamma, eps):
    """The payload and cable terms on (psi(1), psi'(1)) of the dynamic stiffness (:func:`tip_block`)."""
    return tip_block(lam**4, Kt, Mp, Gamma, eps)


def _count_point(lam: float, p: float, Kt: float, kh: float, Mp: float, Gamma: float, eps: float) -> int:
    """:func:`eigen_count` of one configuration at one point, in plain floats: the same sub-element stiffness
    (:func:`_element_stiffness_of`) and elimination (:func:`_eliminate`) as the array path."""
    n_sub = _sub_elements(lam, p)
    Ke = _element_stiffness_of(lam, p, 1.0 / n_sub, math)
    return _eliminate(Ke, kh, _tip_block(lam, Kt, Mp, Gamma, eps), n_sub)


def _eliminate(Ke, kh, tip, n_sub):
    """Negative pivots of the assembled matrix (floats or arrays, see eigen_count)."""
    (A11, A12, b11, b12), (_, A22, b21, b22), (_, _, C11, C12), (_, _, _, C22) = Ke
    if isinstance(kh, float):
        clamped = math.isinf(kh)
        s0 = A22 + (0.0 if clamped else kh)
        count = 0 if clamped else int(s0 < 0)
        s0_inv = 0.0 if clamped else 1.0 / _nonzero(s0)
    else:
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
