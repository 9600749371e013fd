"""Poles by the matrix pencil on a Hankel matrix, the stabilisation diagram, and the poles stable at low orders."""
from __future__ import annotations

import math

import numpy as np

from .constants import HANKEL_COLUMNS, LOW_ORDER, MAX_ZETA, ORDER_FACTOR, STABLE_RUN


def _hankel_svd(y, cols):
    N = y.size
    Lp = int(min(max(cols, 4), max(N // 5, 4)))
    rows = N - Lp
    # right singular vectors from the Gram matrix: far cheaper than the SVD of H
    # LAPACK's MRRR driver: on a shared 2-core machine the default divide-and-conquer one is 10x slower
    from scipy.linalg import eigh as scipy_eigh   # scipy imported when used: a fast command line

    w, V = scipy_eigh(_hankel_gram(y, rows, Lp + 1), driver="evr")
    order = np.argsort(w)[::-1]
    s = np.sqrt(np.maximum(w[order], 0.0))
    return s, V[:, order].T


def _hankel_gram(y, rows, m):
    r"""``H^T H`` of the Hankel matrix ``H[k, j] = y[k + j]`` (``k < rows``, ``j < m``) in O(N log N + m^2).

    The first row is a correlation (by FFT), :math:`G_{0d} = \sum_{k<R} y_k y_{k+d}`;
    down each diagonal :math:`G_{i+1,j+1} = G_{ij} + y_{R+i} y_{R+j} - y_i y_j`.
    """
    N = y.size
    nfft = 1 << int(math.ceil(math.log2(N + m)))
    r = np.fft.irfft(np.conj(np.fft.rfft(y[:rows], nfft)) * np.fft.rfft(y, nfft), nfft)[:m]
    G = np.empty((m, m))
    for d in range(m):
        q = np.arange(m - 1 - d)
        inc = y[rows + q] * y[rows + q + d] - y[q] * y[q + d]
        diag = r[d] + np.concatenate([[0.0], np.cumsum(inc)])
        i = np.arange(m - d)
        G[i, i + d] = diag
        G[i + d, i] = diag
    return G


def _poles_of(Vh, order):
    V = Vh[:order].conj().T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    return z


def matrix_pencil(y, fs, *, order: int | None = None, cols: int = HANKEL_COLUMNS, max_order: int = 40,
                  stabilise: bool = True, diagram: bool = False):
    """Continuous poles ``s`` (Im > 0, decaying) of ``y`` and the model order used.

    With ``order=None`` the order is chosen from the singular values (noise
    floor) and only poles stable across ``order, order + 2, order + 4`` are kept.
    With ``diagram`` a third value is returned: the stabilisation diagram, per
    order ``2, 4, ... max(order + 8, 24)`` (at most ``max_order``) the poles'
    ``frequency_hz`` and ``damping_ratio`` and ``stable`` (a pole of the order
    before within 0.5 % in frequency and 20 % in damping).
    """
    y = np.asarray(y, float)
    y = y - y.mean()
    s, Vh = _hankel_svd(y, cols)
    if order is None:
        floor = float(np.median(s[len(s) // 2:]))
        order = int(np.count_nonzero(s > ORDER_FACTOR * floor))
        order = max(2, min(order, max_order))
    order = min(order, Vh.shape[0] - 1)

    def continuous(M):
        z = _poles_of(Vh, min(M, Vh.shape[0] - 1))
        z = z[np.abs(z) > 1e-12]
        sp = np.log(z.astype(complex)) * fs
        keep = (sp.imag > 2 * math.pi * fs / max(y.size, 1) * 0.5) & (sp.imag < 0.95 * math.pi * fs)
        sp = sp[keep]
        wn = np.abs(sp)
        zeta = -sp.real / wn
        return sp[(zeta > -0.01) & (zeta < MAX_ZETA)]

    base = continuous(order)
    if diagram:
        rows, prev = [], None
        for M in range(2, min(max(order + 8, 24), max_order, Vh.shape[0] - 1) + 1, 2):
            sp = continuous(M)
            sp = sp[np.argsort(sp.imag)]
            fr = np.abs(sp) / (2 * math.pi)
            zz = -sp.real / np.maximum(np.abs(sp), 1e-300)
            st = []
            for fk, zk in zip(fr, zz):
                ok = prev is not None and prev[0].size > 0 and bool(np.any(
                    (np.abs(prev[0] - fk) < 0.005 * fk) & (np.abs(prev[1] - zk) < 0.2 * np.maximum(abs(zk), 1e-4))))
                st.append(ok)
            rows.append({"order": M, "frequency_hz": fr.tolist(), "damping_ratio": zz.tolist(), "stable": st})
            prev = (fr, zz)
        diag_rows = tuple(rows)
    if not stabilise:
        return (base, order, diag_rows) if diagram else (base, order)
    others = [continuous(order + 2), continuous(order + 4)]
    stable = []
    for p in base:
        f = abs(p.imag)
        ok = all(o.size and np.min(np.abs(o.imag - p.imag)) < 0.005 * f for o in others)
        if ok:
            stable.append(p)
    if diagram:
        return np.array(stable, dtype=complex), order, diag_rows
    return np.array(stable, dtype=complex), order


# --------------------------------------------------------------------------
# nonlinear least squares


def _low_order_poles(poles, stab, fmin, fmax):
    """``poles`` with the poles stable over :data:`STABLE_RUN` successive orders of the diagram added.

    The order+2/+4 test at the chosen order can drop a pole that the
    stabilisation diagram shows stable at every lower order (a dominant mode
    whose model needs more poles at high orders: a frequency moving with the
    amplitude, a second tap): a track of poles within 0.5 % in frequency and
    20 % in damping over :data:`STABLE_RUN` successive orders, starting at
    :data:`LOW_ORDER` or below, that no pole of
    ``poles`` is within 0.5 % of joins them, at its highest order's value.
    """
    run: dict = {}       # pole of the last order -> (successive orders it was stable over, first order)
    found = []
    for row in stab:
        new_run = {}
        for fk, zk, ok in zip(row["frequency_hz"], row["damping_ratio"], row["stable"]):
            prev = [r for (f0, _), r in run.items() if abs(f0 - fk) < 0.005 * fk] if ok else []
            best = max(prev) if prev else (0, row["order"])
            new_run[(fk, zk)] = (best[0] + 1, best[1])
        run = new_run
        # a track from the low orders (the strongest components); noise poles stabilise only at high ones
        found.extend((f, z) for (f, z), (r, first) in run.items() if r >= STABLE_RUN and first <= LOW_ORDER)
    out = list(poles)
    for f, z in sorted(found, key=lambda fz: -fz[0]):
        if not fmin <= f <= fmax or not 0 <= z < MAX_ZETA:
            continue
        if any(abs(abs(p) / (2 * math.pi) - f) < 0.005 * f for p in out):
            continue
        wn = 2 * math.pi * f
        out.append(complex(-z * wn, wn * math.sqrt(1 - z * z)))
    out = np.array(out, dtype=complex)
    return out[np.argsort(np.abs(out.imag))]
