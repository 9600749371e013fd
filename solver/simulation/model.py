"""The modal model of a rig: the equations of motion in the rig's own modes.

Equations of motion
-------------------
From the paper's energies (Eqs. 3-11) with the hub angle theta(t) prescribed.
A point of the link is at ``T(theta) (s, v)``, the payload centre at
``T(theta) (L + e, w)`` with ``w = v(L) + e v'(L)``. The kinetic energy is

    T = rho/2 int [theta'^2 v^2 + (v_t + theta' s)^2] ds
        + mp/2 [theta'^2 w^2 + (w_t + theta' (L + e))^2] + Jp/2 (theta' + v'_t(L))^2,

and the Euler-Lagrange equation of the link is

    EI v'''' + rho (v_tt + s theta'' - v theta'^2) = 0.

**Sign of the rotating-frame term.** ``d/dt dT/dv_t = rho (v_tt + s theta'')``
and ``dT/dv = + rho theta'^2 v``, so the term enters as ``- rho v theta'^2``:
the centrifugal acceleration ``theta'^2 r`` of a point pushes it *away* from
the link's axis, a softening. Eq. 22 prints ``+ v theta'^2``; that is a sign
slip (it would make the spin a stiffening of the transverse motion with no
axial force to cause it). We use the Euler-Lagrange sign, ``- v theta'^2``.
The *centrifugal stiffening* of a rotating beam is a different, second-order
effect: the axial tension ``N(s) = theta'^2 [rho (L^2 - s^2)/2 + mp (L + e)]``
acting through the foreshortening, potential ``1/2 int N v'^2``; it is
offered as ``centrifugal=True`` (off by default, as in the paper).

With ``v = sum Psi_i q_i`` in the mass-normalised modes of
:func:`cablelink.solver.mode_shapes.mode_shapes` (of the rig as given, so with cables
the modes already carry the linearised cable spring and the pretension's
compression and the linear frequencies are exact for any number of modes)::

    q'' + C q' + K_b q + dVc/dq = - theta'' b + theta'^2 (S - c G_c) q

* ``b_i = int rho s Psi_i + mp (L + e) W_i + Jp Psi_i'(L)`` (``W_i = Psi_i(L) + e Psi_i'(L)``),
  the inertial forcing ``rho s theta''`` and the payload's share;
* ``S = I - Jp Psi'(L) Psi'(L)^T`` (the payload's rotation has no ``theta'^2`` term);
* ``K_b = diag(omega^2) - K_lin`` the bending (and hub spring) stiffness,
  ``K_lin`` the cables' linearisation the modes carry;
* ``G_c = int N(s)/theta'^2 Psi_i' Psi_j'``, ``c = 1`` with ``centrifugal``;
* ``C = diag(2 zeta_i omega_i)`` (:mod:`.damping`);
* ``dVc/dq`` the cables as they are (:mod:`.cables`): the transverse pull at the tip
  ``-(T1 (y - D)/l1 + T2 (y + D)/l2) a`` and, with ``axial_softening`` (default), the compression
  ``P G q``, ``G_ij = int Psi_i' Psi_j' ds``, ``P = sum T_i L/l_i``. On the paper's manoeuvre it changes
  the peak tip deflection by +3.0 % (docs/conventions.md: about 3 %). ``P G q`` with a P that depends on
  the state is not a potential force: this model does not conserve energy exactly (see
  docs/validation.md, the time simulator's known limit). Its potential form, ``foreshortening=True``, puts the foreshortened tip
  ``x = L - 1/2 q^T G q`` in the cable lengths (then ``P = sum T_i x/l_i``, from ``Vc = sum T_i^2/(2k)``);
  it changes the peak by +9 % and makes both cables slack in a band around v(L) = 0 (experimental, see
  the same section). With ``axial_softening=False`` the model is the paper's (exactly conservative); P is still
  reported.

The integrals are Gauss-Legendre (16 points a panel, a panel per half wavelength of the highest mode
and four more): exact to rounding for the smooth mode shapes.

A piecewise link: stations and bands (issue 22)
-----------------------------------------------
The rig's layout (:func:`solver.link_layout.layout_of`, the one bridge from a Rig to its stations):
segments ``(EI_k, rho_k)`` and stations at ``s_j`` with a point mass ``m_j``, its rotary inertia
``J_j`` and a hinge ``k_j``. The modes are those of the exact segmented solver
(:func:`solver.segmented.layout_mode_shapes`), mass-normalised with the stations' shares::

    int rho Psi_i Psi_k + sum_j (m_j Psi_i(s_j) Psi_k(s_j) + J_j Psi_i'(s_j+) Psi_k'(s_j+))
        + mp W_i W_k + Jp r_i r_k = delta_ik,

and they carry the hinges' and segments' strain energy (``diag(omega^2)``), so only the couplings of
the hub's motion need the stations. A station is a point of the link that moves with it: the mass
at ``T(theta) (s_j, v(s_j))``, its inertia turning with ``theta + v'(s_j+)`` (the hinge is on the
hub side: the outboard slope). Its kinetic energy::

    T_j = m_j/2 [theta'^2 v(s_j)^2 + (v_t(s_j) + theta' s_j)^2] + J_j/2 (theta' + v'_t(s_j+))^2,

the payload's term with ``(L + e, w) -> (s_j, v(s_j))``, ``Jp -> J_j``. The Euler-Lagrange equations
of the modal coordinates then keep the form above with

* ``b_i = int rho(s) s Psi_i ds + sum_j (m_j s_j Psi_i(s_j) + J_j Psi_i'(s_j+)) + mp (L + e) W_i + Jp r_i``;
* ``S = I - Jp r r^T - sum_j J_j Psi'(s_j+) Psi'(s_j+)^T`` (no rotary inertia has a theta'^2 term);
* ``N(s)/theta'^2 = int_s^L rho(x) x dx + sum_{s_j > s} m_j s_j + mp (L + e)`` in ``G_c``;
* ``G = int Psi' Psi'^T ds`` over the pieces (``Psi'`` jumps at a hinge; the kink is a point and
  adds no foreshortening), so ``K_lin = K_tip a a^T - P0 G`` is the linearisation the segmented
  modes carry (their junctions balance the transverse force ``EI Psi''' + P Psi'``);
* the rigid inertia of the torque drive ``J = Jm + int rho s^2 ds + sum_j (m_j s_j^2 + J_j)
  + mp (L + e)^2 + Jp`` (:attr:`ModalModel.rigid_inertia` is J without ``Jm``).

The cables act at the tip only, so :mod:`.cables` is unchanged. The quadrature runs panel by panel
between the breakpoints (segment boundaries and stations), where the shapes' derivatives jump, each
interval's panels as fine as its own wavenumber ``lam (r_k/f_k)^(1/4)`` asks; with one uniform
segment and no station it is the quadrature above, so the uniform link is the special case
(``tests/solver/data/simulation_golden.npz``). Checked against the FE time integration with the same
stations (:func:`solver.fe_transient.fe_simulate`; ``tests/solver/test_simulation_stations.py``).
"""
from __future__ import annotations

