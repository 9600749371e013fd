"""Mass-normalised mode shapes Psi_i(s) of the link with its payload.

The shape of mode i is the null vector of the tip matrix of
:mod:`solver.frequency_equation` on the two root solutions, scaled so that
(the payload's share included)::

    int_0^L rho Psi^2 ds + mp (Psi(L) + e Psi'(L))^2 + Jp Psi'(L)^2 = 1   [1/kg].

The cable spring and the compression P enter the stiffness only, so with
this normalisation the modal equations are ``q_i'' + w_i^2 q_i = f_i``.

A rig with located effects (``m_s``, ``J_s``, ``k_s``, issue 11) gets the
shapes of the segmented link (:func:`solver.segmented.layout_mode_shapes`,
the same interface, the stations' masses in the normalisation). The time
simulator takes them (its couplings for a piecewise link: :mod:`solver.simulation.model`);
:func:`refuse_located_effects` is kept for a caller that cannot.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .beam_column import payload_mass_form
from .frequency_equation import (_basis, _root_coefficients, eigenvalues_scalar, scalar_groups, tip_conditions,
                                 wavenumbers)
from .parameters import ParameterError, Rig

__all__ = ["ModeShapes", "mode_shapes", "refuse_located_effects"]


def refuse_located_effects(rig: Rig, what: str = "the time simulator"):
    """One clear ParameterError naming the first located field set (never silently ignored)."""
    if rig.has_located_effects:
        name = "m_s" if rig.m_s > 0 else "J_s" if rig.J_s > 0 else "k_s" if rig.k_s < float("inf") else "stations"
        raise ParameterError(name, f"{what} does not model located effects yet (m_s, J_s, k_s, stations); "
                                   f"their frequencies are available from `cablelink freq`")


@dataclass(frozen=True)
class ModeShapes:
    """The first modes of one rig (``cables`` as in ``rig.cables``).

    Attributes
    ----------
    rig : Rig
    lam : ndarray (modes,)
        Roots beta_i L.
    omega : ndarray (modes,)
        Natural frequencies [rad/s].
    """

    rig: Rig
    lam: np.ndarray
    omega: np.ndarray
    _coef: np.ndarray      # (modes, 4) coefficients of the four basis functions, mass-normalised

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    def __call__(self, s, derivative: int = 0) -> np.ndarray:
        """``d^n Psi_i/ds^n`` at positions ``s`` [m]; array (modes, len(s)), n = 0..3."""
        xi = np.atleast_1d(np.asarray(s, float)) / self.rig.L
        a, g = wavenumbers(self.lam, self._p)
        b = _basis(xi[None, :], a[:, None], g[:, None])          # (4 deriv, 4 fn, modes, n)
        d = np.einsum("fm,fmn->mn", self._coef.T, b[derivative])
        return d / self.rig.L**derivative

    @property
    def _p(self) -> float:
        return scalar_groups(self.rig)[0]

    def tip(self):
        """``(Psi_i(L), Psi_i'(L))`` arrays (modes,)."""
        L = self.rig.L
        return self(L)[:, 0], self(L, 1)[:, 0]


_GAUSS_24 = np.polynomial.legendre.leggauss(24)


def mode_shapes(rig: Rig, modes: int = 6) -> ModeShapes:
    """Natural frequencies and mass-normalised shapes of the first ``modes`` modes (a rig with
    located effects: those of the segmented link, see the module docstring)."""
    if rig.has_located_effects:
        from .segmented import layout_mode_shapes     # (the segmented solver imports nothing of this module)
        return layout_mode_shapes(rig, modes)
    p, Kt, kh, Mp, Gam, eps, omega_scale = scalar_groups(rig)
    # one configuration: the scalar root finder (same bracketing and count as the vectorised one)
    lam = np.array(eigenvalues_scalar(p, Kt, kh, Mp, Gam, eps, modes))
    a, g = wavenumbers(lam, p)
    phi1, phi2 = _root_coefficients(a, g, kh)               # (4 fn, modes)
    b1 = _basis(1.0, a, g)                                   # (4 deriv, 4 fn, modes)
    d1 = np.einsum("dfm,fm->dm", b1, phi1)
    d2 = np.einsum("dfm,fm->dm", b1, phi2)
    lam4 = lam**4

    (T1f, T2f), (T1h, T2h) = (tip_conditions(*d, lam4, p, Kt, Mp, Gam, eps) for d in (d1, d2))
    # null vector of [[T1f, T1h], [T2f, T2h]] from the better-scaled row
    use1 = np.hypot(T1f, T1h) >= np.hypot(T2f, T2h)
    w1 = np.where(use1, T1h, T2h)
    w2 = np.where(use1, -T1f, -T2f)
    coef = w1[:, None] * phi1.T + w2[:, None] * phi2.T        # (modes, 4) in xi units
    # mass normalisation by Gauss-Legendre quadrature, panels finer than a half-wave
    panels = int(np.ceil(np.max(a) / np.pi)) + 2
    x, w = _GAUSS_24
    edges = np.linspace(0.0, 1.0, panels + 1)
    xi = (0.5 * (edges[1:, None] - edges[:-1, None]) * (x + 1) + edges[:-1, None]).ravel()
    wts = (0.5 * (edges[1:, None] - edges[:-1, None]) * w).ravel()
    shape = np.einsum("mf,fmn->mn", coef, _basis(xi[None, :], a[:, None], g[:, None])[0])
    tip_v = np.einsum("mf,fm->m", coef, b1[0])
    tip_r = np.einsum("mf,fm->m", coef, b1[1])                 # d psi/d xi
    mass = rig.rho * rig.L * (shape**2 @ wts + payload_mass_form(tip_v, tip_r, Mp, Gam, eps))
    sign = np.where(np.abs(tip_v) > 1e-9 * np.max(np.abs(shape), axis=1), np.sign(tip_v), np.sign(tip_r))
    coef = coef * (sign / np.sqrt(mass))[:, None]
    omega = lam**2 * omega_scale
    return ModeShapes(rig=rig, lam=lam, omega=omega, _coef=coef)
