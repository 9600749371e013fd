"""Modal time simulator: the manoeuvre, free vibration, taut and slack cables (issue 3).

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
:func:`solver.mode_shapes.mode_shapes` (of the rig as given, so with cables
the modes already carry the linearised cable spring and the pretension's
compression and the linear frequencies are exact for any number of modes)::

    q'' + C q' + K_b q + dVc/dq = - theta'' b + theta'^2 (S - c G_c) q

* ``b_i = int rho s Psi_i + mp (L + e) W_i + Jp Psi_i'(L)`` (``W_i = Psi_i(L) + e Psi_i'(L)``),
  the inertial forcing ``rho s theta''`` and the payload's share;
* ``S = I - Jp Psi'(L) Psi'(L)^T`` (the payload's rotation has no ``theta'^2`` term);
* ``K_b = diag(omega^2) - K_lin`` the bending (and hub spring) stiffness,
  ``K_lin`` the cables' linearisation the modes carry;
* ``G_c = int N(s)/theta'^2 Psi_i' Psi_j'``, ``c = 1`` with ``centrifugal``.

Cables as they are
------------------
The tip is at ``(L, y)`` in the rotating frame, ``y = v(L)``, as CONVENTIONS.md
states; anchors at ``(0, +D)`` (cable 1) and ``(0, -D)`` (cable 2)::

    l_i = sqrt(L^2 + (y -+ D)^2),   T_i = max(0, T0 + k (l_i - l0)),

the transverse pull ``-(T1 (y - D)/l1 + T2 (y + D)/l2)`` acts at the tip and,
with ``axial_softening`` (default), the taut cables' pull along the link
``P = sum T_i L/l_i`` compresses it: generalised force ``P G q`` with
``G_ij = int Psi_i' Psi_j' ds``. On the paper's manoeuvre this changes the peak
tip deflection by +3.0 % (CONVENTIONS.md: about 3 %). ``P G q`` with a P that
depends on the state is not a potential force: the CONVENTIONS model does not
conserve energy exactly (see notes/issue-3-simulation.md). Its potential form,
``foreshortening=True``, puts the foreshortened tip ``x = L - 1/2 q^T G q`` in the
cable lengths (then ``P = sum T_i x/l_i``, from ``Vc = sum T_i^2/(2k)``); it
changes the peak by +9 % and makes both cables slack in a band around v(L) = 0
(experimental, see the notes). With ``axial_softening=False`` the model is the
paper's (exactly conservative); P is still reported.
Cable 1 (anchor +D) is taut when the tip is on the -y side: during the
acceleration (theta'' > 0 the link lags behind, v < 0), cable 2 during the
deceleration.

Integration
-----------
Exponential time differencing of second order (Cox-Matthews ETD2RK, in
P(EC) mode on regular steps: one evaluation of the remainder per step) in the
complex eigenbasis of a piecewise-linear part: for each number of taut cables
(a *regime*) the linearisation about q = 0. The linear part, damping
included, is propagated exactly; the inertial forcing theta''(t) is
integrated exactly from its Taylor polynomial (exact for the quintic, whose
theta'' is cubic); only the remainder (cable geometry beyond linear, the
compression, theta'^2 terms) is treated to second order. Steps stay on a
fixed grid (default 20 ms) and never straddle the start or end of the hub
motion. The remainder's error grows fast with the compression near the
link's buckling load (a 0.5 s quintic: 36 % of the peak at 20 ms), so with
the default ``max_step`` the step is 20 ms / 2^j from the start of the motion
to a time t_fine, both chosen by step doubling (:func:`_choose_steps`) for an
estimated 0.2 % of the peak tip deflection; the paper's manoeuvre keeps 20 ms. Every taut/slack switch is located in time on the cubic Hermite
interpolant of its switching function (values and rates at both ends of the
step) and the step is cut there (with T0 = 0 the cables swap where v(L)
crosses 0; with T0 > 0 a cable slackens where T0 + k (l_i - l0) = 0 and the
regime, so the linear part, changes). Outputs at any rate are the step's
dense output (exact propagator over the sub-interval).

For the tip at (L, v(L)) (all but ``foreshortening``) the same scheme runs in
real coordinates z = (q, q') (:func:`_integrate_fast`): the remainder is
``alpha(y) a + beta(y) G q + theta'^2 Sc q`` with y = v(L), so a regular step is
one product of a precomputed matrix with the state vector (predictor, its y
and y', every vector of the corrector) and one combination with (1, alpha,
beta, theta'^2), the cables in scalar arithmetic. With T0 = 0 in the hold the
remainder is 0 where v(L) = 0 (no cable stretched, no compression), so a swap
is not cut: the step takes the remainder piecewise linear through 0 at the
located swap time (one more term, ``B1(h - r)`` of the rest of the step); the
answer moves by 1e-6..1e-5 of the peak against cutting, far below the 20 ms
step's own error, and the energy drift is the same. The eigenbasis integrator
(:func:`_integrate_etd`) stays for ``foreshortening`` and as the reference
(``_REFERENCE``; ``_KINK = False`` cuts the swaps, then both give the same steps).

Damping
-------
Modal damping ratios ``zeta`` (one value, or one per mode, the last repeated)
in the modes of the rig as given (with cables: the frequency solver's
modes), ``C = diag(2 zeta_i omega_i)``. The default 0.052 reproduces Fig. 8's
decay: crest-to-trough of d_rtp over windows of one period (1/2.724 s) from
t = 1 s, the fifth is 0.128 of the first (paper: 0.038/0.297 mm). A single-mode
log decrement would say 0.0815; the second mode, which decays faster, makes
the early windows fall faster, so the fit on the simulated record is lower.

Torque drive
------------
``drive="torque"`` makes theta a degree of freedom with the motor inertia Jm,
driven by a feed-forward torque (rigid inertia times the profile's
acceleration) plus a PD servo on the profile; it is integrated by
``scipy.integrate.solve_ivp`` (LSODA) with the same cable events.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..manoeuvre import Manoeuvre
from ..mode_shapes import mode_shapes, refuse_located_effects
from ..parameters import ParameterError, Rig, rig_tip_spring_and_axial_load

__all__ = ["simulate", "SimulationResult", "ModalModel", "backbone", "CSV_COLUMNS", "DEFAULT_ZETA",
           "free_vibration_frequency", "scenario_settings"]

_MULTISTEP = False
_PEC = True
#: route the tip-at-(L, v(L)) model through the general integrator (_integrate_etd), for checks
_REFERENCE = False
_KINK = True
CSV_COLUMNS = ("time_s", "theta_rad", "tip_m", "d_rtp_m", "tension1_N", "tension2_N")
#: Fig. 8's decay, see the module docstring.
DEFAULT_ZETA = 0.052


def scenario_settings(tables: dict | None, **manoeuvre_overrides):
    """``(manoeuvre, zeta)`` from a scenario's ``[manoeuvre]`` and ``[damping]`` tables
    (``Scenario.tables``); overrides that are not None win; defaults: the paper's manoeuvre, DEFAULT_ZETA."""
    from ..manoeuvre import manoeuvre_from_table

    tables = tables or {}
    damping = tables.get("damping") or {}
    unknown = set(damping) - {"zeta"}
    if unknown:
        raise ParameterError(f"damping.{sorted(unknown)[0]}", "unknown key (known: zeta)")
    return manoeuvre_from_table(tables.get("manoeuvre"), **manoeuvre_overrides), damping.get("zeta", DEFAULT_ZETA)


def _remember(cache: dict, key, value, size: int = 16):
    """Put ``value`` in a small dict cache, dropping the oldest entry when it is full."""
    if len(cache) >= size:
        try:                                            # the oldest (another thread may be at it too)
            cache.pop(next(iter(cache)))
        except (KeyError, RuntimeError, StopIteration):
            pass
    cache[key] = value
    return value


# ----------------------------------------------------------------------------------------------
# phi functions of exponential integrators: phi_0 = exp, phi_{k+1}(x) = (phi_k(x) - 1/k!)/x
_FACT = [1.0, 1.0, 2.0, 6.0, 24.0, 120.0]


_SERIES = [1.0 / math.factorial(j) for j in range(24)]


def _phis(x):
    """phi_0..phi_4 of complex ``x`` (any shape): array (5, *x.shape).

    |x| >= 0.6: the forward recurrence phi_(k+1) = (phi_k - 1/k!)/x; smaller:
    phi_4 from its series (Horner) and the stable backward recurrence
    phi_k = 1/k! + x phi_(k+1). Both are computed on the whole array and
    picked, which is cheaper than masking for the small arrays of a step.
    """
    x = np.asarray(x, dtype=complex)
    out = np.empty((5,) + x.shape, dtype=complex)
    small = np.abs(x) < 0.6
    any_small = bool(small.any())
    all_small = any_small and bool(small.all())
    if not all_small:
        xs = np.where(small, 1.0, x) if any_small else x
        p = np.exp(x)
        out[0] = p
        for k in range(1, 5):
            p = (p - _SERIES[k - 1]) / xs
            out[k] = p
    if any_small:
        p = np.full(x.shape, _SERIES[16], dtype=complex)
        for j in range(15, 3, -1):
            p = _SERIES[j] + x * p
        ser = np.empty_like(out)
        ser[4] = p
        for k in range(3, -1, -1):
            ser[k] = _SERIES[k] + x * ser[k + 1]
        if all_small:
            return ser
        out = np.where(small[None], ser, out)
    return out