import numpy as np

from ..limits import LIMITS
from ..link_layout import LinkLayout, check_layout_matches, layout_of
from ..mode_shapes import mode_shapes
from ..parameters import Rig, rig_tip_spring_and_axial_load
from ..segmented import layout_mode_shapes
from .cables import cable_arrays, cable_energy, linearised_spring, rest_length
from .damping import DEFAULT_ZETA, zeta_array
from .products import mm
from .regimes import Regime

_LEGGAUSS16 = np.polynomial.legendre.leggauss(16)


def quadrature(L: float, n_panels: int):
    """Nodes s [m] and weights [m] of 16-point Gauss-Legendre on ``n_panels`` equal panels of [0, L]."""
    x, w = _LEGGAUSS16
    edges = np.linspace(0.0, L, n_panels + 1)
    h = np.diff(edges)
    s = (0.5 * h[:, None] * (x + 1) + edges[:-1, None]).ravel()
    wt = (0.5 * h[:, None] * w).ravel()
    return s, wt


def _breakpoints(layout: LinkLayout) -> list:
    """``0``, every segment boundary and station inside the link, and ``L``: sorted, no repeats [m]."""
    L = layout.L
    points = sorted({0.0, L, *layout.boundaries, *(min(max(st.s, 0.0), L) for st in layout.stations)})
    return [x for i, x in enumerate(points) if i == 0 or x - points[i - 1] > 1e-12 * L]


def link_quadrature(layout: LinkLayout, lam_max: float, EI_ref: float, rho_ref: float):
    """Nodes s [m], weights [m] and the line density rho(s) [kg/m] at the nodes: :func:`quadrature` on
    each interval between breakpoints (:func:`_breakpoints`), ``ceil(lam_k len/(pi L)) + 4`` panels on
    an interval of length ``len``, ``lam_k = lam_max (r_k/f_k)^(1/4)`` its local root with the factors
    of ``EI_ref, rho_ref`` (the rig's, in which ``lam_max`` is; module docstring). The uniform link is
    one interval: exactly :func:`quadrature`."""
    L = layout.L
    points = _breakpoints(layout)
    nodes, weights, rho = [], [], []
    for a, b in zip(points[:-1], points[1:]):
        seg = layout.segment_at(0.5 * (a + b))
        lam_k = lam_max * ((seg.rho / rho_ref) / (seg.EI / EI_ref)) ** 0.25
        s, wt = quadrature(b - a, int(np.ceil(lam_k * (b - a) / (np.pi * L))) + 4)
        nodes.append(s + a)
        weights.append(wt)
        rho.append(np.full(s.size, seg.rho))
    return np.concatenate(nodes), np.concatenate(weights), np.concatenate(rho)


