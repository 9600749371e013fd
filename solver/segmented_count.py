"""The Wittrick-Williams count of a segmented link across its junctions (:mod:`solver.segmented`'s
docstring, "Counting"): the number of natural frequencies below a given one.

Split from :mod:`solver.segmented` (issue 22, item 4), which re-exports every name.
"""
from __future__ import annotations

import math

import numpy as np

from .frequency_equation import _LAM_H_MAX, _P_H2_MAX, _element_stiffness, _element_stiffness_scalar
from .segmented_layout import _H_MIN, LayoutGroups

__all__ = ["layout_count"]


def _count_entries(lam, p, Kt, kh, Mp, Gamma, eps, h, f, r, M, G, c, S, structure, element_stiffness):
    """The assembled dynamic stiffness of the count as entries ``[(i, j, value)]`` and its size.

    One transcription for floats (one point) and arrays (many): values are floats or arrays,
    ``element_stiffness(lam, p, h)`` the matching sub-element matrix of
    :mod:`solver.frequency_equation` (nested lists or an array ``(..., 4, 4)``). ``structure`` is
    ``(clamped hub, hinge per junction, short per piece, sub-elements per piece)``.
    """
    clamped, hinges, shorts, n_subs = structure
    lam4 = lam * lam * lam * lam
    entries = []
    n_dof = 0
    v = t = None                        # psi(0) = 0; psi'(0) = 0 too when the hub is clamped
    if not clamped:
        t, n_dof = 0, 1
        entries.append((t, t, kh))
    for k in range(len(h)):
        if k > 0:
            j = k - 1
            if v is not None:
                entries.append((v, v, S[j] - lam4 * M[j]))
            if hinges[j]:               # two slope DOFs joined by the hinge's spring k L/EI = 1/c
                kk = 1.0 / c[j]
                t_new, n_dof = n_dof, n_dof + 1
                if t is not None:
                    entries += [(t, t, kk), (t, t_new, -kk), (t_new, t, -kk)]
                entries.append((t_new, t_new, kk))
                t = t_new
            if t is not None:
                entries.append((t, t, -lam4 * G[j]))
        if shorts[k]:
            continue
        n_sub = n_subs[k]
        Ke = element_stiffness(lam * (r[k] / f[k]) ** 0.25, p / f[k], h[k] / n_sub)
        for _ in range(n_sub):
            v2, t2, n_dof = n_dof, n_dof + 1, n_dof + 2
            ends = (v, t, v2, t2)
            for ia, da in enumerate(ends):
                if da is not None:
                    for ib, db in enumerate(ends):
                        if db is not None:
                            entries.append((da, db, f[k] * Ke[ia][ib]))
            v, t = v2, t2
    entries += [(v, v, Kt - lam4 * Mp), (v, t, -lam4 * Mp * eps), (t, v, -lam4 * Mp * eps),
                (t, t, -lam4 * (Mp * eps * eps + Gamma))]
    return entries, n_dof


def _n_sub(lam_k_h, p_k_h2) -> int:
    """Sub-elements of a piece: each with ``lam_k h < _LAM_H_MAX`` and ``p_k h^2 <= _P_H2_MAX`` (J_m = 0)."""
    return int(max(1, math.ceil(lam_k_h / _LAM_H_MAX), math.ceil(math.sqrt(max(p_k_h2, 0.0) / _P_H2_MAX))))


def _count_one(lam: float, groups, pieces) -> int:
    """:func:`layout_count` of one configuration at one point: the assembly in plain floats with the
    sub-element matrices of :func:`_element_stiffness_scalar`, one symmetric eigenvalue call."""
    p, Kt, kh, Mp, Gamma, eps = groups
    h, f, r, M, G, c, S = pieces
    n_subs = [_n_sub(lam * (rk / fk) ** 0.25 * hk, p / fk * hk * hk) for hk, fk, rk in zip(h, f, r)]
    structure = (math.isinf(kh), tuple(x > 0 for x in c), tuple(x < _H_MIN for x in h), n_subs)
    entries, n_dof = _count_entries(lam, p, Kt, kh, Mp, Gamma, eps, h, f, r, M, G, c, S, structure,
                                    _element_stiffness_scalar)
    K = [[0.0] * n_dof for _ in range(n_dof)]
    for i, j, val in entries:
        K[i][j] += val
    return int(np.count_nonzero(np.linalg.eigvalsh(np.array(K)) < 0))


def layout_count(lam, LG: LayoutGroups) -> np.ndarray:
    """Number of natural frequencies strictly below ``lam`` (module docstring), per configuration.

    ``lam`` broadcasts with ``LG`` (1-D). All configurations must share the piece structure of
    :func:`layout_groups` (the same hinges, short pieces and hub clamping). The count is the
    number of negative eigenvalues of the assembled dynamic stiffness (:func:`_count_entries`;
    every sub-element's clamped-clamped count is 0)."""
    n = LG.size
    B = LG.base
    base = [np.asarray(getattr(B, name), float).reshape(n) for name in ("p", "Kt", "kh", "Mp", "Gamma", "eps")]
    h, f, r, M, G, c, S = (np.asarray(getattr(LG, name), float).reshape(n, -1)
                           for name in ("h", "f", "r", "M", "G", "c", "S"))
    clamped = np.isinf(base[2])
    hinges = c > 0
    shorts = h < _H_MIN
    if not ((clamped == clamped[0]).all() and (hinges == hinges[0]).all() and (shorts == shorts[0]).all()):
        raise ValueError("layout_count: configurations of different structure in one batch (use layout_groups)")
    lam = np.broadcast_to(np.asarray(lam, float), (n,))
    p = base[0]
    scale = (r / f) ** 0.25
    if n == 1:                          # one point: plain floats
        return np.array([_count_one(float(lam[0]), [float(x[0]) for x in base],
                                    [[float(x) for x in arr[0]] for arr in (h, f, r, M, G, c, S)])])
    n_subs = [_n_sub(float(np.max(lam * scale[:, k] * h[:, k])), float(np.max(p / f[:, k] * h[:, k] ** 2)))
              for k in range(h.shape[1])]
    structure = (bool(clamped[0]), tuple(hinges[0]), tuple(shorts[0]), n_subs)
    element = lambda lam_k, p_k, h_k: np.moveaxis(_element_stiffness(lam_k, p_k, h_k), (-2, -1), (0, 1))
    entries, n_dof = _count_entries(lam, *base, *(list(x.T) for x in (h, f, r, M, G, c, S)), structure, element)
    K = np.zeros((n, n_dof, n_dof))
    for i, j, val in entries:
        K[:, i, j] += val
    return np.count_nonzero(np.linalg.eigvalsh(K) < 0, axis=-1)


