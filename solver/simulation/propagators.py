"""Propagators of one regime in real coordinates: the fast integrator's fused steps and the dense output.

The state z = (q, q') is real; every propagator below is ``V f(lam) V^-1`` taken real (:mod:`.regimes`).
A step's state vector X (length m = 3n + 7) is ``[z (2n) | F (n) | 1 | y | y' | d (4)]``: the remainder
F (generalised force beyond the linear part: cables, compression, theta'^2 terms) at the point it was
last evaluated, the tip deflection and rate there (the switching functions' values), and the step's
forcing Taylor coefficients d = (theta'', ..., its third derivative).

ETD2RK (Cox and Matthews 2002) over a step tau from z with remainder F and its slope s::

    z(tau) = Phi(tau) z + B0(tau) F + B1(tau) s + sum_j d_j B_(j)(tau) (-b),
    Phi = V e^(tau lam) V^-1,  B_j(tau) = Re V tau^(j+1) phi_(j+1)(tau lam) W_n,

the predictor with s = 0, the corrector with ``s = (F(z_a) - F)/tau``; P(EC) on regular steps: the
remainder at the predictor's end stands for the step's end (O(h^3) a step, second order overall).
"""
from __future__ import annotations

import numpy as np

from .phi import SERIES, phis
from .products import remember