def outboard_first_moment(layout: LinkLayout, s) -> np.ndarray:
    """``int_s^L rho(x) x dx`` [kg m] at ``s`` [m] over the segments (``rho (L^2 - s^2)/2`` uniform)."""
    s = np.asarray(s, float)
    out = np.zeros_like(s)
    a = 0.0
    for seg in layout.segments:
        b = a + seg.length
        out += seg.rho * (b * b - np.clip(s, a, b) ** 2) / 2
        a = b
    return out


def link_rotary_inertia(layout: LinkLayout) -> float:
    """``int_0^L rho s^2 ds`` [kg m^2] over the segments (``rho L^3/3`` uniform)."""
    total, a = 0.0, 0.0
    for seg in layout.segments:
        b = a + seg.length
        total += seg.rho * (b**3 - a**3) / 3
        a = b
    return total


class ModalModel:
    """Precomputed modal quantities of one rig (see the module docstring).

    ``layout`` (default ``layout_of(rig)``): the link's segments and stations (a band of other EI or
    rho: ``layout_of(rig, segments=...)``); simulate such a link with ``simulate(rig, model=...)``.

    Attributes: ``n`` modes, ``omega`` [rad/s], ``zeta``, the tip's mode values ``a = Psi(L)`` and
    slopes ``r = Psi'(L)``, the forcing ``b``, ``G``, ``Gc``, ``S``, ``K_lin``, ``K_b``, ``C``, ``l0`` [m].
    Its regimes (:meth:`regime`) and link-shape bases (:meth:`shape_basis`) are computed once, when
    first asked, and kept: derived quantities of the model, never the state of a run.
    """

    def __init__(self, rig: Rig, modes: int = 8, *, zeta=DEFAULT_ZETA, axial_softening: bool = True,
                 centrifugal: bool = False, rotating_frame: bool = True, foreshortening: bool = False,
                 layout: LinkLayout | None = None):
        LIMITS.check_modes("modes", modes, LIMITS.model_modes)
        n = self.n = int(modes)
        self.rig = rig
        self.foreshortening = bool(foreshortening)
        self.axial_softening = bool(axial_softening) or self.foreshortening
        self.centrifugal = bool(centrifugal)
        self.rotating_frame = bool(rotating_frame)
        # the stations and bands (module docstring: a piecewise link); the uniform link has none. A
        # ``layout`` given (bands of other EI, rho: ``layout_of(rig, segments=...)``) must hold the rig's own
        if layout is None:
            layout = layout_of(rig)
        else:
            check_layout_matches(rig, layout)
        self.layout = layout
        uniform = layout.is_plain and (layout.segments[0].EI, layout.segments[0].rho) == (rig.EI, rig.rho)
        self.shapes = ms = mode_shapes(rig, n) if uniform else layout_mode_shapes(rig, n, layout)
        self.omega = ms.omega.copy()
        self.zeta = zeta_array(zeta, n)
        L, e = rig.L, rig.e
        s, wt, rho_s = self._quadrature = link_quadrature(layout, float(np.max(ms.lam)), rig.EI, rig.rho)
        psi, dpsi = ms(s), ms(s, 1)
        a, r = ms.tip()
        self.a, self.r = a, r
        W = a + e * r
        b = psi @ (rho_s * s * wt) + rig.mp * (L + e) * W + rig.Jp * r
        S = np.eye(n) - rig.Jp * np.outer(r, r)
        Ns = outboard_first_moment(layout, s) + rig.mp * (L + e)
        rigid = link_rotary_inertia(layout) + rig.mp * (L + e) ** 2 + rig.Jp
        self._station_values = []
        for st in layout.stations:          # each station's point mass and rotary inertia
            if st.mass == 0 and st.inertia == 0:
                continue
            sj = min(max(st.s, 0.0), L)
            psi_j, dpsi_j = ms(sj)[:, 0], ms(sj, 1)[:, 0]     # the slope outboard of the station
            self._station_values.append((st, psi_j, dpsi_j))
            b = b + st.mass * sj * psi_j + st.inertia * dpsi_j
            S = S - st.inertia * np.outer(dpsi_j, dpsi_j)
            Ns = Ns + np.where(s < sj, st.mass * sj, 0.0)
            rigid += st.mass * sj * sj + st.inertia
        self.b, self.S = b, S
        #: the link's, stations' and payload's inertia about the hub as a rigid body [kg m^2] (Jm not in it)
        self.rigid_inertia = float(rigid)
        self.G = (dpsi * wt) @ dpsi.T
        self.Gc = (dpsi * (Ns * wt)) @ dpsi.T
        # the cables' linearisation the modes carry (docs/conventions.md cable_pretension)
        K_tip, P0 = rig_tip_spring_and_axial_load(rig)
        self.K_lin = K_tip * np.outer(a, a) - P0 * self.G
        self.K_b = np.diag(self.omega**2) - self.K_lin
        self.C = np.diag(2 * self.zeta * self.omega)
        self.cables = bool(rig.cables)
        self.l0 = rest_length(L, rig.D)
        self._regimes: dict[int, Regime] = {}                               # by count of taut cables
        self._shape_bases: dict[int, tuple[np.ndarray, np.ndarray]] = {}    # by number of points

    def modal_mass(self) -> np.ndarray:
        """The mass matrix in the modes from this model's own quadrature and station terms (the module
        docstring's normalisation; I to rounding when the couplings' inertia terms are right)."""
        s, wt, rho_s = self._quadrature
        psi = self.shapes(s)
        rig = self.rig
        W = self.a + rig.e * self.r
        M = (psi * (rho_s * wt)) @ psi.T + rig.mp * np.outer(W, W) + rig.Jp * np.outer(self.r, self.r)
        for st, psi_j, dpsi_j in self._station_values:
            M += st.mass * np.outer(psi_j, psi_j) + st.inertia * np.outer(dpsi_j, dpsi_j)
        return M

    @property
    def spin_matrix(self) -> np.ndarray:
        """``S - c G_c`` (zero without the rotating-frame term): the coefficient of theta'^2 q."""
        n = self.n
        return (self.S if self.rotating_frame else np.zeros((n, n))) - (self.Gc if self.centrifugal else 0.0)

    # ---------------------------------------------------------------- cables
    def cable_state(self, q):
        """Tip (x, y), lengths, unclipped tensions g and tensions T for q (n,) or (N, n) (:mod:`.cables`)."""
        q = np.asarray(q, float)
        rig = self.rig
        y = mm(q, self.a) if q.ndim == 2 else q @ self.a
        x = rig.L - 0.5 * np.sum((q @ self.G) * q, axis=-1) if self.foreshortening else np.full_like(y, rig.L)
        d1, d2, l1, l2, g1, g2, T1, T2 = cable_arrays(x, y, rig.D, rig.T0, rig.k, self.l0)
        if not self.cables:
            g1 = g2 = np.full_like(y, -1.0)
            T1, T2 = np.maximum(g1, 0.0), np.maximum(g2, 0.0)
        return x, y, l1, l2, g1, g2, T1, T2

    def cable_energy(self, q):
        """Energy [J] of the cables beyond the rest state for q (n,) or (N, n)."""
        x, y, l1, l2, g1, g2, T1, T2 = self.cable_state(q)
        if not self.cables:
            return np.zeros_like(y)
        return cable_energy(T1, T2, l1, l2, self.rig.k, self.rig.T0, self.l0)

    def energy(self, q, qd):
        """Link + payload + cables energy [J] in the rotating frame (conserved with the hub held, zeta = 0)."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        kin = 0.5 * np.sum(qd * qd, axis=1)
        strain = 0.5 * np.sum((q @ self.K_b) * q, axis=1)
        return kin + strain + self.cable_energy(q)

    def cable_spring(self, count: int) -> tuple[float, float]:
        """``(kappa, mu)`` of the linearised cable spring with ``count`` cables taut (:mod:`.cables`)."""
        rig = self.rig
        return linearised_spring(self.cables, rig.k, rig.D, rig.L, rig.T0, self.l0, count, self.axial_softening)

    def cable_hessian(self, count: int) -> np.ndarray:
        """Hessian ``kappa a a^T - mu G`` of the cables' energy at q = 0 with ``count`` cables taut (each adds the same)."""
        K = np.zeros((self.n, self.n))
        if not self.cables or count == 0:
            return K
        kappa, mu = self.cable_spring(count)
        K += kappa * np.outer(self.a, self.a)
        if self.axial_softening:
            K -= mu * self.G
        return K

    def regime(self, count: int):
        """The linear part with ``count`` cables taut (:class:`.regimes.Regime`), built once."""
        reg = self._regimes.get(count)
        if reg is None:
            reg = self._regimes[count] = Regime(self, count)
        return reg

    def built_regimes(self) -> dict:
        """The regimes built so far, by count of taut cables (a copy: the records of a run keep theirs)."""
        return dict(self._regimes)

    def shape_basis(self, npts: int):
        """``(s, Psi(s))``: ``npts`` equally spaced points of the link [m] and the modes there (n, npts)."""
        basis = self._shape_bases.get(npts)
        if basis is None:
            s = np.linspace(0.0, self.rig.L, npts)
            basis = self._shape_bases[npts] = (s, self.shapes(s))
        return basis