# ----------------------------------------------------------------------------------------------
def _mm(A, B, out=None):
    """``A @ B`` (A 2-D) in blocks of rows small enough for OpenBLAS to run each on one thread.

    OpenBLAS threads a gemm above m n k = 4 x 65536 and a gemv above m n = 4 x 2304
    (GEMM_MULTITHREAD_THRESHOLD 4); for these shapes the threads cost more than they
    give, and on a loaded machine a threaded product of 0.2 ms took up to 8 ms.
    """
    m, k = A.shape
    r = (9216 // k) if B.ndim == 1 else (262144 // (k * B.shape[1]))
    if A.dtype.kind == "c" or B.dtype.kind == "c":
        r //= 4
    r = max(1, r)
    if m <= r:
        return np.matmul(A, B, out=out)
    if out is None:
        out = np.empty((m,) + B.shape[1:], dtype=np.result_type(A, B))
    for i in range(0, m, r):
        np.matmul(A[i:i + r], B, out=out[i:i + r])
    return out


_LEGGAUSS16 = np.polynomial.legendre.leggauss(16)


def _quadrature(L, n_panels):
    x, w = _LEGGAUSS16
    edges = np.linspace(0.0, L, n_panels + 1)
    h = np.diff(edges)
    s = (0.5 * h[:, None] * (x + 1) + edges[:-1, None]).ravel()
    wt = (0.5 * h[:, None] * w).ravel()
    return s, wt


def _zeta_array(zeta, modes):
    z = np.atleast_1d(np.asarray(zeta, dtype=float)).ravel()
    if z.size == 0:
        raise ParameterError("zeta", "needs at least one value")
    if not np.all(np.isfinite(z)):
        raise ParameterError("zeta", "must be finite")
    if np.any(z < 0) or np.any(z >= 1):
        raise ParameterError("zeta", f"must be in [0, 1), got {z.tolist()}")
    if z.size < modes:
        z = np.concatenate([z, np.full(modes - z.size, z[-1])])
    return z[:modes]


class ModalModel:
    """Precomputed modal quantities of one rig (see the module docstring)."""

    def __init__(self, rig: Rig, modes: int = 8, *, zeta=DEFAULT_ZETA, axial_softening: bool = True,
                 centrifugal: bool = False, rotating_frame: bool = True, foreshortening: bool = False):
        if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)):
            raise ParameterError("modes", f"must be an integer, got {modes!r}")
        if not 1 <= int(modes) <= 60:
            raise ParameterError("modes", f"must be from 1 to 60, got {modes}")
        n = self.n = int(modes)
        self.rig = rig
        self.foreshortening = bool(foreshortening)
        self.axial_softening = bool(axial_softening) or self.foreshortening
        self.centrifugal = bool(centrifugal)
        self.rotating_frame = bool(rotating_frame)
        refuse_located_effects(rig)         # its modal couplings below assume a uniform link
        self.shapes = ms = mode_shapes(rig, n)
        self.omega = ms.omega.copy()
        self.zeta = _zeta_array(zeta, n)
        L, e = rig.L, rig.e
        s, wt = _quadrature(L, int(np.ceil(np.max(ms.lam) / np.pi)) + 4)
        psi, dpsi = ms(s), ms(s, 1)
        a, r = ms.tip()
        self.a, self.r = a, r
        W = a + e * r
        self.b = psi @ (rig.rho * s * wt) + rig.mp * (L + e) * W + rig.Jp * r
        self.G = (dpsi * wt) @ dpsi.T
        Ns = rig.rho * (L**2 - s**2) / 2 + rig.mp * (L + e)
        self.Gc = (dpsi * (Ns * wt)) @ dpsi.T
        self.S = np.eye(n) - rig.Jp * np.outer(r, r)
        # the cables' linearisation the modes carry (CONVENTIONS.md cable_pretension)
        K_tip, P0 = rig_tip_spring_and_axial_load(rig)
        self.K_lin = K_tip * np.outer(a, a) - P0 * self.G
        self.K_b = np.diag(self.omega**2) - self.K_lin
        self.C = np.diag(2 * self.zeta * self.omega)
        self.cables = bool(rig.cables)
        self.l0 = math.hypot(L, rig.D)
        self._regimes = {}

    # ---------------------------------------------------------------- cables
    def cable_state(self, q):
        """Tip (x, y), lengths, unclipped tensions g and tensions T for q (n,) or (N, n)."""
        q = np.asarray(q, float)
        rig = self.rig
        y = _mm(q, self.a) if q.ndim == 2 else q @ self.a
        x = rig.L - 0.5 * np.sum((q @ self.G) * q, axis=-1) if self.foreshortening else np.full_like(y, rig.L)
        d1, d2 = y - rig.D, y + rig.D
        xx = x * x
        l1 = np.sqrt(xx + d1 * d1)
        l2 = np.sqrt(xx + d2 * d2)
        g1 = rig.T0 + rig.k * (l1 - self.l0)
        g2 = rig.T0 + rig.k * (l2 - self.l0)
        if not self.cables:
            g1 = g2 = np.full_like(y, -1.0)
        return x, y, l1, l2, g1, g2, np.maximum(g1, 0.0), np.maximum(g2, 0.0)

    def cable_energy(self, q):
        x, y, l1, l2, g1, g2, T1, T2 = self.cable_state(q)
        if not self.cables:
            return np.zeros_like(y)
        if self.rig.k > 0:
            return (T1**2 + T2**2) / (2 * self.rig.k) - (2 * self.rig.T0**2 / (2 * self.rig.k))
        return self.rig.T0 * (l1 + l2 - 2 * self.l0)

    def energy(self, q, qd):
        """Link + payload + cables energy [J] in the rotating frame (conserved with the hub held, zeta = 0)."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        kin = 0.5 * np.sum(qd * qd, axis=1)
        strain = 0.5 * np.sum((q @ self.K_b) * q, axis=1)
        return kin + strain + self.cable_energy(q)

    def _K_regime(self, count):
        """Hessian of the cables' energy at q = 0 with ``count`` cables taut (each adds the same)."""
        rig, a = self.rig, self.a
        K = np.zeros((self.n, self.n))
        if not self.cables or count == 0:
            return K
        l0 = self.l0
        # H_i = k grad(l) grad(l)^T + T0 hess(l), grad l = -+ D/l0 a, hess l = L^2/l0^3 a a^T - L/l0 G
        K += count * (rig.k * rig.D**2 / l0**2 + rig.T0 * rig.L**2 / l0**3) * np.outer(a, a)
        if self.axial_softening:
            K -= count * rig.T0 * rig.L / l0 * self.G
        return K

    def regime(self, count):
        reg = self._regimes.get(count)
        if reg is None:
            reg = self._regimes[count] = _Regime(self, count)
        return reg


class _Regime:
    def __init__(self, model: ModalModel, count):
        n = model.n
        self.count = count
        self.K = model._K_regime(count)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -(model.K_b + self.K)
        A[n:, n:] = -model.C
        lam, V = np.linalg.eig(A)
        self.lam = lam
        self.V = V
        self.Vinv = np.linalg.inv(V)
        self.Wn = np.ascontiguousarray(self.Vinv[:, n:])
        Sc = (model.S if model.rotating_frame else np.zeros((n, n))) - (model.Gc if model.centrifugal else 0.0)
        Vq, Vv = V[:n], V[n:]
        # rows: q, y, G q, K_r q, Sc q, y', q'  (all as linear maps of eta)
        self.big = np.ascontiguousarray(np.vstack([Vq, model.a[None, :] @ Vq, model.G @ Vq, self.K @ Vq, Sc @ Vq,
                                                   model.a[None, :] @ Vv, Vv]))
        self.wb = self.Wn @ (-model.b)
        self.wa = self.Wn @ model.a
        # for the fast remainder: K_r = kappa a a^T - mu G
        rig = model.rig
        self.kappa = count * (rig.k * rig.D**2 / model.l0**2 + rig.T0 * rig.L**2 / model.l0**3) if model.cables else 0.0
        self.mu = count * rig.T0 * rig.L / model.l0 if (model.cables and model.axial_softening) else 0.0
        self.ca = model.a @ Vq
        self.cv = model.a @ Vv
        self.MG = self.Wn @ (model.G @ Vq)
        self.MS = self.Wn @ (Sc @ Vq)
        self._prepared = {}
        self.h = None

    def consts(self, tau):
        """exp(tau lam) and Q_j = tau^(j+1) phi_(j+1)(tau lam), j = 0..3."""
        if tau == self.h:
            return self.E, self.Q
        c = self._prepared.get(tau)
        if c is not None:
            return c
        ph = _phis(self.lam * tau)
        return ph[0], np.stack([tau ** (j + 1) * ph[j + 1] for j in range(4)])

    def prepare(self, *taus):
        """Compute and keep the constants of a few step lengths with one call (the steps of a switch)."""
        taus = [t for t in taus if t > 0]
        ph = _phis(self.lam[None, :] * np.asarray(taus)[:, None])            # (5, len, 2n)
        pw = np.asarray(taus)[:, None] ** np.arange(1, 5)[None, :]          # (len, 4)
        self._prepared = {t: (ph[0, i], (pw[i][:, None] * ph[1:, i])) for i, t in enumerate(taus)}

    def set_step(self, h):
        if self.h != h:
            self.h = None
            self.E, self.Q = self.consts(h)
            self.h = h

    # ------------------------------------------------------------ real coordinates (the fast path)
    # The state z = (q, q') is real; every propagator below is V f(lam) V^-1 taken real. A step's
    # state vector X (length m = 3n + 7) is  [z (2n) | F (n) | 1 | y | y' | d (4)]: the remainder
    # F (generalised force beyond the linear part: cables, compression, theta'^2 terms) at the
    # point it was last evaluated, the tip deflection and rate there (the switching functions'
    # values), and the step's forcing Taylor coefficients d = theta'', ..., theta'''''.
    def _real_setup(self, model):
        r = self.__dict__.get("_real")
        if r is not None:
            return r
        n = model.n
        m = 3 * n + 7
        Sc = (model.S if model.rotating_frame else np.zeros((n, n))) - (model.Gc if model.centrifugal else 0.0)
        ev = np.zeros((4 * n + 2, 2 * n))            # rows: z, y, y', G q, Sc q
        ev[:2 * n] = np.eye(2 * n)
        ev[2 * n, :n] = model.a
        ev[2 * n + 1, n:] = model.a
        ev[2 * n + 2:3 * n + 2, :n] = model.G
        ev[3 * n + 2:, :n] = Sc
        const = np.zeros((2 * n, m))                 # rows: a (from the 1), F (copied)
        const[:n, 3 * n] = model.a
        const[n:, 2 * n:3 * n] = np.eye(n)
        Vt = ev @ self.V                                          # (4n+2, 2n): the rows of each eigenvector
        r = self.__dict__["_real"] = {
            "n": n, "m": m, "ev": ev, "const": const, "pec": {}, "dense": {}, "lam_min": float(np.min(np.abs(self.lam))),
            "Vt": Vt,
        }
        # general steps in the eigenbasis: X -> eta, W_n F, d_j wb; eta -> rows of ev, then MG eta, MS eta
        VW = np.zeros((6, 2 * n, m), dtype=complex)
        VW[0, :, :2 * n] = self.Vinv
        VW[1, :, 2 * n:3 * n] = self.Wn
        for j in range(4):
            VW[2 + j, :, 3 * n + 3 + j] = self.wb
        r["VW"] = VW.reshape(12 * n, m)
        r["Vte"] = np.ascontiguousarray(np.vstack([Vt, self.MG, self.MS]))
        # Re(w @ V^T) = w.view(float) @ VT_split for complex rows w (re, im interleaved)
        vs = np.empty((4 * n, 2 * n))
        vs[0::2] = self.V.T.real
        vs[1::2] = -self.V.T.imag
        r["VT_split"] = vs
        return r

    def _step_propagators(self, model, h):
        R = self._real_setup(model)
        P = R["pec"].get(("P", h))
        if P is None:
            # with the steps the default step choice will ask for (h and 2 h) in one go
            taus = [h] + [t for t in getattr(model, "_prefetch", ()) if t != h and ("P", t) not in R["pec"]]
            ptop, pb = self.propagators(model, taus)
            for i, t in enumerate(taus):
                R["pec"][("P", t)] = (ptop[i:i + 1], pb[i:i + 1])
            P = R["pec"][("P", h)]
        return P

    def kink(self, model, h):
        """Rows [z, y, y', G q, Sc q] of ``Phi(h) z + B0(h) F`` and of ``B1(h) F`` acting on X (2 (4n+2), m)."""
        R = self._real_setup(model)
        K = R["pec"].get(("kink", h))
        if K is None:
            n, m = R["n"], R["m"]
            ptop, pb = self._step_propagators(model, h)
            K = np.zeros((2, 4 * n + 2, m))
            K[0] = ptop[0, :4 * n + 2]
            K[0, :, 3 * n + 3:] = 0.0
            K[1, :, 2 * n:3 * n] = pb[0, :4 * n + 2]
            K = R["pec"][("kink", h)] = np.ascontiguousarray(K.reshape(2 * (4 * n + 2), m))
        return K

    def step_consts(self, model, taus, *, forcing=True, stacked=False):
        """For each tau: (f, Q1) of a general step: f = [exp, Q0] (+ [Q0, Q1, Q2, Q3] with the forcing).

        The phi functions by the forward recurrence from expm1 (their series where
        lam tau is 0 or nearly): its errors in Q_j = tau^(j+1) phi_(j+1) are absolute,
        eps tau/|lam|^j, negligible against the terms they multiply.
        """
        R = self._real_setup(model)
        nt = len(taus)
        tc = np.array(taus, float).reshape(nt, 1)
        x = self.lam * tc
        Q = np.empty((5, nt, x.shape[1]), dtype=complex)
        lm = R["lam_min"]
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
            p = (p - _SERIES[j]) / xs
            tp = tp * tc
            Q[j + 1] = tp * p
        if len(tiny):                     # lam tau = 0 or nearly: the series
            ph = _phis(x[tiny])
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

    def propagators(self, model, taus, *, forcing=True):
        """For each step length tau: ``(Ptop, Pb)`` (arrays (len, 6n+2, m), (len, 5n+2, n)).

        ``Ptop @ X`` = [z_a, y_a, y'_a, G q_a, Sc q_a, a, F]: the predictor state
        ``z_a = Phi z + B0 F + sum_j d_j B_(j) (-b)`` and its evaluation rows, the
        vector a and the remainder F carried in X; ``Pb`` = the same rows of ``B1``
        (zero for the last two blocks). Each block is ``Re Vt f(tau lam) W`` with the
        phi functions from their series where |x| < 0.6 (:func:`_phis`). For the
        regular step, the kink rows and the dense output (computed once, kept).
        """
        R = self._real_setup(model)
        n, m = R["n"], R["m"]
        nt = len(taus)
        tc = np.array(taus, float).reshape(nt, 1)
        ph = _phis(self.lam * tc)
        E = ph[0]
        Q = [tc ** (j + 1) * ph[j + 1] for j in range(4)]
        Vt = R["Vt"]
        R4 = 4 * n + 2
        ptop = np.zeros((nt, 6 * n + 2, m))
        ptop[:, :R4, :2 * n] = (np.matmul(Vt[None] * E[:, None, :], self.Vinv)).real
        ptop[:, :R4, 2 * n:3 * n] = (np.matmul(Vt[None] * Q[0][:, None, :], self.Wn)).real
        if forcing:
            Qd = np.stack(Q, axis=2) * self.wb[None, :, None]                    # (len, 2n, 4)
            ptop[:, :R4, 3 * n + 3:] = np.matmul(Vt[None], Qd).real
        ptop[:, R4:] = R["const"]
        pb = np.zeros((nt, 5 * n + 2, n))
        pb[:, :R4] = (np.matmul(Vt[None] * Q[1][:, None, :], self.Wn)).real
        return ptop, pb

    def pec(self, model, h):
        """Fused regular step of length h (P(EC) ETD2RK): ``X_new = (1, alpha, beta, gamma) @ (M @ X).reshape(4, m)``.

        The blocks of M: A (coefficient 1) gives ``z_a - B1 F/h``, the 1, and the
        predictor's y, y' (in the slots of X that the next step reads); alpha, beta,
        gamma (the remainder's scalars at the predictor: cable force beyond linear,
        compression, theta'^2) multiply ``a``, ``G q_a``, ``Sc q_a`` into F and, through
        ``B1/h``, into z. The d columns carry the forcing's Taylor coefficients.
        """
        R = self._real_setup(model)
        M = R["pec"].get(h)
        if M is not None:
            return M
        n, m = R["n"], R["m"]
        ptop, pb = self._step_propagators(model, h)
        ptop, pb = ptop[0], pb[0]
        za = ptop[:2 * n]
        B1 = pb[:2 * n]
        gz, sz = ptop[2 * n + 2:3 * n + 2], ptop[3 * n + 2:4 * n + 2]
        M = np.zeros((4, m, m))
        M[0, :2 * n] = za
        M[0, :2 * n, 2 * n:3 * n] -= B1 / h
        M[0, 3 * n, 3 * n] = 1.0
        M[0, 3 * n + 1:3 * n + 3] = ptop[2 * n:2 * n + 2]
        M[1, :2 * n, 3 * n] = B1 @ model.a / h
        M[1, 2 * n:3 * n, 3 * n] = model.a
        M[2, :2 * n] = B1 @ gz / h
        M[2, 2 * n:3 * n] = gz
        M[3, :2 * n] = B1 @ sz / h
        M[3, 2 * n:3 * n] = sz
        M = np.ascontiguousarray(M.reshape(4 * m, m))
        R["pec"][h] = M
        return M

    def dense_kernel(self, model, offsets):
        """``[Za(s) | B1(s)]`` over the offsets s, split: (K, Kd) with ``z(s) = [z, F, slope] @ K + d @ Kd``.

        K: (4n, len(s) * 2n), the rows of z, F (the remainder carried in X) and the
        remainder's slope; Kd: (4, len(s) * 2n), the forcing's Taylor coefficients.
        """
        R = self._real_setup(model)
        key = np.asarray(offsets, float).tobytes()
        K = R["dense"].get(key)
        if K is not None:
            return K
        n = R["n"]
        ptop, pb = self.propagators(model, offsets)
        K = np.concatenate([ptop[:, :2 * n, :3 * n], pb[:, :2 * n], ptop[:, :2 * n, 3 * n + 3:]], axis=2)  # (u, 2n, 4n + 4)
        K = K.transpose(2, 0, 1).reshape(4 * n + 4, len(offsets) * 2 * n)
        K = (np.ascontiguousarray(K[:4 * n]), np.ascontiguousarray(K[4 * n:]))
        return _remember(R["dense"], key, K)