class RealPropagators:
    """The real-coordinate maps of one regime (:class:`.regimes.Regime`), kept once computed.

    ``ev``: the rows [z, y, y', G q, Sc q] of z; ``const``: the rows a (from X's 1) and F (copied);
    ``Vt = ev V``; ``VW``: X -> eta, W_n F, d_j wb; ``Vte = [Vt; MG; MS]``; ``VT_split``: ``Re(w V^T)`` as
    the real product ``w.view(float) @ VT_split``. ``pec_cache`` and ``dense``: caches of the step
    matrices and dense-output kernels by step length and offsets.
    """

    def __init__(self, reg):
        model = self.model = reg.model
        self.reg = reg
        n = self.n = model.n
        m = self.m = 3 * n + 7
        Sc = model.spin_matrix
        ev = np.zeros((4 * n + 2, 2 * n))            # rows: z, y, y', G q, Sc q
        ev[:2 * n] = np.eye(2 * n)
        ev[2 * n, :n] = model.a
        ev[2 * n + 1, n:] = model.a
        ev[2 * n + 2:3 * n + 2, :n] = model.G
        ev[3 * n + 2:, :n] = Sc
        const = np.zeros((2 * n, m))                 # rows: a (from the 1), F (copied)
        const[:n, 3 * n] = model.a
        const[n:, 2 * n:3 * n] = np.eye(n)
        Vt = ev @ reg.V                                           # (4n+2, 2n): the rows of each eigenvector
        self.ev, self.const, self.Vt = ev, const, Vt
        self.pec_cache, self.dense = {}, {}
        self.lam_min = float(np.min(np.abs(reg.lam)))
        # general steps in the eigenbasis: X -> eta, W_n F, d_j wb; eta -> rows of ev, then MG eta, MS eta
        VW = np.zeros((6, 2 * n, m), dtype=complex)
        VW[0, :, :2 * n] = reg.Vinv
        VW[1, :, 2 * n:3 * n] = reg.Wn
        for j in range(4):
            VW[2 + j, :, 3 * n + 3 + j] = reg.wb
        self.VW = VW.reshape(12 * n, m)
        self.Vte = np.ascontiguousarray(np.vstack([Vt, reg.MG, reg.MS]))
        # Re(w @ V^T) = w.view(float) @ VT_split for complex rows w (re, im interleaved)
        vs = np.empty((4 * n, 2 * n))
        vs[0::2] = reg.V.T.real
        vs[1::2] = -reg.V.T.imag
        self.VT_split = vs
        self._kink_Ti = None

    def kink_transfer(self):
        """``Re sum_k Q1_k Vt_k Wn_k^T`` as one real product: (2 (2n), (4n+2) n), or None above 16 modes.

        The rows (Re, -Im) of each rank-one term, interleaved as the (re, im) pairs of Q1 viewed as
        floats; independent of the step (its size grows as n^3, hence the limit).
        """
        n = self.n
        if n > 16:
            return None
        Ti = self._kink_Ti
        if Ti is None:
            reg, r4, n2 = self.reg, 4 * n + 2, 2 * n
            T = (self.Vte[:r4].T[:, :, None] * reg.Wn[:, None, :]).reshape(n2, r4 * n)
            Ti = np.empty((2 * n2, r4 * n))
            Ti[0::2], Ti[1::2] = T.real, -T.imag
            self._kink_Ti = Ti
        return Ti

    def _step_propagators(self, h, prefetch=()):
        P = self.pec_cache.get(("P", h))
        if P is None:
            # with the steps the default step choice will ask for (h and 2 h) in one go
            taus = [h] + [t for t in prefetch if t != h and ("P", t) not in self.pec_cache]
            ptop, pb = self.propagators(taus)
            for i, t in enumerate(taus):
                self.pec_cache[("P", t)] = (ptop[i:i + 1], pb[i:i + 1])
            P = self.pec_cache[("P", h)]
        return P

    def kink(self, h, prefetch=()):
        """Rows [z, y, y', G q, Sc q] of ``Phi(h) z + B0(h) F`` and of ``B1(h) F`` acting on X (2 (4n+2), m)."""
        K = self.pec_cache.get(("kink", h))
        if K is None:
            n, m = self.n, self.m
            ptop, pb = self._step_propagators(h, prefetch)
            K = np.zeros((2, 4 * n + 2, m))
            K[0] = ptop[0, :4 * n + 2]
            K[0, :, 3 * n + 3:] = 0.0
            K[1, :, 2 * n:3 * n] = pb[0, :4 * n + 2]
            K = self.pec_cache[("kink", h)] = np.ascontiguousarray(K.reshape(2 * (4 * n + 2), m))
        return K

    def step_consts(self, taus, *, forcing=True, stacked=False):
        """For each tau: (f, Q1) of a general step: f = [exp, Q0] (+ [Q0, Q1, Q2, Q3] with the forcing).

        The phi functions by the forward recurrence from expm1 (their series where
        lam tau is 0 or nearly): its errors in Q_j = tau^(j+1) phi_(j+1) are absolute,
        eps tau/|lam|^j, negligible against the terms they multiply.
        """
        nt = len(taus)
        tc = np.array(taus, float).reshape(nt, 1)
        x = self.reg.lam * tc
        Q = np.empty((5, nt, x.shape[1]), dtype=complex)
        lm = self.lam_min
        if isinstance(taus, np.ndarray):
            tiny = np.flatnonzero(taus * lm <= 1e-6)
        else:
            tiny = [i for i, t in enumerate(taus) if not t * lm > 1e-6]
        xs = x
        if len(tiny):
            xs = x.copy()
            xs[tiny] = 1.0
        Q[0] = np.exp(x)
        p = np.expm1(xs) / xs
        tp = tc
        Q[1] = tp * p
        for j in range(1, 4 if forcing else 2):
            p = (p - SERIES[j]) / xs
            tp = tp * tc
            Q[j + 1] = tp * p
        if len(tiny):                     # lam tau = 0 or nearly: the series
            ph = phis(x[tiny])
            for j in range(4):
                Q[j + 1, tiny] = tc[tiny] ** (j + 1) * ph[j + 1]
        if stacked:
            if not forcing:
                Q[3:] = 0.0
            return Q
        if forcing:
            f = Q[[0, 1, 1, 2, 3, 4]].transpose(1, 0, 2)
        else:
            f = Q[:2].transpose(1, 0, 2)
        return [(np.ascontiguousarray(f[i]), Q[2, i]) for i in range(nt)]

    def propagators(self, taus, *, forcing=True):
        """For each step length tau: ``(Ptop, Pb)`` (arrays (len, 6n+2, m), (len, 5n+2, n)).

        ``Ptop @ X`` = [z_a, y_a, y'_a, G q_a, Sc q_a, a, F]: the predictor state
        ``z_a = Phi z + B0 F + sum_j d_j B_(j) (-b)`` and its evaluation rows, the
        vector a and the remainder F carried in X; ``Pb`` = the same rows of ``B1``
        (zero for the last two blocks). Each block is ``Re Vt f(tau lam) W`` with the
        phi functions from their series where |x| < 0.6 (:func:`.phi.phis`). For the
        regular step, the kink rows and the dense output (computed once, kept).
        """
        n, m = self.n, self.m
        nt = len(taus)
        tc = np.array(taus, float).reshape(nt, 1)
        ph = phis(self.reg.lam * tc)
        E = ph[0]
        Q = [tc ** (j + 1) * ph[j + 1] for j in range(4)]
        Vt = self.Vt
        R4 = 4 * n + 2
        ptop = np.zeros((nt, 6 * n + 2, m))
        ptop[:, :R4, :2 * n] = (np.matmul(Vt[None] * E[:, None, :], self.reg.Vinv)).real
        ptop[:, :R4, 2 * n:3 * n] = (np.matmul(Vt[None] * Q[0][:, None, :], self.reg.Wn)).real
        if forcing:
            Qd = np.stack(Q, axis=2) * self.reg.wb[None, :, None]                    # (len, 2n, 4)
            ptop[:, :R4, 3 * n + 3:] = np.matmul(Vt[None], Qd).real
        ptop[:, R4:] = self.const
        pb = np.zeros((nt, 5 * n + 2, n))
        pb[:, :R4] = (np.matmul(Vt[None] * Q[1][:, None, :], self.reg.Wn)).real
        return ptop, pb

    def pec(self, h, prefetch=()):
        """Fused regular step of length h (P(EC) ETD2RK): ``X_new = (1, alpha, beta, gamma) @ (M @ X).reshape(4, m)``.

        The blocks of M: A (coefficient 1) gives ``z_a - B1 F/h``, the 1, and the
        predictor's y, y' (in the slots of X that the next step reads); alpha, beta,
        gamma (the remainder's scalars at the predictor: cable force beyond linear,
        compression, theta'^2) multiply ``a``, ``G q_a``, ``Sc q_a`` into F and, through
        ``B1/h``, into z. The d columns carry the forcing's Taylor coefficients.
        """
        M = self.pec_cache.get(h)
        if M is not None:
            return M
        n, m = self.n, self.m
        ptop, pb = self._step_propagators(h, prefetch)
        ptop, pb = ptop[0], pb[0]
        za = ptop[:2 * n]
        B1 = pb[:2 * n]
        gz, sz = ptop[2 * n + 2:3 * n + 2], ptop[3 * n + 2:4 * n + 2]
        M = np.zeros((4, m, m))
        M[0, :2 * n] = za
        M[0, :2 * n, 2 * n:3 * n] -= B1 / h
        M[0, 3 * n, 3 * n] = 1.0
        M[0, 3 * n + 1:3 * n + 3] = ptop[2 * n:2 * n + 2]
        M[1, :2 * n, 3 * n] = B1 @ self.model.a / h
        M[1, 2 * n:3 * n, 3 * n] = self.model.a
        M[2, :2 * n] = B1 @ gz / h
        M[2, 2 * n:3 * n] = gz
        M[3, :2 * n] = B1 @ sz / h
        M[3, 2 * n:3 * n] = sz
        M = np.ascontiguousarray(M.reshape(4 * m, m))
        self.pec_cache[h] = M
        return M

    def dense_kernel(self, offsets):
        """``[Za(s) | B1(s)]`` over the offsets s, split: (K, Kd) with ``z(s) = [z, F, slope] @ K + d @ Kd``.

        K: (4n, len(s) * 2n), the rows of z, F (the remainder carried in X) and the
        remainder's slope; Kd: (4, len(s) * 2n), the forcing's Taylor coefficients.
        """
        key = np.asarray(offsets, float).tobytes()
        K = self.dense.get(key)
        if K is not None:
            return K
        n = self.n
        ptop, pb = self.propagators(offsets)
        K = np.concatenate([ptop[:, :2 * n, :3 * n], pb[:, :2 * n], ptop[:, :2 * n, 3 * n + 3:]], axis=2)  # (u, 2n, 4n + 4)
        K = K.transpose(2, 0, 1).reshape(4 * n + 4, len(offsets) * 2 * n)
        K = (np.ascontiguousarray(K[:4 * n]), np.ascontiguousarray(K[4 * n:]))
        return remember(self.dense, key, K)

