"""The general integrator: ETD2RK in the complex eigenbasis of each regime, with located switches.

Exponential time differencing of second order (Cox and Matthews 2002, ETD2RK, in P(EC) mode on
regular steps: one evaluation of the remainder a step) in the eigenbasis of a piecewise-linear part,
for each number of taut cables the linearisation about q = 0 (:mod:`.regimes`). The linear part,
damping included, is propagated exactly (:mod:`.phi`); the inertial forcing theta''(t) is integrated
exactly from its Taylor polynomial (exact for the quintic, whose theta'' is cubic); only the
remainder nu (the cable geometry beyond linear, the compression, the theta'^2 terms) is treated to
second order::

    eta_a      = e^(tau lam) eta + Q0 nu0 + (d . Q) wb                  (predictor)
    eta(tau)   = eta_a + Q1 (nu(eta_a) - nu0)/tau                       (corrector)
    Q_j        = tau^(j+1) phi_(j+1)(tau lam),  d = (theta'', ..., theta''''') at the step's start.

Each record keeps the step's start, length, regime, eta and the coefficients C_j of the
remainder-plus-forcing polynomial, so that anywhere in the step
``eta(s) = phi_0(s lam) eta + sum_j C_j s^(j+1) phi_(j+1)(s lam)`` (:func:`.dense.dense_eigen`).

The linear part depends only on how many cables are taut. With ``T0 = 0`` every state uses the
one-cable linearisation (both give ``k D^2/l0^2``) and the cables swap where v(L) crosses 0: the step
is cut there, no new regime. With ``T0 > 0`` (or ``foreshortening``, where both cables are slack in a
band around v(L) = 0) the stiffness jumps when a cable slackens: the switch is located on the cubic
Hermite interpolant of ``g_i = T0 + k (l_i - l0)`` (:mod:`.events`), the step is cut there and
continues in the new regime.

It serves ``foreshortening`` (the tip at (x, v(L)) with x foreshortened) and is the reference of the
real-coordinate integrator (:mod:`.fast`), which gives the same steps for the tip at (L, v(L)).
"""
from __future__ import annotations

import math

import numpy as np

from ..manoeuvre import HubMotion
from ..parameters import cable_taut
from .cables import cables_at, compression, transverse_pull
from .events import diverged, first_switch, swap_states, switched
from .phi import phis
from .schedule import next_step, step_phases


class StepConstants:
    """``exp(tau lam)`` and ``Q_j = tau^(j+1) phi_(j+1)(tau lam)`` (j = 0..3) of one regime, for one run.

    Those of the regular step h are kept; those of the few step lengths of a switch (the cut step
    and the remainder to the grid) are computed together (:meth:`prepare`); any other length when
    asked.
    """

    def __init__(self, reg, h: float):
        self.lam = reg.lam
        self.h = None
        self.prepared: dict[float, tuple[np.ndarray, np.ndarray]] = {}    # by step length: (exp(tau lam), Q)
        self.E, self.Q = self.consts(h)
        self.h = h

    def consts(self, tau):
        """(exp(tau lam), Q (4, 2n))."""
        if tau == self.h:
            return self.E, self.Q
        c = self.prepared.get(tau)
        if c is not None:
            return c
        ph = phis(self.lam * tau)
        return ph[0], np.stack([tau ** (j + 1) * ph[j + 1] for j in range(4)])

    def prepare(self, *taus):
        """Compute and keep the constants of a few step lengths with one call (the steps of a switch)."""
        taus = [t for t in taus if t > 0]
        ph = phis(self.lam[None, :] * np.asarray(taus)[:, None])            # (5, len, 2n)
        pw = np.asarray(taus)[:, None] ** np.arange(1, 5)[None, :]          # (len, 4)
        self.prepared = {t: (ph[0, i], (pw[i][:, None] * ph[1:, i])) for i, t in enumerate(taus)}