# ----------------------------------------------------------------------------------------------
@dataclass
class SimulationResult:
    """Outputs of :func:`simulate` (SI units; ``tip_m`` in the rotating frame)."""

    rig: Rig
    options: dict
    time_s: np.ndarray
    theta_rad: np.ndarray
    tip_m: np.ndarray
    d_rtp_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    axial_load_N: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    frames: dict
    modal_frequencies_hz: np.ndarray
    events: list = field(default_factory=list)
    steps: int = 0
    model: ModalModel | None = None

    @property
    def energy_J(self) -> np.ndarray:
        """Link + payload + cables energy [J] at the output samples (rotating frame)."""
        e = self.__dict__.get("_energy")
        if e is None:
            e = self.__dict__["_energy"] = self.model.energy(self.q, self.qd)
        return e

    def to_csv_rows(self):
        """Header and rows of the CSV of CONVENTIONS.md."""
        cols = [self.time_s, self.theta_rad, self.tip_m, self.d_rtp_m, self.tension1_N, self.tension2_N]
        return list(CSV_COLUMNS), np.column_stack(cols)

    def to_csv(self) -> str:
        header, rows = self.to_csv_rows()
        lines = [",".join(header)]
        lines += [",".join(f"{v:.10g}" for v in row) for row in rows]
        return "\n".join(lines) + "\n"

    def summary(self) -> dict:
        man_end = self.options.get("manoeuvre", {}).get("end", 0.0)
        free = self.time_s >= man_end
        f_free = free_vibration_frequency(self.time_s[free], self.tip_m[free])
        return {
            "peak_tip_m": float(np.max(np.abs(self.tip_m))) if self.tip_m.size else 0.0,
            "peak_d_rtp_m": float(np.max(np.abs(self.d_rtp_m))) if self.d_rtp_m.size else 0.0,
            "peak_tension1_N": float(np.max(self.tension1_N)) if self.tip_m.size else 0.0,
            "peak_tension2_N": float(np.max(self.tension2_N)) if self.tip_m.size else 0.0,
            "free_vibration_hz": f_free,
            "modal_frequencies_hz": self.modal_frequencies_hz.tolist(),
            "switch_events": len(self.events),
            "steps": self.steps,
        }

    def to_json(self, *, frames: bool = True) -> dict:
        out = {
            "params": self.rig.to_dict(),
            "options": self.options,
            "summary": self.summary(),
            "columns": list(CSV_COLUMNS),
            "time_s": self.time_s.tolist(),
            "theta_rad": self.theta_rad.tolist(),
            "tip_m": self.tip_m.tolist(),
            "d_rtp_m": self.d_rtp_m.tolist(),
            "tension1_N": self.tension1_N.tolist(),
            "tension2_N": self.tension2_N.tolist(),
            "axial_load_N": self.axial_load_N.tolist(),
        }
        if frames:
            out["frames"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.frames.items()}
        return out

    def to_json_text(self, **kw) -> str:
        return json.dumps(self.to_json(**kw), allow_nan=False)


