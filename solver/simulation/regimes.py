"""Regimes: the linear part of the motion for each number of taut cables, in its eigenbasis.

Each taut cable adds the same Hessian at q = 0 (:meth:`.model.ModalModel.cable_hessian`), so the
linear part depends only on how many cables are taut (a *regime*, 0, 1 or 2). In first-order form
``z = (q, q')``::

    z' = A z + (0, F),   A = [[0, I], [-(K_b + K_r), -C]],

with F the remainder (the cables beyond linear, the compression, theta'^2 terms) and the hub's
forcing ``-theta'' b``. ``A = V diag(lam) V^-1`` (complex; the damped modes' pairs), so in
``eta = V^-1 z`` the linear part is diagonal: ``eta' = lam eta + W_n F`` with ``W_n = V^-1[:, n:]``,
propagated exactly by the phi functions (:mod:`.phi`). With T0 = 0 the one-cable regime serves
every state (both cables give ``k D^2/l0^2``; the cables swap where v(L) = 0); with T0 > 0 the
regime changes when a cable slackens.
"""
from __future__ import annotations

import numpy as np

from .propagators import RealPropagators


class Regime:
    """The eigenbasis of the linear part with ``count`` cables taut, and the maps of eta the integrators use.

    ``lam, V, Vinv, Wn`` as in the module docstring; ``wb = W_n (-b)`` and ``wa = W_n a`` the forcing's and
    the tip's directions; ``big`` the rows [q, y, G q, K_r q, Sc q, y', q'] of eta; ``kappa, mu`` the
    linearised cable spring ``K_r = kappa a a^T - mu G``; ``ca, cv`` the tip's y and y' of eta; ``MG, MS``
    the maps ``W_n G q`` and ``W_n Sc q`` of eta. Their real-coordinate propagators: :attr:`real`.
    """

    def __init__(self, model, count: int):
        n = model.n
        self.model = model
        self.count = count
        self.K = model.cable_hessian(count)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -(model.K_b + self.K)
        A[n:, n:] = -model.C
        lam, V = np.linalg.eig(A)
        self.lam = lam
        self.V = V
        self.Vinv = np.linalg.inv(V)
        self.Wn = np.ascontiguousarray(self.Vinv[:, n:])
        Sc = model.spin_matrix
        Vq, Vv = V[:n], V[n:]
        # rows: q, y, G q, K_r q, Sc q, y', q'  (all as linear maps of eta)
        self.big = np.ascontiguousarray(np.vstack([Vq, model.a[None, :] @ Vq, model.G @ Vq, self.K @ Vq, Sc @ Vq,
                                                   model.a[None, :] @ Vv, Vv]))
        self.wb = self.Wn @ (-model.b)
        self.wa = self.Wn @ model.a
        # for the fast remainder: K_r = kappa a a^T - mu G
        self.kappa, self.mu = model.cable_spring(count)
        self.ca = model.a @ Vq
        self.cv = model.a @ Vv
        self.MG = self.Wn @ (model.G @ Vq)
        self.MS = self.Wn @ (Sc @ Vq)
        self._real = None

    @property
    def real(self):
        """The propagators in real coordinates (:class:`.propagators.RealPropagators`), built when first asked."""
        r = self._real
        if r is None:
            r = self._real = RealPropagators(self)
        return r