class EigenbasisETD2:
    """ETD2RK of a model through a manoeuvre in the eigenbasis of each regime (module docstring).

    ``EigenbasisETD2(model, man).run(z0, t_end, h, h_move, t_fine)`` -> ``(records, events)``; the
    records ``(t, tau, regime key, regimes, eta, C)`` for :func:`.dense.dense_eigen`, the events
    ``(t, cable, taut)``. ``h_move`` (h / 2^j, default h): the step from the start of the motion to
    ``t_fine`` (:mod:`.schedule`).
    """

    def __init__(self, model, man: HubMotion):
        self.model, self.man = model, man
        rig = model.rig
        self.n = model.n
        self.L, self.D, self.k, self.T0, self.l0 = rig.L, rig.D, rig.k, rig.T0, model.l0
        self.soft = model.axial_softening
        self.fsh = model.foreshortening
        self.cables = model.cables
        self.spin = model.rotating_frame or model.centrifugal
        self.track = self.cables and (self.T0 > 0 or self.fsh)
        # the tip at (L, v(L)): the same results with fewer operations
        self.evaluate = self.evaluate_foreshortened if self.fsh else self.evaluate_tip

    # ------------------------------------------------------------------ the remainder
    def evaluate_foreshortened(self, reg, eta, t):
        """(remainder nu in eigen-coordinates, g1, g2, g1', g2') at state eta of regime reg, the tip at
        the foreshortened ``x = L - 1/2 q^T G q`` (so both cables tracked: ``g_i' = k (x x' + d_i y')/l_i``)."""
        n = self.n
        u = (reg.big @ eta).real
        q = u[:n]
        y = u[n]
        Gq = u[n + 1:2 * n + 1]
        N = u[2 * n + 1:3 * n + 1]                  # + K_r q
        if self.spin:
            w = self.man.rate(t)
            if w != 0.0:
                N = N + (w * w) * u[3 * n + 1:4 * n + 1]
        if self.cables:
            L, k = self.L, self.k
            x = L - 0.5 * float(q @ Gq)
            d1, d2, l1, l2, g1, g2, T1, T2 = cables_at(x, y, self.D, self.T0, k, self.l0)
            cy = transverse_pull(T1, T2, d1, d2, l1, l2)
            if self.soft:
                N = N + compression(T1, T2, l1, l2, x) * Gq
            nu = reg.Wn @ N - cy * reg.wa
            yd = u[4 * n + 1]
            xd = -float(Gq @ u[4 * n + 2:])
            return nu, g1, g2, k * (x * xd + d1 * yd) / l1, k * (x * xd + d2 * yd) / l2
        return reg.Wn @ N, -1.0, -1.0, 0.0, 0.0

    def evaluate_tip(self, reg, eta, t):
        """As :meth:`evaluate_foreshortened` for the tip at (L, v(L)): everything through y = v(L) and
        eta-space matrices; T0 = 0: the switching functions -v(L), v(L) (the swap at v(L) = 0)."""
        y = (reg.ca @ eta).real
        w = self.man.rate(t) if self.spin else 0.0
        if self.cables:
            L, k = self.L, self.k
            d1, d2, l1, l2, g1, g2, T1, T2 = cables_at(L, y, self.D, self.T0, k, self.l0)
            cy = transverse_pull(T1, T2, d1, d2, l1, l2)
            nu = (reg.kappa * y - cy) * reg.wa
            if self.soft:
                nu = nu + (compression(T1, T2, l1, l2, L) - reg.mu) * (reg.MG @ eta)
            if w != 0.0:
                nu = nu + (w * w) * (reg.MS @ eta)
            yd = (reg.cv @ eta).real
            if self.track:
                return nu, g1, g2, k * d1 * yd / l1, k * d2 * yd / l2
            return nu, -y, y, -yd, yd
        nu = (reg.MS @ eta) * (w * w)
        return nu, -1.0, -1.0, 0.0, 0.0

    # ------------------------------------------------------------------ one step
    def rk2(self, reg, consts, eta, nu0, t, tau, d):
        """ETD2RK step: (eta at t + tau, C coefficients (4, 2n), the evaluation at the predictor)."""
        E, Q = consts.consts(tau)
        C = np.zeros((4, 2 * self.n), dtype=complex)
        C[0] = nu0
        eta_a = E * eta + Q[0] * nu0
        if d is not None:
            C += np.outer(d, reg.wb)
            eta_a = eta_a + (d @ Q) * reg.wb
        ev_a = self.evaluate(reg, eta_a, t + tau)
        slope = (ev_a[0] - nu0) / tau
        C[1] += slope
        return eta_a + Q[1] * slope, C, ev_a

    def lin_key(self, count):
        """The regime of ``count`` taut cables: with T0 = 0 (not tracked) the one-cable regime always."""
        return (1 if self.cables else 0) if not self.track else count

    # ------------------------------------------------------------------ the run
    def run(self, z0, t_end, h, h_move=None, t_fine=None):
        model, man, n = self.model, self.man, self.n
        h_move, t_fine, boundaries = step_phases(man, t_end, h, h_move, t_fine)
        cables, track, evaluate = self.cables, self.track, self.evaluate
        consts_of = {}

        def regime(c):
            r = model.regime(c)
            if r.count not in consts_of:
                consts_of[r.count] = StepConstants(r, h)
            return r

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

        reg = regime(self.lin_key(0))
        g1, g2 = evaluate(reg, reg.Vinv @ z0, 0.0)[1:3]
        reg = regime(self.lin_key(int(cable_taut(g1)) + int(cable_taut(g2))))
        eta = reg.Vinv @ z0
        nu0, g1, g2, gd1, gd2 = evaluate(reg, eta, 0.0)
        taut = [cable_taut(g1), cable_taut(g2)]

        events = []
        lim_g = (self.T0 + self.k * self.L + 1.0) if track else self.L   # |switching function| beyond: |v(L)| > L
        t = 0.0
        bi = 0
        guard = 0
        while t < t_end - 1e-12:
            while boundaries[bi] <= t + 1e-12:
                bi += 1
            hs, tau = next_step(man, t, boundaries[bi], h, h_move, t_fine)
            d = man.acceleration_derivatives(t)
            d = np.array(d) if (d[0] or d[1] or d[2] or d[3]) else None
            eta_n, C, ev_a = self.rk2(reg, consts_of[reg.count], eta, nu0, t, tau, d)
            if tau == hs:
                # P(EC): the remainder at the predictor's end stands for the step's end (O(h^3) per step)
                nu_n, g1n, g2n, gd1n, gd2n = ev_a
            else:
                nu_n, g1n, g2n, gd1n, gd2n = evaluate(reg, eta_n, t + tau)
            if cables and not (abs(g1n) < lim_g and abs(g2n) < lim_g):
                raise diverged(t)
            if cables and (cable_taut(g1n) != taut[0] or cable_taut(g2n) != taut[1]):
                root, i = first_switch(((g1, g1n, gd1, gd1n), (g2, g2n, gd2, gd2n)), taut, tau)
                if root > 1e-10:
                    # the constants of the cut step and of the remainder to the grid, in one go
                    t_e = t + root
                    rem = hs * math.floor(t_e / hs + 1e-7) + hs - t_e
                    consts_of[reg.count].prepare(root, rem)
                    eta_e, C_e, _ = self.rk2(reg, consts_of[reg.count], eta, nu0, t, root, d)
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
                    taut = switched(taut, [taut[j] != (j == i) for j in (0, 1)], t, events)   # cable i flips
                else:
                    yd = None if root <= 1e-10 else (reg.cv @ eta_e).real
                    taut = switched(taut, swap_states(g1n, g2n, yd), t, events)
                new_reg = regime(self.lin_key(taut[0] + taut[1]))
                if new_reg is not reg:
                    eta_here = new_reg.Vinv @ (reg.V @ eta_here).real
                    reg = new_reg
                eta = eta_here
                nu0, g1, g2, gd1, gd2 = evaluate(reg, eta, t)
                continue
            record(t, tau, reg, eta, C)
            t += tau
            eta, nu0, g1, g2, gd1, gd2 = eta_n, nu_n, g1n, g2n, gd1n, gd2n
        C = np.zeros((4, 2 * n), dtype=complex)
        C[0] = nu0
        record(t, 0.0, reg, eta, C)
        k_ = nrec
        return (R_t[:k_], R_tau[:k_], R_key[:k_], model.built_regimes(), R_eta[:k_], R_C[:k_]), events


def integrate_etd(model, man: HubMotion, z0, t_end, h, h_move=None, t_fine=None):
    """:meth:`EigenbasisETD2.run` of a model through a manoeuvre: ``(records, events)``."""
    return EigenbasisETD2(model, man).run(z0, t_end, h, h_move, t_fine)