def free_vibration_frequency(t, y) -> float | None:
    """Dominant frequency [Hz] of a record: Hann-windowed, zero-padded FFT peak, parabolic interpolation."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if t.size < 16:
        return None
    y = y - np.mean(y)
    if not np.any(y):
        return None
    w = np.hanning(y.size)
    nfft = 1 << int(np.ceil(np.log2(16 * y.size)))
    A = np.abs(np.fft.rfft(y * w, nfft))
    i = int(np.argmax(A[1:-1])) + 1
    a, b, c = np.log(A[i - 1:i + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    dt = (t[-1] - t[0]) / (t.size - 1)
    return float((i + shift) / (nfft * dt))


# ----------------------------------------------------------------------------------------------
def _check_positive(name, value, *, allow_zero=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(name, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value}")
    if allow_zero and value < 0 or not allow_zero and value <= 0:
        raise ParameterError(name, f"must be {'>=' if allow_zero else '>'} 0, got {value:g}")
    return value


_DEFAULT_STEP = 0.02
#: the default step's target: estimated error of the tip deflection (and of the free vibration's
#: amplitude after the motion) as a fraction of the peak tip deflection
_STEP_TOL = 2e-3
#: the finest step while the hub moves that the default step choice goes down to (h / 2^7)
_MIN_MOVE_STEP = _DEFAULT_STEP / 128


def _record_states(model, rec):
    """(times, states z (len, 2n)) at the starts of the step records of either integrator."""
    if isinstance(rec, dict):
        return rec["t"], rec["X"][:, :2 * model.n]
    rt, rtau, keys, regs, ETA, RC = rec
    Z = np.empty((rt.size, 2 * model.n))
    for key in np.unique(keys):
        sel = keys == key
        Z[sel] = (ETA[sel] @ regs[int(key)].V.T).real
    return rt, Z


def _step_error(model, fine, coarse, lo, *his, shift=0.0):
    """Estimated error of the run ``fine`` from the run ``coarse`` at twice its step, over [lo, hi].

    At the coarse run's records in [lo, hi] (times + ``shift``) the difference of the tip
    deflection, and of the free vibration's tip amplitude bound
    ``sum_i |a_i| sqrt(dq_i^2 + (dq'_i / w_i)^2)`` at the last of them; over 3 (the step is of
    second order: the fine run's error is about a third of the difference). Absolute [m]; one
    value for each hi given.
    """
    n = model.n
    tf, Zf = _record_states(model, fine)
    tc, Zc = _record_states(model, coarse)
    tc = tc + shift
    sel = np.flatnonzero((tc >= lo - 1e-9) & (tc <= max(his) + 1e-9))
    j = np.clip(np.searchsorted(tf, tc[sel] - 1e-9), 0, tf.size - 1)
    ok = np.abs(tf[j] - tc[sel]) < 1e-9
    sel, j = sel[ok], j[ok]
    out = []
    if sel.size:
        a = model.a
        dZ = Zc[sel] - Zf[j]
        dy = np.abs(dZ[:, :n] @ a)
        tcs = tc[sel]
    for hi in his:
        k = int(np.searchsorted(tcs, hi + 1e-9)) if sel.size else 0
        if k == 0:
            out.append(0.0)
            continue
        amp = np.sqrt(dZ[k - 1, :n] ** 2 + (dZ[k - 1, n:] / np.maximum(model.omega, 1e-12)) ** 2) @ np.abs(a)
        out.append(max(float(np.max(dy[:k])), float(amp)) / 3.0)
    return out[0] if len(out) == 1 else out


def _peak_tip(model, rec, lo, hi):
    t, Z = _record_states(model, rec)
    inside = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    return float(np.max(np.abs(Z[inside, :model.n] @ model.a))) if inside.any() else 0.0


def _choose_steps(model, man, z0, duration, h, integrate):
    """The default steps: h, and h / 2^j from the start of the motion to t_fine; by step doubling.

    ``integrate(man, z0, t_end, h, h_fine, t_fine, states_only=False) -> (records, events)``. The error of a run
    is estimated against a run at twice its step (:func:`_step_error`), in two parts: the
    fine phase [start, t_fine] (the motion, to begin with), at most 3/4 of ``_STEP_TOL``,
    and the free vibration after it at h: from the state at t_fine, one period of the first
    mode (two with damping below 0.046) at h against 2 h, the difference x 2/3 (measured: after a fast manoeuvre the 20 ms
    step's error in the free vibration is made in the first period and then stays, at 1.5-2
    times this difference's third; the 40 ms run is not yet in the second-order range); what
    the second period adds is taken for each period of the rest, falling as the first mode's
    amplitude (all of it without damping).
    Their sum at most ``_STEP_TOL``. Too large: the fine step is divided by 2^j (4^j >=
    estimate / tolerance, second order), or, if the free vibration's part is more than half,
    the fine phase is extended (its length after the motion doubled, plus the period) at a
    step below h. Errors as fractions of the peak |v(L)| in the motion.
    Returns ``(h_fine, t_fine, records, events, estimate)`` of the full run.
    """
    start = man.start
    t_f = min(duration, man.end)
    model._prefetch = (h, 2 * h)
    w1 = float(model.omega[0])
    window = min(5.0, 2 * h * max(1, math.ceil(math.pi / (w1 * h) - 1e-9)))      # the period, in 2 h steps
    rho = math.exp(-float(model.zeta[0]) * w1 * window)
    hold = Manoeuvre(profile="hold")
    diverged = []

    def attempt(*args):
        """A run, or None where it diverges (a step too long can make the compression buckle the link)."""
        try:
            return integrate(*args)
        except ParameterError as exc:
            diverged.append(exc)
            return None

    hf = h
    full = attempt(man, z0, duration, h, h, t_f)          # the first guess: h throughout
    cand, coarse = full, None
    while True:
        peak = _peak_tip(model, cand[0], start, t_f) if cand is not None else math.inf
        if peak <= 0.0:
            est_f = est_t = 0.0
            break
        if coarse is None and cand is not None:
            coarse = attempt(man, z0, t_f, h, 2 * hf, t_f, True)
        est_f = math.inf if coarse is None or cand is None else _step_error(model, cand[0], coarse[0], start, t_f) / peak
        est_t = 0.0
        if est_f <= 0.75 * _STEP_TOL and t_f < duration - 1e-9:
            # the free vibration after the fine phase at h: from the state at t_f, h against 2 h
            tt, Z = _record_states(model, cand[0])
            i = int(np.argmin(np.abs(tt - t_f)))
            rest = duration - t_f
            # (a second period to see the error grow only with little damping: with the default 0.052
            # the error after one, two or three periods was the same, measured for nine manoeuvres)
            w2 = min((2 if rho > 0.75 else 1) * window, rest)
            try:
                c2 = integrate(hold, Z[i], w2, 2 * h, 2 * h, 0.0, True)
                on_grid = abs(t_f / h - round(t_f / h)) < 1e-7 and cand is full and hf == h
                f2 = full if on_grid else integrate(hold, Z[i], w2, h, h, 0.0, True)
                t0 = t_f if on_grid else 0.0
                e1, e2 = _step_error(model, f2[0], c2[0], t0, t0 + min(window, rest), t0 + w2, shift=t0)
                # the error made in the second period, for the rest of the run: falling with the
                # amplitude, exp(-zeta_1 w_1 t), a factor rho a period (rho = 1 without damping)
                periods = max(0.0, (rest - w2) / window) if w2 > window * (1 + 1e-9) else 0.0
                extra = 0.0
                if periods > 0 and e2 > e1:
                    extra = (e2 - e1) * (periods if rho >= 1.0 else rho * (1 - rho ** periods) / (1 - rho))
                est_t = 2.0 * (e2 + extra) / peak
            except ParameterError:
                est_t = math.inf
            if est_f + est_t > _STEP_TOL and est_t > 0.5 * _STEP_TOL:
                t_f = min(duration, man.end + 2 * (t_f - man.end) + window)
                if hf >= h:
                    hf = h / 2
                cand, coarse, full = attempt(man, z0, t_f, h, hf, t_f, True), None, None
                continue
        if est_f <= 0.75 * _STEP_TOL and est_f + est_t <= _STEP_TOL:
            break
        if hf <= _MIN_MOVE_STEP * (1 + 1e-9):
            if cand is None:
                raise diverged[-1]
            raise ParameterError("max_step", f"the default step cannot resolve this manoeuvre (estimated error "
                                 f"{100 * est_f:.2g} % of the peak tip deflection at a {1e3 * hf:.3g} ms step): the "
                                 "cables' compression is near the link's buckling load; give a max_step to run it "
                                 "anyway, or a slower or smaller manoeuvre")
        j = 1 if not math.isfinite(est_f) else max(1, math.ceil(0.5 * math.log2(est_f / (0.75 * _STEP_TOL))))
        hn = max(hf / 2 ** j, _MIN_MOVE_STEP)
        prev = cand
        cand, full = attempt(man, z0, t_f, h, hn, t_f, True), None
        coarse = prev if abs(2 * hn - hf) < 1e-12 else None
        hf = hn
    if full is None:
        full = integrate(man, z0, duration, h, hf, t_f)
    return hf, t_f, full[0], full[1], est_f + est_t


def simulate(rig: Rig, *, duration: float = 6.0, fs: float = 1000.0, modes: int = 8,
             manoeuvre: Manoeuvre | None = None, profile: str | None = None, zeta=DEFAULT_ZETA,
             axial_softening: bool = True, centrifugal: bool = False, rotating_frame: bool = True,
             foreshortening: bool = False, drive: str = "angle", servo=(None, None), max_step: float | None = None,
             initial_tip: float | None = None, q0=None, qd0=None,
             frame_fps: float = 30.0, frame_points: int = 31, model: ModalModel | None = None) -> SimulationResult:
    """Simulate the rig through a manoeuvre and the free vibration after it.

    Parameters
    ----------
    rig : Rig
    duration : float
        Simulated time [s] from t = 0 (> 0).
    fs : float
        Output sample rate [Hz] (> 0); the integration step is independent.
    modes : int
        Number of modes (>= 1).
    manoeuvre, profile : the hub motion (default: quintic 0 -> 90 deg in 1 s);
        ``profile`` alone replaces the default's profile.
    zeta : float or sequence
        Modal damping ratios, in [0, 1).
    axial_softening : bool
        Geometric softening by the cables' compression (CONVENTIONS.md), default on.
    centrifugal : bool
        Centrifugal stiffening of the rotating beam (default off).
    rotating_frame : bool
        The ``- rho v theta'^2`` term (default on).
    foreshortening : bool
        Cable lengths from the foreshortened tip ``x = L - 1/2 int v'^2``
        (the potential form of the softening, exactly conservative; default
        off: the tip at ``(L, v(L))`` as CONVENTIONS.md states).
    drive : {"angle", "torque"}
        Prescribed hub angle, or a motor torque on Jm (feed-forward + PD servo
        ``servo = (kp [N m/rad], kd [N m s/rad])``, default a 20 Hz servo on the rigid inertia).
    max_step : float
        Integration step [s], the same throughout (switches cut steps). Default (None): 20 ms,
        and from the start of the motion a step h / 2^j for as long as needed to keep the
        estimated error of the tip deflection within 0.2 % of its peak (step doubling, see
        :func:`_choose_steps`; ``options["move_step"]``, ``["fine_step_until"]``,
        ``["step_error_estimate"]``); a ParameterError if even 20/128 ms does not.
    initial_tip, q0, qd0 :
        Initial deflection: mode 1 scaled to a tip deflection [m], or modal
        coordinates and velocities.
    frame_fps, frame_points : link-shape frames for the 3D scene.
    """
    duration = _check_positive("duration", duration)
    fs = _check_positive("fs", fs)
    frame_fps = _check_positive("frame_fps", frame_fps)
    if isinstance(frame_points, bool) or not isinstance(frame_points, (int, np.integer)) or frame_points < 2:
        raise ParameterError("frame_points", f"must be an integer >= 2, got {frame_points!r}")
    if duration * fs > 5e7:
        raise ParameterError("fs", f"{duration * fs:.3g} output samples is too many")
    if manoeuvre is None:
        manoeuvre = Manoeuvre() if profile is None else Manoeuvre(profile=profile)
    elif profile is not None:
        manoeuvre = Manoeuvre(**{**manoeuvre.to_dict(), "profile": profile})
    h = _DEFAULT_STEP if max_step is None else _check_positive("max_step", max_step)
    if h < 1e-6 or duration / h > 5e7:
        raise ParameterError("max_step", f"must be >= 1e-06 s and leave at most 5e7 steps, got {h:g}")
    if drive not in ("angle", "torque"):
        raise ParameterError("drive", f"must be 'angle' or 'torque', got {drive!r}")
    if model is None:
        model = ModalModel(rig, modes, zeta=zeta, axial_softening=axial_softening, centrifugal=centrifugal,
                           rotating_frame=rotating_frame, foreshortening=foreshortening)
    n = model.n
    z0 = np.zeros(2 * n)
    if q0 is not None:
        z0[:n] = np.asarray(q0, float)[:n]
    if qd0 is not None:
        z0[n:] = np.asarray(qd0, float)[:n]
    if initial_tip is not None:
        it = float(initial_tip)
        if not math.isfinite(it):
            raise ParameterError("initial_tip", f"must be finite, got {it}")
        z0[0] += it / model.a[0]
    if not np.all(np.isfinite(z0)):
        raise ParameterError("q0", "must be finite")
    # an explicit max_step is the step throughout; the default: 20 ms, finer while the hub moves if needed
    auto = max_step is None and drive == "angle" and manoeuvre.moving and manoeuvre.start < duration
    h_move = h

    options = {"duration": duration, "fs": fs, "modes": n, "manoeuvre": {**manoeuvre.to_dict(), "end": manoeuvre.end},
               "zeta": model.zeta.tolist(), "axial_softening": model.axial_softening,
               "foreshortening": model.foreshortening,
               "centrifugal": model.centrifugal, "rotating_frame": model.rotating_frame, "drive": drive,
               "max_step": h, "move_step": h_move}
    t_out = np.arange(int(math.floor(duration * fs + 1e-9)) + 1) / fs
    t_frames = np.arange(int(math.floor(duration * frame_fps + 1e-9)) + 1) / frame_fps
    if drive == "angle":
        general = model.foreshortening or _REFERENCE
        integrator = _integrate_etd if general else _integrate_fast
        if auto:
            h_move, t_fine, rec, events, est = _choose_steps(
                model, manoeuvre, z0, duration, h,
                lambda man, z, t_end, hh, hf, tf, part=False: (
                    _integrate_etd(model, man, z, t_end, hh, hf, tf) if general
                    else _integrate_fast(model, man, z, t_end, hh, hf, tf, states_only=part)))
            options["move_step"] = h_move
            options["fine_step_until"] = t_fine
            options["step_error_estimate"] = est
        else:
            rec, events = integrator(model, manoeuvre, z0, duration, h, h_move)
        if general:
            steps = rec
            Z_out = _dense(model, manoeuvre, steps, t_out)
            Z_fr = _dense(model, manoeuvre, steps, t_frames)
            nsteps = len(steps[0]) - 1
        else:
            Z_out = _dense_fast(model, rec, t_out, fs)
            Z_fr = _dense_fast(model, rec, t_frames, frame_fps)
            nsteps = len(rec["t"]) - 1
        theta_out = manoeuvre.theta(t_out)
        theta_fr = manoeuvre.theta(t_frames)
    else:
        kp, kd = servo
        sol, events, nsteps = _integrate_torque(model, manoeuvre, z0, duration, h, kp, kd)
        Y = sol.sol(t_out)
        Z_out, theta_out = Y[2:].T, Y[0]
        Yf = sol.sol(t_frames)
        Z_fr, theta_fr = Yf[2:].T, Yf[0]
        options["servo"] = list(_servo_gains(model, kp, kd))
    if not (np.isfinite(Z_out.sum()) and np.isfinite(Z_fr.sum())):       # (a sum is non-finite if any term is)
        raise ParameterError("rig", "the simulation diverges (non-finite state): a mode of this rig is unstable "
                             "or too soft for the small-deflection model")
    q, qd = Z_out[:, :n], Z_out[:, n:]
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    if not model.cables:
        P = np.zeros_like(y)
    elif model.foreshortening:
        P = T1 * x / l1 + T2 * x / l2
    else:
        P = (T1 / l1 + T2 / l2) * model.rig.L
    # payload centre and its ideal (rigid-link) location, rotating frame
    rig = model.rig
    psiL = _mm(q, model.r)
    xf = np.einsum("ij,ij->i", _mm(q, model.G), q)
    xf *= -0.5
    xf += rig.L
    w = y + rig.e * np.sin(psiL)
    dx = (rig.L + rig.e) - (xf + rig.e * np.cos(psiL))
    d_rtp = np.sqrt(w * w + dx * dx)
    d_rtp[w < 0] *= -1.0
    frames = _frames(model, Z_fr[:, :n], theta_fr, t_frames, frame_points)
    return SimulationResult(rig=rig, options=options, time_s=t_out, theta_rad=np.asarray(theta_out, float),
                            tip_m=y, d_rtp_m=d_rtp, tension1_N=T1, tension2_N=T2, axial_load_N=P,
                            q=q, qd=qd, frames=frames,
                            modal_frequencies_hz=model.omega / (2 * np.pi), events=events, steps=nsteps,
                            model=model)


def _frames(model, q, theta, t, npts):
    rig = model.rig
    s = np.linspace(0.0, rig.L, npts)
    cache = model.__dict__.setdefault("_frame_basis", {})
    if npts not in cache:
        cache[npts] = model.shapes(s)
    psi = cache[npts]                            # (n, npts)
    v = q @ psi                                  # (frames, npts)
    c, sn = np.cos(theta)[:, None], np.sin(theta)[:, None]
    X = s[None, :] * c - v * sn
    Y = s[None, :] * sn + v * c
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    anchor1 = np.column_stack([-rig.D * np.sin(theta), rig.D * np.cos(theta)])
    return {"time_s": t, "s_m": s, "theta_rad": theta, "v_m": v, "x_m": X, "y_m": Y,
            "tip_xy_m": np.column_stack([X[:, -1], Y[:, -1]]), "anchor1_xy_m": anchor1, "anchor2_xy_m": -anchor1,
            "tension1_N": T1, "tension2_N": T2}


# ----------------------------------------------------------------------------------------------
def _step_phases(man: Manoeuvre, t_end: float, h: float, h_move: float | None, t_fine: float | None):
    """``(h_move, t_fine, boundaries)``: the motion's step (default h) until ``t_fine`` (default the
    end of the motion), and the times no step straddles (start and end of the motion, t_fine, t_end,
    and a shaped command's ``breakpoints``, where its forcing changes polynomial: solver.shaping)."""
    h_move = h if h_move is None else h_move
    t_fine = man.end if t_fine is None else t_fine
    inner = getattr(man, "breakpoints", ())
    boundaries = sorted({b for b in (man.start, man.end, t_fine, *inner) if 0.0 < b < t_end} | {t_end})
    return h_move, t_fine, boundaries


def _next_step(man: Manoeuvre, t: float, boundary: float, h: float, h_move: float, t_fine: float):
    """``(hs, tau)``: the step of the phase at ``t`` and the step taken from ``t``. Steps stay on the
    phase's global grid j hs (an event's remainder step ends on it) and end at ``boundary`` when it
    comes first (passed within 1e-12 as the boundaries are)."""
    hs = h_move if (man.moving and man.start <= t < t_fine - 1e-12) else h
    grid_next = hs * math.floor(t / hs + 1e-7) + hs
    tau = min(hs, boundary - t, grid_next - t)
    if boundary - (t + tau) < 1e-9:
        tau = boundary - t
    if abs(tau - hs) < 1e-12:
        tau = hs
    return hs, tau


# ----------------------------------------------------------------------------------------------
def _integrate_etd(model: ModalModel, man: Manoeuvre, z0, t_end, h, h_move=None, t_fine=None):
    """ETD2RK (P(EC) on regular steps) with located taut/slack switches; step records and events.

    The linear part of a regime depends only on how many cables are taut
    (each taut cable adds the same Hessian at q = 0). With ``T0 = 0`` every
    state uses the one-cable linearisation (both give ``k D^2/l0^2``) and the
    cables swap where v(L) crosses 0: the step is cut there, no new regime.
    With ``T0 > 0`` the stiffness jumps when a cable slackens: the switch is
    located on the cubic Hermite interpolant of ``g_i = T0 + k (l_i - l0)``,
    the step is cut there and continues in the new regime.

    Each record holds the step's start, length, regime, state eta and the
    coefficients C_j of the remainder-plus-forcing polynomial, so that
    ``eta(s) = phi_0(s L) eta + sum_j C_j s^(j+1) phi_(j+1)(s L)`` anywhere in the step.
    ``h_move`` (h / 2^j, default h): the step from the start of the motion to ``t_fine``, as in
    :func:`_integrate_fast`.
    """
    h_move, t_fine, boundaries = _step_phases(man, t_end, h, h_move, t_fine)
    n = model.n
    rig = model.rig
    L, D, k, T0, l0 = rig.L, rig.D, rig.k, rig.T0, model.l0
    soft = model.axial_softening
    fsh = model.foreshortening
    cables = model.cables
    spin = model.rotating_frame or model.centrifugal
    track = cables and (T0 > 0 or fsh)
    # exponential AB4 weights: C = AB @ [nu_n, nu_n-1, nu_n-2, nu_n-3]
    nodes = -h * np.arange(4)
    vand = nodes[:, None] ** np.arange(4)[None, :]
    AB = np.diag([1.0, 1.0, 2.0, 6.0]) @ np.linalg.inv(vand)          # (4 coefficients, 4 history)

    rates = man.rate   # theta'(t) of one time

    def evaluate_general(reg, eta, t):
        """(remainder nu in eigen-coordinates, g1, g2, g1', g2') at state eta of regime reg."""
        u = (reg.big @ eta).real
        q = u[:n]
        y = u[n]
        Gq = u[n + 1:2 * n + 1]
        N = u[2 * n + 1:3 * n + 1]                  # + K_r q
        if spin:
            w = rates(t)
            if w != 0.0:
                N = N + (w * w) * u[3 * n + 1:4 * n + 1]
        if cables:
            x = L - 0.5 * float(q @ Gq) if fsh else L
            d1, d2 = y - D, y + D
            l1, l2 = math.sqrt(x * x + d1 * d1), math.sqrt(x * x + d2 * d2)
            g1, g2 = T0 + k * (l1 - l0), T0 + k * (l2 - l0)
            T1, T2 = (g1 if g1 > 0 else 0.0), (g2 if g2 > 0 else 0.0)
            cy = T1 * d1 / l1 + T2 * d2 / l2
            if soft:
                N = N + (T1 * x / l1 + T2 * x / l2) * Gq
            nu = reg.Wn @ N - cy * reg.wa
            if track:
                yd = u[4 * n + 1]
                xd = -float(Gq @ u[4 * n + 2:]) if fsh else 0.0
                return nu, g1, g2, k * (x * xd + d1 * yd) / l1, k * (x * xd + d2 * yd) / l2
            # T0 = 0: the cables swap where v(L) crosses 0 (cable 1 taut for v(L) < 0)
            yd = u[4 * n + 1]
            return nu, -y, y, -yd, yd
        return reg.Wn @ N, -1.0, -1.0, 0.0, 0.0

    def evaluate_fast(reg, eta, t):
        """As ``evaluate`` for the tip at (L, v(L)): everything through y = v(L) and eta-space matrices."""
        y = (reg.ca @ eta).real
        if spin:
            w = rates(t)
        else:
            w = 0.0
        if cables:
            d1, d2 = y - D, y + D
            l1, l2 = math.sqrt(L * L + d1 * d1), math.sqrt(L * L + d2 * d2)
            g1, g2 = T0 + k * (l1 - l0), T0 + k * (l2 - l0)
            T1, T2 = (g1 if g1 > 0 else 0.0), (g2 if g2 > 0 else 0.0)
            cy = T1 * d1 / l1 + T2 * d2 / l2
            nu = (reg.kappa * y - cy) * reg.wa
            if soft:
                nu = nu + ((T1 * L / l1 + T2 * L / l2) - reg.mu) * (reg.MG @ eta)
            if w != 0.0:
                nu = nu + (w * w) * (reg.MS @ eta)
            yd = (reg.cv @ eta).real
            if track:
                return nu, g1, g2, k * d1 * yd / l1, k * d2 * yd / l2
            return nu, -y, y, -yd, yd
        nu = (reg.MS @ eta) * (w * w)
        return nu, -1.0, -1.0, 0.0, 0.0

    def rk2(reg, eta, nu0, t, tau, d):
        """ETD2RK step: (eta at t + tau, C coefficients (4, 2n))."""
        E, Q = reg.consts(tau)
        C = np.zeros((4, 2 * n), dtype=complex)
        C[0] = nu0
        eta_a = E * eta + Q[0] * nu0
        if d is not None:
            C += np.outer(d, reg.wb)
            eta_a = eta_a + (d @ Q) * reg.wb
        ev_a = evaluate(reg, eta_a, t + tau)
        slope = (ev_a[0] - nu0) / tau
        C[1] += slope
        return eta_a + Q[1] * slope, C, ev_a

    # the tip at (L, v(L)): the same results with fewer operations
    evaluate = evaluate_general if fsh else evaluate_fast
    cap = int(t_end / h) + 64
    R_t, R_tau, R_key = np.empty(cap), np.empty(cap), np.empty(cap, dtype=int)
    R_eta = np.empty((cap, 2 * n), dtype=complex)
    R_C = np.empty((cap, 4, 2 * n), dtype=complex)
    nrec = 0

    def record(t, tau, reg, eta, C):
        nonlocal nrec, cap, R_t, R_tau, R_key, R_eta, R_C
        if nrec == cap:
            cap *= 2
            R_t, R_tau, R_key = (np.resize(a, cap) for a in (R_t, R_tau, R_key))
            R_eta = np.resize(R_eta, (cap, 2 * n))
            R_C = np.resize(R_C, (cap, 4, 2 * n))
        R_t[nrec] = t; R_tau[nrec] = tau; R_key[nrec] = reg.count
        R_eta[nrec] = eta; R_C[nrec] = C
        nrec += 1

    def n_taut(g1, g2):
        return int(g1 > 0) + int(g2 > 0)

    def lin_key(count):
        return (1 if cables else 0) if not track else count

    def regime(c):
        r = model.regime(c)
        r.set_step(h)
        return r

    reg = regime(lin_key(0))
    reg = regime(lin_key(n_taut(*evaluate(reg, reg.Vinv @ z0, 0.0)[1:3])))
    eta = reg.Vinv @ z0
    nu0, g1, g2, gd1, gd2 = evaluate(reg, eta, 0.0)
    taut = [g1 > 0, g2 > 0]
    hist = [nu0]                          # remainders at the last regular grid points, newest first

    events = []
    lim_g = (T0 + k * L + 1.0) if track else L        # |switching function| beyond this: |v(L)| > L
    t = 0.0
    bi = 0
    guard = 0
    while t < t_end - 1e-12:
        while boundaries[bi] <= t + 1e-12:
            bi += 1
        hs, tau = _next_step(man, t, boundaries[bi], h, h_move, t_fine)
        d = man.acceleration_derivatives(t)
        d = np.array(d) if (d[0] or d[1] or d[2] or d[3]) else None
        if _MULTISTEP and tau == h and hs == h and len(hist) >= 4:
            C = AB @ np.array(hist[:4])
            if d is not None:
                C += d[:, None] * reg.wb[None, :]
            eta_n = reg.E * eta + (reg.Q * C).sum(axis=0)
        else:
            eta_n, C, ev_a = rk2(reg, eta, nu0, t, tau, d)
        if _PEC and tau == hs:
            # P(EC): the remainder at the predictor's end stands for the step's end (O(h^3) per step)
            nu_n, g1n, g2n, gd1n, gd2n = ev_a
        else:
            nu_n, g1n, g2n, gd1n, gd2n = evaluate(reg, eta_n, t + tau)
        if cables and not (abs(g1n) < lim_g and abs(g2n) < lim_g):
            raise _diverged(t)
        if cables and ((g1n > 0) != taut[0] or (g2n > 0) != taut[1]):
            root, i = _first_switch(((g1, g1n, gd1, gd1n), (g2, g2n, gd2, gd2n)), taut, tau)
            if root > 1e-10:
                # the constants of the cut step and of the remainder to the grid, in one go
                t_e = t + root
                rem = hs * math.floor(t_e / hs + 1e-7) + hs - t_e
                reg.prepare(root, rem)
                eta_e, C_e, _ = rk2(reg, eta, nu0, t, root, d)
                record(t, root, reg, eta, C_e)
                t += root
                eta_here = eta_e
                guard = 0
            else:
                eta_here = eta
                guard += 1
                if guard > 100:
                    raise RuntimeError("taut/slack switching does not settle")
            if track:
                taut = _switched(taut, [taut[j] != (j == i) for j in (0, 1)], t, events)   # cable i flips
            else:
                yd = None if root <= 1e-10 else (reg.cv @ eta_e).real
                taut = _switched(taut, _swap_states(g1n, g2n, yd), t, events)
            new_reg = regime(lin_key(taut[0] + taut[1]))
            if new_reg is not reg:
                eta_here = new_reg.Vinv @ (reg.V @ eta_here).real
                reg = new_reg
            eta = eta_here
            nu0, g1, g2, gd1, gd2 = evaluate(reg, eta, t)
            hist = [nu0]
            continue
        record(t, tau, reg, eta, C)
        t += tau
        eta, nu0, g1, g2, gd1, gd2 = eta_n, nu_n, g1n, g2n, gd1n, gd2n
        if tau == hs:
            hist.insert(0, nu0)
            del hist[4:]
        else:
            hist = [nu0]
    C = np.zeros((4, 2 * n), dtype=complex)
    C[0] = nu0
    record(t, 0.0, reg, eta, C)
    k_ = nrec
    return (R_t[:k_], R_tau[:k_], R_key[:k_], dict(model._regimes), R_eta[:k_], R_C[:k_]), events


def _diverged(t: float) -> ParameterError:
    """The error of a run whose tip went beyond the link's length at time ``t`` [s]."""
    return ParameterError("cables", f"the motion diverges at t = {t:.3g} s (tip beyond the link's length): the cables' "
                          "compression buckles the link in this small-deflection model; lower k or T0, or leave "
                          "the compression out (axial_softening off)")


def _swap_states(g1, g2, yd):
    """Cable states after a T0 = 0 swap with the tip at (L, v(L)): the cables swap where v(L) = 0,
    both at once, to the side v(L) is heading (cable 1 taut for v(L) < 0); at the step's start
    (``yd`` None) the tensions before clipping at the step's end decide."""
    return [g1 > 0, g2 > 0] if yd is None else [yd < 0, yd > 0]


def _switched(taut, new, t, events):
    """``new`` cable states, each change at time ``t`` appended to ``events`` as ``(t, cable, taut)``."""
    for j in (0, 1):
        if new[j] != taut[j]:
            events.append((t, j + 1, new[j]))
    return new


def _first_switch(ends, taut, tau):
    """``(offset, cable)`` of the earliest taut/slack switch in a step of length ``tau``; ``ends`` per
    cable ``(g_start, g_end, g'_start, g'_end)`` (tension before clipping), ``taut`` the states at the start."""
    best = None
    for i, (ga, gb, va, vb) in enumerate(ends):
        if (gb > 0) == taut[i]:
            continue
        root = _hermite_root(ga, gb, va, vb, tau) if (ga > 0) != (gb > 0) else 0.0
        if best is None or root < best[0]:
            best = (root, i)
    return best


def _hermite_root(ga, gb, va, vb, tau):
    """First root in [0, tau] of the cubic Hermite interpolant of g (values ga, gb, slopes va, vb)."""
    ma, mb = va * tau, vb * tau
    c0, c1 = ga, ma
    c2 = 3 * (gb - ga) - 2 * ma - mb
    c3 = 2 * (ga - gb) + ma + mb
    lo, hi = 0.0, 1.0                     # g(lo) on ga's side, g(hi) on gb's side
    u = ga / (ga - gb) if ga != gb else 0.5
    for _ in range(30):
        f = ((c3 * u + c2) * u + c1) * u + c0
        if f == 0.0:
            break
        if (f > 0) == (ga > 0):
            lo = u
        else:
            hi = u
        df = (3 * c3 * u + 2 * c2) * u + c1
        un = u - f / df if df != 0 else 0.5 * (lo + hi)
        # converged first: a Newton step that lands on the bracket's end it just moved is the root,
        # not a reason to bisect away from it (that cost up to 1e-8 tau)
        if abs(un - u) < 1e-14:
            u = min(max(un, lo), hi)
            break
        if not lo < un < hi:
            un = 0.5 * (lo + hi)
        u = un
    return float(min(max(u, 0.0), 1.0) * tau)


def _dense(model, man, steps, t_query):
    """States z (len(t), 2n) at ``t_query`` from the step records (exact propagator over the sub-step).

    ``eta(s) = phi_0(s lam) eta + sum_j C_j s^(j+1) phi_(j+1)(s lam)``. Queries in
    regular steps share a few offsets into their step: one matrix product per
    regime; the others (in steps cut by a switch) are evaluated one by one.
    """
    rt, rtau, keys, regs, ETA, RC = steps
    n = model.n
    idx = np.clip(np.searchsorted(rt, t_query, side="right") - 1, 0, len(rt) - 1)
    tau = rtau[idx]
    s = np.minimum(t_query - rt[idx], tau)
    out = np.empty((t_query.size, 2 * n))
    kq = keys[idx]
    h_reg = np.max(rtau) if rtau.size else 0.0
    # records that start on the step grid share the offsets of the queries into them
    on_grid = np.abs(rt / h_reg - np.round(rt / h_reg)) < 1e-7 if h_reg > 0 else np.ones(rt.size, bool)
    grid_q = on_grid[idx]
    for key, reg in regs.items():
        sel = kq == key
        if not np.any(sel):
            continue
        VT = reg.V.T
        jr = np.flatnonzero(sel & grid_q)
        if jr.size:
            s_u, inv = np.unique(np.round(s[jr] * 1e12) / 1e12, return_inverse=True)
            ph = _phis(reg.lam[None, :] * s_u[:, None])                       # (5, m, 2n)
            su = s_u[:, None]
            m = len(s_u)
            rec_u, rec_inv = np.unique(idx[jr], return_inverse=True)
            # eta, C0, C1 for every record; C2, C3 (the forcing's higher terms) only where they are not 0
            Mu = np.concatenate([(su ** j * ph[j])[:, :, None] * VT[None] for j in range(3)], axis=1)  # (m, 6n, 2n)
            X = np.concatenate([ETA[rec_u], RC[rec_u, 0], RC[rec_u, 1]], axis=1)
            full = (X @ Mu.transpose(1, 0, 2).reshape(6 * n, m * 2 * n)).reshape(len(rec_u), m, 2 * n)
            hi = np.flatnonzero(np.any(RC[rec_u, 2:] != 0, axis=(1, 2)))
            if hi.size:
                Mh = np.concatenate([(su ** j * ph[j])[:, :, None] * VT[None] for j in (3, 4)], axis=1)
                Xh = RC[rec_u[hi], 2:].reshape(hi.size, 4 * n)
                full[hi] += (Xh @ Mh.transpose(1, 0, 2).reshape(4 * n, m * 2 * n)).reshape(hi.size, m, 2 * n)
            out[jr] = full[rec_inv, inv].real
        jo = np.flatnonzero(sel & ~grid_q)
        if jo.size:
            so = s[jo][:, None]
            ph = _phis(reg.lam[None, :] * so)
            ii = idx[jo]
            e = ph[0] * ETA[ii]
            for j in range(4):
                e = e + RC[ii, j] * (so ** (j + 1) * ph[j + 1])
            out[jo] = (e @ VT).real
    return out


# ----------------------------------------------------------------------------------------------
def _integrate_fast(model: ModalModel, man: Manoeuvre, z0, t_end, h, h_move=None, t_fine=None, states_only=False):
    """The ETD2RK of :func:`_integrate_etd` (same steps and switch location) in real coordinates.

    For the tip at (L, v(L)) the remainder is ``F = alpha(y) a + beta(y) G q + gamma(t) Sc q``:
    the state enters only through y = v(L) (cable force beyond linear, compression) besides
    linear maps. A regular step is then one product of a precomputed matrix with the state
    vector X (the predictor, its y and y', and every vector of the corrector, see
    :meth:`_Regime.pec`), the cables in scalar arithmetic, and one combination with the
    coefficients (1, alpha, beta, gamma). A T0 = 0 swap in the hold is taken through the
    step (:func:`kinked_step` inside: the remainder piecewise linear through 0 at the
    located swap). The other switches (T0 > 0, during the hub motion, grazing) cut the step
    as :func:`_integrate_etd` does: the cut steps (and steps to the ends of the motion off
    the grid) run in the eigenbasis with the phi functions of their own length
    (:meth:`_Regime.step_consts`) and evaluate the remainder at their end.

    ``h_move`` (default h; h / 2^j) is the step from the start of the motion to ``t_fine``
    (default: its end; a boundary of the steps), on its own grid j h_move (a refinement of the
    grid of h): the steps to the end of that phase and back to the grid of h are off-grid
    steps as any other.

    Returns ``(records, events)``; records: dict of arrays ``t, tau, key, X, slope`` (the
    remainder's slope over each step), the steps taken through a swap (``kinks``: index,
    offset of the swap, jump of the slope there) and the regimes, for :func:`_dense_fast`;
    with ``states_only`` only ``t`` and ``X`` (for the default step choice's comparisons).
    """
    h_move, t_fine, boundaries = _step_phases(man, t_end, h, h_move, t_fine)
    n = model.n
    rig = model.rig
    L, D, k, T0, l0 = rig.L, rig.D, rig.k, rig.T0, model.l0
    LL = L * L
    soft = model.axial_softening
    cables = model.cables
    spin = model.rotating_frame or model.centrifugal
    track = cables and T0 > 0
    m = 3 * n + 7
    iy = 3 * n + 1                       # slots of X: y, y' (X[iy], X[iy + 1]); d: X[id_:]
    id_ = 3 * n + 3
    jy = 2 * n                           # rows of a general step's U: y, y'
    lim_g = (T0 + k * L + 1.0) if track else L
    moving_man = man.moving
    m_start, m_end = man.start, man.end
    accel = man.acceleration_derivatives

    rates = man.rate   # theta'(t) of one time

    def gamma_at(t):
        if not spin:
            return 0.0
        w = rates(t)
        return w * w

    def scalars(reg, y):
        """alpha, beta (remainder's coefficients of a and G q) and g1, g2 (tensions before clipping)."""
        if not cables:
            return 0.0, 0.0, -1.0, -1.0
        d1, d2 = y - D, y + D
        l1, l2 = math.sqrt(LL + d1 * d1), math.sqrt(LL + d2 * d2)
        g1, g2 = T0 + k * (l1 - l0), T0 + k * (l2 - l0)
        T1, T2 = (g1 if g1 > 0 else 0.0), (g2 if g2 > 0 else 0.0)
        alpha = reg.kappa * y - (T1 * d1 / l1 + T2 * d2 / l2)
        beta = (T1 * L / l1 + T2 * L / l2 - reg.mu) if soft else 0.0
        return alpha, beta, g1, g2

    def switching(y, yd, g1, g2):
        """(g1, g2, g1', g2'): the tensions before clipping (T0 > 0) or -y, y (T0 = 0: the swap at v(L) = 0)."""
        if track:
            d1, d2 = y - D, y + D
            return g1, g2, k * d1 * yd / math.sqrt(LL + d1 * d1), k * d2 * yd / math.sqrt(LL + d2 * d2)
        return -y, y, -yd, yd

    a_vec = model.a
    n2 = 2 * n
    r4 = 4 * n + 2
    tail = (0.0, 0.0, 0.0, 0.0)

    def state(reg, u, t):
        """X from the rows [z, y, y', G q, Sc q] at time t (the remainder evaluated there)."""
        y, yd = u[jy:jy + 2].tolist()
        alpha, beta, g1, g2 = scalars(reg, y)
        F = np.array((beta, gamma_at(t))).dot(u[jy + 2:].reshape(2, n)) + alpha * a_vec
        return np.concatenate((u[:n2], F, (1.0, y, yd) + tail)), (y, yd, g1, g2)

    def evaluate_z(reg, z, t):
        return state(reg, reg._real_setup(model)["ev"].dot(z), t)

    const_cache = {}

    def consts(reg, tau, moving):
        C = const_cache.get((reg.count, tau))
        if C is None:
            C = reg.step_consts(model, [tau], forcing=moving)[0]
        return C

    kink_rows = {}

    def kinked_step(reg, X, r, h):
        """The step [t, t + h] with the remainder through 0 at t + r: (X_new, y and y' predicted)."""
        K = kink_rows.get((reg.count, h))
        if K is None:
            R = reg._real
            # Re sum_k Q1_k Vt_k Wn_k^T as one real product: rows (Re, -Im) of each rank-one term, interleaved
            # as the (re, im) pairs of Q1 viewed as floats (kept with the regime: independent of the step)
            if n > 16:                                           # (its size grows as n^3)
                Ti = None
            elif "kink_Ti" in R:
                Ti = R["kink_Ti"]
            else:
                T = (R["Vte"][:r4].T[:, :, None] * reg.Wn[:, None, :]).reshape(n2, r4 * n)
                Ti = np.empty((2 * n2, r4 * n))
                Ti[0::2], Ti[1::2] = T.real, -T.imag
                R["kink_Ti"] = Ti
            K = kink_rows[(reg.count, h)] = (reg.kink(model, h), Ti, reg.lam, 1.0 / reg.lam ** 2, R["Vte"][:r4], reg.Wn)
        MK, Ti, lam, ilam2, Vt, Wn = K
        UK = MK.dot(X).reshape(2, r4)
        tau2 = h - r
        # Q1(tau2) = (exp(lam tau2) - 1 - lam tau2)/lam^2 (its cancellation: eps/|lam|^2 absolute, nothing)
        x = lam * tau2
        q1 = np.exp(x)
        q1 -= x
        q1 -= 1.0
        q1 *= ilam2
        if Ti is not None:
            Bt = q1.view(float).dot(Ti).reshape(r4, n)            # rows of B1(h - r)
        else:
            Bt = (Vt * q1).dot(Wn).real
        pred = UK[0] + (Bt.dot(X[n2:3 * n]) - UK[1]) * (1.0 / r)
        ya = pred.item(jy)
        alpha, beta, _, _ = scalars(reg, ya)
        Fa = beta * pred[jy + 2:jy + 2 + n] + alpha * a_vec
        z = pred[:n2] + Bt[:n2].dot(Fa) * (1.0 / tau2)
        return np.concatenate((z, Fa, (1.0, ya, pred.item(jy + 1)) + tail)), ya

    def general_step(reg, X, t, tau, C):
        """ETD2RK over tau from X (d set) in the eigenbasis, remainder evaluated at the end.

        Returns (X_new, end values, the remainder's slope in eigen-coordinates)."""
        R = reg._real
        f, Q1 = C
        w = R["VW"][:len(f) * n2].dot(X).reshape(len(f), n2)      # eta, nu (and the forcing's d_j wb)
        eta_a = (f * w).sum(axis=0)
        u = R["Vte"].dot(eta_a)                                   # z, y, y', G q, Sc q; then MG, MS (eta)
        alpha, beta, g1, g2 = scalars(reg, float(u[jy].real))
        s_eta = (np.array((beta, gamma_at(t + tau))).dot(u[r4:].reshape(2, n2)) + alpha * reg.wa - w[1]) * (1.0 / tau)
        u2 = R["Vte"][:r4].dot(eta_a + Q1 * s_eta).real
        X_new, vals = state(reg, u2, t + tau)
        return X_new, vals, s_eta

    one = not track and cables              # T0 = 0: one cable taut, the one on the far side of v(L)
    pec_mats = {}
    U4, U3 = np.empty(4 * m), np.empty(3 * m)             # a regular step's products, overwritten each step
    U4v, U3v = U4.reshape(4, m), U3.reshape(3, m)
    c4, c3 = np.ones(4), np.ones(3)                       # its coefficients (1, alpha, beta, gamma)
    rec_t, rec_tau, rec_key, rec_X = [], [], [], []
    kinks = {}                            # record index -> (offset of the swap, state at the step's end)
    slopes = {}                           # record index -> slope, for the steps with an end evaluation

    def lin_key(count):
        return (1 if cables else 0) if not track else count

    reg = model.regime(lin_key(0))
    _, v0 = evaluate_z(reg, z0, 0.0)
    reg = model.regime(lin_key(int(v0[2] > 0) + int(v0[3] > 0)))
    X, (y0, yd0, g1, g2) = evaluate_z(reg, z0, 0.0)
    taut = [g1 > 0, g2 > 0]
    events = []
    t = 0.0
    bi = 0
    guard = 0
    while t < t_end - 1e-12:
        while boundaries[bi] <= t + 1e-12:
            bi += 1
        b = boundaries[bi]
        moving = moving_man and m_start <= t < m_end
        hs, tau = _next_step(man, t, b, h, h_move, t_fine)
        if tau == hs:
            # ---- regular steps on the grid: one product, scalar cables, one combination each
            pm = pec_mats.get((reg.count, hs))
            if pm is None:
                M = reg.pec(model, hs)
                pm = pec_mats[(reg.count, hs)] = (M, M[:3 * m])
            M, M3 = pm
            key = reg.count
            j = round(t / hs)
            kappa, mu = reg.kappa, reg.mu
            t1, t2 = taut
            cut = None
            blim = b - 1e-9
            kink_ok = one and not moving and _KINK
            while True:
                tj = j * hs
                tn = tj + hs
                if moving:
                    X[id_:] = accel(tj)
                    gam = gamma_at(tn)
                else:
                    gam = 0.0
                if gam:
                    U = M.dot(X, out=U4)
                else:
                    U = M3.dot(X, out=U3)
                ya = U.item(iy)
                if one:
                    if ya < 0.0:
                        d1 = ya - D
                        l1 = math.sqrt(LL + d1 * d1)
                        T1 = k * (l1 - l0)
                        if T1 < 0.0:
                            T1 = 0.0
                        alpha = kappa * ya - T1 * d1 / l1
                        beta = T1 * L / l1 if soft else 0.0
                    elif ya > 0.0:
                        d2 = ya + D
                        l2 = math.sqrt(LL + d2 * d2)
                        T2 = k * (l2 - l0)
                        if T2 < 0.0:
                            T2 = 0.0
                        alpha = kappa * ya - T2 * d2 / l2
                        beta = T2 * L / l2 if soft else 0.0
                    else:
                        alpha = beta = 0.0
                    if not abs(ya) < L:
                        raise _diverged(tj)
                    if (ya < 0.0) != t1 or (ya > 0.0) != t2:
                        yda = U.item(iy + 1)
                        if kink_ok:
                            # T0 = 0 in the hold: the remainder is 0 where v(L) = 0 (no cable stretched, no
                            # compression), so the step takes it piecewise linear through 0 at the located
                            # swap: no cut (see kinked_step); else (grazing, edge cases) cut as in general
                            y_s, yd_s = X.item(iy), X.item(iy + 1)
                            if (y_s > 0.0) != (ya > 0.0) and (y_s < 0.0) != (ya < 0.0):
                                root = _hermite_root(y_s, ya, yd_s, yda, hs)
                                if 1e-6 * hs < root < (1 - 1e-6) * hs:
                                    u = root / hs
                                    ma, mb = yd_s * hs, yda * hs
                                    rate = ma + (6 * (ya - y_s) - 4 * ma - 2 * mb) * u \
                                        + 3 * (2 * (y_s - ya) + ma + mb) * u * u
                                    X_n, yk = kinked_step(reg, X, root, hs) if rate != 0.0 else (None, 0.0)
                                    if yk != 0.0 and (yk > 0.0) == (rate > 0.0):
                                        if not abs(yk) < L:
                                            raise _diverged(tj)
                                        n1, n2_ = rate < 0.0, rate > 0.0
                                        if n1 != t1:
                                            events.append((tj + root, 1, n1))
                                        if n2_ != t2:
                                            events.append((tj + root, 2, n2_))
                                        t1, t2 = n1, n2_
                                        kinks[len(rec_t)] = (root, X_n)
                                        rec_t.append(tj)
                                        rec_X.append(X)
                                        X = X_n
                                        j += 1
                                        if tn + hs > blim and abs(b - tn - hs) >= 1e-12:
                                            break
                                        continue
                        cut = (tj, ya, yda, -ya, ya)
                        break
                elif cables:
                    d1, d2 = ya - D, ya + D
                    l1, l2 = math.sqrt(LL + d1 * d1), math.sqrt(LL + d2 * d2)
                    g1n, g2n = T0 + k * (l1 - l0), T0 + k * (l2 - l0)
                    T1 = g1n if g1n > 0 else 0.0
                    T2 = g2n if g2n > 0 else 0.0
                    alpha = kappa * ya - (T1 * d1 / l1 + T2 * d2 / l2)
                    beta = (T1 * L / l1 + T2 * L / l2 - mu) if soft else 0.0
                    if not (abs(g1n) < lim_g and abs(g2n) < lim_g):
                        raise _diverged(tj)
                    if (g1n > 0) != t1 or (g2n > 0) != t2:
                        cut = (tj, ya, U.item(iy + 1), g1n, g2n)
                        break
                else:
                    alpha = beta = 0.0
                rec_t.append(tj)
                rec_X.append(X)
                if gam:
                    c4[1] = alpha
                    c4[2] = beta
                    c4[3] = gam
                    X = c4.dot(U4v)
                else:
                    c3[1] = alpha
                    c3[2] = beta
                    X = c3.dot(U3v)
                j += 1
                # the next step is regular if it ends on the grid before the next boundary (the ends of
                # the motion and of the simulation are boundaries)
                if tn + hs > blim and abs(b - tn - hs) >= 1e-12:
                    break
            taut = [t1, t2]
            nreg = len(rec_t) - len(rec_tau)
            rec_tau.extend([hs] * nreg)
            rec_key.extend([key] * nreg)
            if cut is None:
                t = j * hs
                guard = 0
                continue
            t, ya, yda, g1n, g2n = cut
            gb = switching(ya, yda, g1n, g2n)
        else:
            # ---- a step off the grid (after a switch, or to a boundary of the motion)
            if moving:
                X = X.copy()
                X[id_:] = accel(t)
            X_n, (ya, yda, g1n, g2n), slope = general_step(reg, X, t, tau, consts(reg, tau, moving))
            if cables:
                gb = switching(ya, yda, g1n, g2n)
                if not (abs(gb[0]) < lim_g and abs(gb[1]) < lim_g):
                    raise _diverged(t)
            if not cables or ((gb[0] > 0) == taut[0] and (gb[1] > 0) == taut[1]):
                slopes[len(rec_t)] = (reg, slope)
                rec_t.append(t); rec_tau.append(tau); rec_key.append(reg.count); rec_X.append(X)
                t += tau
                X = X_n
                guard = 0
                continue
        # ---- a switch inside the step [t, t + tau] from X: locate it, cut the step there
        y_s, yd_s = X[iy:iy + 2].tolist()
        _, _, g1s, g2s = scalars(reg, y_s)
        ga = switching(y_s, yd_s, g1s, g2s)
        root, i = _first_switch(((ga[0], gb[0], ga[2], gb[2]), (ga[1], gb[1], ga[3], gb[3])), taut, tau)
        if root > 1e-10:
            t_e = t + root
            # the constants of the cut step and (T0 = 0: same regime) of the remainder to the grid, in one go
            rem = hs * math.floor(t_e / hs + 1e-7) + hs - t_e
            taus = [root] + ([rem] if rem > 0 and not track else [])
            cs = reg.step_consts(model, taus, forcing=moving)
            const_cache.clear()
            for ii, tt in enumerate(taus):
                const_cache[(reg.count, tt)] = cs[ii]
            X_e, (_, yde, _, _), slope = general_step(reg, X, t, root, cs[0])
            slopes[len(rec_t)] = (reg, slope)
            rec_t.append(t); rec_tau.append(root); rec_key.append(reg.count); rec_X.append(X)
            t = t_e
            guard = 0
        else:
            X_e = None
            yde = yd_s
            # X is about to be re-evaluated: the regular step that ended here keeps its own slope
            last = len(rec_t) - 1
            if last >= 0 and last not in slopes and rec_tau[last] > 0:
                slopes[last] = (None, (X[2 * n:3 * n] - rec_X[last][2 * n:3 * n]) / rec_tau[last])
            guard += 1
            if guard > 100:
                raise RuntimeError("taut/slack switching does not settle")
        if track:
            taut = _switched(taut, [taut[j] != (j == i) for j in (0, 1)], t, events)   # cable i flips
        else:
            taut = _switched(taut, _swap_states(gb[0], gb[1], None if root <= 1e-10 else yde), t, events)
        new_reg = model.regime(lin_key(taut[0] + taut[1]))
        if X_e is None or new_reg is not reg:
            # the remainder at the switch, in the (new) regime (the cut step's end evaluation otherwise)
            reg = new_reg
            X, _ = evaluate_z(reg, (X if X_e is None else X_e)[:2 * n], t)
        else:
            X = X_e
    rec_t.append(t); rec_tau.append(0.0); rec_key.append(reg.count); rec_X.append(X)
    RX = np.array(rec_X)
    Rt = np.array(rec_t)
    if states_only:
        return {"t": Rt, "X": RX}, events
    Rtau = np.array(rec_tau)
    # slopes of the regular (P(EC)) steps: from the remainder carried to the next record
    RS = (RX[1:, 2 * n:3 * n] - RX[:-1, 2 * n:3 * n]) / np.where(Rtau[:-1] > 0, Rtau[:-1], 1.0)[:, None]
    RS = np.concatenate([RS, np.zeros((1, n))])
    for i, (r, s) in slopes.items():      # eigen-coordinates W_n s -> s = Re(V_v W_n s)
        RS[i] = s if r is None else (r.V[n:] @ s).real
    # the steps taken through a swap: slope F0 / r down to 0 at r, then up to the next step's F
    kd = {}
    if kinks:
        ki = np.fromiter(kinks.keys(), int, len(kinks))
        r = np.array([v[0] for v in kinks.values()])[:, None]
        F0 = RX[ki, 2 * n:3 * n]
        Fa = np.array([v[1][2 * n:3 * n] for v in kinks.values()])    # (the next record may be re-evaluated)
        RS[ki] = -F0 / r
        jump = Fa / (Rtau[ki][:, None] - r) + F0 / r
        kd = {"index": ki, "root": r[:, 0], "jump": jump}
    return {"t": Rt, "tau": Rtau, "key": np.array(rec_key), "X": RX, "slope": RS, "kinks": kd,
            "regimes": dict(model._regimes), "h": h, "h_move": h_move}, events


def _dense_fast(model, rec, t_query, fs=None):
    """States z (len(t), 2n) at ``t_query`` from the records of :func:`_integrate_fast`.

    In a step from X with remainder slope s, ``z(t + s) = Za(s) X + B1(s) slope``
    (exact propagators over the sub-step). Queries at the same offset into
    records that start on the step grid share ``[Za(s) | B1(s)]``: one matrix
    product per regime for all of them. With ``fs`` given the queries are
    ``k / fs``; if ``h fs`` is an integer p, query k is sample ``k mod p`` of grid
    step ``k div p`` and the product is written in order. The rest (queries in
    the parts of steps cut by a switch) are evaluated one by one (vectorised) in
    the eigenbasis.
    """
    n = model.n
    n2 = 2 * n
    Rt, Rtau, keys, RX, RS, h = rec["t"], rec["tau"], rec["key"], rec["X"], rec["slope"], rec["h"]
    regs = rec["regimes"]
    nq = t_query.size
    out = np.empty((nq, n2))
    if nq == 0:
        return out
    rows = np.concatenate([RX[:, :3 * n], RS], axis=1)          # [z, F, slope]
    forced = np.flatnonzero(np.any(RX[:, 3 * n + 3:] != 0.0, axis=1))   # records with the hub's forcing
    rel = Rt / h
    gpos = np.rint(rel)
    on_grid = np.abs(rel - gpos) < 1e-7
    done = None
    kinks = rec.get("kinks") or {}
    kq_list, ks_list, ki_list = [], [], []           # queries in steps taken through a switch: index, offset, record
    if kinks:
        kink_r = np.zeros(len(Rt))
        is_kink = np.zeros(len(Rt), bool)
        kink_j = np.zeros(len(Rt), int)
        kink_r[kinks["index"]] = kinks["root"]
        is_kink[kinks["index"]] = True
        kink_j[kinks["index"]] = np.arange(kinks["index"].size)
    p = None if fs is None else h * fs
    if p is not None and abs(p - round(p)) < 1e-9 * max(1.0, p) and round(p) >= 1:
        p = int(round(p))
        gidx = np.flatnonzero(on_grid)                          # records starting on the grid, in order
        Jf = min(nq // p, gidx.size)                           # grid steps whose p samples are all queries
        if Jf and gpos[gidx[Jf - 1]] == Jf - 1:               # then grid step j is record gidx[j]
            offs = np.arange(p) / fs
            gi = gidx[:Jf]
            kj = keys[gi]
            o3 = out[:Jf * p].reshape(Jf, p * n2)
            fj = np.flatnonzero(np.isin(gi, forced)) if forced.size else forced
            if kj[0] == kj[-1] and np.all(kj == kj[0]):
                K, Kd = regs[int(kj[0])].dense_kernel(model, offs)
                _mm(rows[gi], K, out=o3)
                if fj.size:
                    o3[fj] += RX[gi[fj], 3 * n + 3:] @ Kd
            else:
                for key in np.unique(kj):
                    sel = np.flatnonzero(kj == key)
                    K, Kd = regs[int(key)].dense_kernel(model, offs)
                    o3[sel] = _mm(rows[gi[sel]], K)
                    fs_ = np.intersect1d(sel, fj)
                    if fs_.size:
                        o3[fs_] += RX[gi[fs_], 3 * n + 3:] @ Kd
            done = np.zeros(nq, bool)
            done[:Jf * p] = True
            if kinks:
                jk = np.flatnonzero(is_kink[gi])
                if jk.size:
                    # (samples beyond a record's span, if it is shorter than h, are the next record's)
                    inn = offs[None, :] <= Rtau[gi[jk]][:, None] + 1e-12
                    kq_list.append((jk[:, None] * p + np.arange(p)[None, :])[inn])
                    ks_list.append(np.broadcast_to(offs, inn.shape)[inn])
                    ki_list.append(np.broadcast_to(gi[jk][:, None], inn.shape)[inn])
            # samples beyond the span of their grid step's record (steps cut by a switch)
            short = np.flatnonzero(Rtau[gi] < h * (1 - 1e-9))
            if short.size:
                late = offs[None, :] > Rtau[gi[short]][:, None] + 1e-12
                done[(short[:, None] * p + np.arange(p)[None, :])[late]] = False
    rest = np.arange(nq) if done is None else np.flatnonzero(~done)
    if rest.size:
        hm = rec.get("h_move", h)
        if hm != h:                 # the records on the motion's finer grid share their offsets too
            relm = Rt / hm
            on_grid = on_grid | (np.abs(relm - np.rint(relm)) < 1e-7)
        _dense_rest(model, rec, rows, on_grid, t_query, rest, out)
        if kinks:
            idx = np.clip(np.searchsorted(Rt, t_query[rest], side="right") - 1, 0, len(Rt) - 1)
            sk = np.flatnonzero(is_kink[idx])
            if sk.size:
                kq_list.append(rest[sk])
                ks_list.append(np.minimum(t_query[rest[sk]] - Rt[idx[sk]], Rtau[idx[sk]]))
                ki_list.append(idx[sk])
    if kq_list:
        q = np.concatenate(kq_list)
        s = np.concatenate(ks_list)
        ii = np.concatenate(ki_list)
        r = kink_r[ii]
        late = np.flatnonzero(s > r)
        if late.size:
            _dense_kinks(model, rec, q[late], ii[late], kink_j[ii[late]], s[late], r[late], out)
    return out


def _dense_rest(model, rec, rows, on_grid, t_query, rest, out):
    """The queries ``rest`` one regime at a time: shared offsets by one product, the others one by one."""
    n = model.n
    n2 = 2 * n
    Rt, Rtau, keys, RX, RS, regs = rec["t"], rec["tau"], rec["key"], rec["X"], rec["slope"], rec["regimes"]
    tq = t_query[rest]
    idx = np.clip(np.searchsorted(Rt, tq, side="right") - 1, 0, len(Rt) - 1)
    s = np.minimum(tq - Rt[idx], Rtau[idx])
    kq = keys[idx]
    gq = on_grid[idx]
    for key in np.unique(kq):
        reg = regs[int(key)]
        sel = kq == key
        jr = np.flatnonzero(sel & gq)
        one_by_one = np.flatnonzero(sel & ~gq)
        if jr.size:
            s_u, inv = np.unique(np.round(s[jr] * 1e12) / 1e12, return_inverse=True)
            rec_u, rec_inv = np.unique(idx[jr], return_inverse=True)
            # a kernel for offsets shared by many queries (the frames); a few queries one by one
            if s_u.size * rec_u.size <= 4 * jr.size + 64 and jr.size >= 4 * s_u.size:
                K, Kd = reg.dense_kernel(model, s_u)
                full = _mm(rows[rec_u], K) + RX[rec_u, 3 * n + 3:] @ Kd
                full = full.reshape(rec_u.size, s_u.size, n2)
                out[rest[jr]] = full[rec_inv, inv]
            else:
                one_by_one = np.concatenate([one_by_one, jr])
        if one_by_one.size:
            ii = idx[one_by_one]
            X = RX[ii]
            dd = X[:, 3 * n + 3:]
            forcing = bool(np.any(dd))
            Q = reg.step_consts(model, s[one_by_one], forcing=forcing, stacked=True)    # (5, nq, 2n)
            e = Q[0] * (X[:, :n2] @ reg.Vinv.T) + Q[1] * (X[:, n2:3 * n] @ reg.Wn.T) + Q[2] * (RS[ii] @ reg.Wn.T)
            if forcing:
                e += (dd[:, 0:1] * Q[1] + dd[:, 1:2] * Q[2] + dd[:, 2:3] * Q[3] + dd[:, 3:4] * Q[4]) * reg.wb
            out[rest[one_by_one]] = (e @ reg.V.T).real


def _dense_kinks(model, rec, q, ii, jj, s, r, out):
    """Add ``B1(s - r) (s2 - s1)`` to queries q at s into the steps ii (the jj-th taken through a swap, at r).

    ``B1(tau) w = Re V Q1(tau) W_n w`` with ``Q1(tau) = (exp(lam tau) - 1 - lam tau)/lam^2``: per swap
    the vectors ``u = W_n w / lam^2``, ``Re V u`` and ``Re V lam u``; ``exp(lam (s - r))`` as
    ``exp(lam s) exp(-lam r)`` (the queries share a few offsets s). The cancellation in Q1 for small
    lam tau costs eps/|lam|^2 in absolute terms: nothing.
    """
    jump = rec["kinks"]["jump"]
    keys = rec["key"][ii]
    uk = np.unique(keys)
    tau = s - r
    for key in uk:
        reg = rec["regimes"][int(key)]
        sel = slice(None) if uk.size == 1 else np.flatnonzero(keys == key)
        lam = reg.lam
        u = (jump @ reg.Wn.T) / (lam * lam)                        # per swap
        c0 = (u @ reg.V.T).real
        c1 = ((u * lam) @ reg.V.T).real
        j, ts = jj[sel], tau[sel]
        if float(np.max(-lam.real)) * float(np.max(r[sel])) < 300.0:
            s_u, s_inv = np.unique(s[sel], return_inverse=True)
            jr = np.unique(j)
            w = np.zeros_like(u)
            w[jr] = np.exp(-np.asarray(rec["kinks"]["root"])[jr][:, None] * lam) * u[jr]
            e = np.exp(s_u[:, None] * lam)[s_inv]
            e *= w[j]
        else:
            e = np.exp(ts[:, None] * lam)
            e *= u[j]
        VT = reg._real_setup(model)["VT_split"]
        corr = _mm(np.ascontiguousarray(e).view(float), VT)       # Re(e V^T) in real arithmetic
        corr -= c0[j]
        corr -= ts[:, None] * c1[j]
        out[q[sel]] += corr


# ----------------------------------------------------------------------------------------------
def _servo_gains(model, kp, kd):
    rig = model.rig
    J = rig.Jm + rig.rho * rig.L**3 / 3 + rig.mp * (rig.L + rig.e) ** 2 + rig.Jp
    wn = 2 * math.pi * 20.0
    kp = J * wn**2 if kp is None else float(kp)
    kd = 2 * 0.7 * J * wn if kd is None else float(kd)
    return kp, kd, J


def _integrate_torque(model, man, z0, t_end, h, kp, kd):
    """theta as a DOF driven by a motor torque on Jm (feed-forward + PD servo), solve_ivp LSODA."""
    from scipy.integrate import solve_ivp

    n = model.n
    rig = model.rig
    kp, kd, J_rigid = _servo_gains(model, kp, kd)
    Sc = (model.S if model.rotating_frame else 0.0) - (model.Gc if model.centrifugal else 0.0)
    J0 = J_rigid
    b = model.b
    soft = model.axial_softening

    def grad_cables(q):
        if not model.cables:
            return np.zeros(n)
        x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
        x, y, l1, l2, T1, T2 = (float(v) for v in (x, y, l1, l2, T1, T2))
        gr = (T1 * (y - rig.D) / l1 + T2 * (y + rig.D) / l2) * model.a
        if soft:
            gr = gr - (T1 * x / l1 + T2 * x / l2) * (model.G @ q)
        return gr

    def rhs(t, Y):
        th, om = Y[0], Y[1]
        q, qd = Y[2:2 + n], Y[2 + n:]
        thr, omr, accr = (float(v) for v in man(t))
        tau = J_rigid * accr + kp * (thr - th) + kd * (omr - om)
        Scq = Sc @ q
        Mtt = J0 + q @ Scq
        f_q = -model.C @ qd - model.K_b @ q - grad_cables(q) + om * om * Scq
        f_t = tau - 2 * om * (Scq @ qd)
        # [[Mtt, b^T], [b, I]] [th'', q''] = [f_t, f_q]
        acc = (f_t - b @ f_q) / (Mtt - b @ b)
        qdd = f_q - b * acc
        return np.concatenate([[om, acc], qd, qdd])

    def ev(i):
        def g(t, Y):
            x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(Y[2:2 + n])
            return float(g1 if i == 0 else g2) if model.cables else 1.0
        return g
    evs = [ev(0), ev(1)]
    Y0 = np.concatenate([[man.start_angle, 0.0], z0])
    sol = solve_ivp(rhs, (0.0, t_end), Y0, method="LSODA", rtol=1e-8, atol=1e-12, max_step=h,
                    events=evs, dense_output=True)
    if not sol.success:
        raise RuntimeError(f"torque-driven integration failed: {sol.message}")
    events = [(float(te), i + 1, None) for i in range(2) for te in sol.t_events[i]]
    return sol, sorted(events), len(sol.t)


# ----------------------------------------------------------------------------------------------
def backbone(rig: Rig, amplitudes, *, modes: int = 8, periods: int = 20, axial_softening: bool = True,
             foreshortening: bool = False, max_step: float | None = None) -> dict:
    """Frequency of the first mode's free vibration against its tip amplitude (hub held, no damping).

    With ``T0 > 0`` both cables are taut for small motion (the solver's
    pretensioned frequency) and one goes slack each half cycle once the
    amplitude exceeds ``T0 l0/(k D)``; the frequency then falls towards the
    one-cable value. Returns ``amplitude_m`` (peak |v(L)|), ``frequency_hz``.
    """
    amps = np.atleast_1d(np.asarray(amplitudes, float))
    if amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ParameterError("amplitudes", "must be finite and > 0")
    model = ModalModel(rig, modes, zeta=0.0, axial_softening=axial_softening, foreshortening=foreshortening)
    f_lin = model.omega[0] / (2 * np.pi)
    duration = periods / f_lin
    out_a, out_f = [], []
    for A in amps:
        res = simulate(rig, duration=duration, fs=200 * f_lin, manoeuvre=Manoeuvre(profile="hold"),
                       initial_tip=float(A), model=model, max_step=max_step, frame_fps=1.0, frame_points=2)
        out_a.append(float(np.max(np.abs(res.tip_m))))
        out_f.append(free_vibration_frequency(res.time_s, res.tip_m))
    return {"amplitude_m": out_a, "frequency_hz": out_f, "linear_hz": float(f_lin),
            "slack_threshold_m": float(rig.T0 * model.l0 / (rig.k * rig.D)) if rig.k * rig.D > 0 else None}
