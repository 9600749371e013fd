"""The fast integrator: the ETD2RK of :mod:`.etd` in real coordinates, for the tip at (L, v(L)).

The same steps and switch location as :class:`.etd.EigenbasisETD2` (the reference it is tested
against). For the tip at (L, v(L)) the remainder is::

    F = alpha(y) a + beta(y) G q + gamma(t) Sc q,
    alpha = kappa y - (T1 (y - D)/l1 + T2 (y + D)/l2),   beta = P(y) - mu,   gamma = theta'^2

(:mod:`.cables`: the pull and the compression beyond their linearisation ``K_r = kappa a a^T - mu G``
of the regime): the state enters only through y = v(L) besides linear maps. A regular step is then
one product of a precomputed matrix with the state vector X (the predictor, its y and y', and every
vector of the corrector, :meth:`.propagators.RealPropagators.pec`), the cables in scalar arithmetic,
and one combination with the coefficients (1, alpha, beta, gamma).

With T0 = 0 in the hold the remainder is 0 where v(L) = 0 (no cable stretched, no compression), so
a swap is not cut: the step takes the remainder piecewise linear through 0 at the located swap
(:meth:`RealETD2.kinked_step`: one more term, ``B1(h - r)`` of the rest of the step); the answer
moves by 1e-6..1e-5 of the peak against cutting, far below the 20 ms step's own error, and the
energy drift is the same. The other switches (T0 > 0, during the hub motion, grazing) cut the step
as the reference does: the cut steps (and steps to the ends of the motion off the grid) run in the
eigenbasis with the phi functions of their own length
(:meth:`.propagators.RealPropagators.step_consts`) and evaluate the remainder at their end.
"""
from __future__ import annotations

import math

import numpy as np

from ..manoeuvre import HubMotion
from ..parameters import cable_taut
from .cables import cables_at, compression, transverse_pull
from .events import diverged, first_switch, hermite_root, swap_states, switched
from .schedule import next_step, step_phases


class RealETD2:
    """ETD2RK in real coordinates z = (q, q') of a model (tip at (L, v(L))) through a manoeuvre.

    ``RealETD2(model, man).run(z0, t_end, h, h_move, t_fine)`` -> ``(records, events)``.
    ``prefetch``: step lengths whose propagators are computed together with the first one asked
    (the default step choice asks for h and 2 h). ``cut_swaps``: cut the T0 = 0 swaps in the hold as
    the reference does, instead of taking them through the step (for the comparison with it).
    One instance, one run (it keeps the run's records and step constants).
    """

    def __init__(self, model, man: HubMotion, *, prefetch=(), cut_swaps: bool = False):
        self.model, self.man = model, man
        self.prefetch = tuple(prefetch)
        self.cut_swaps = bool(cut_swaps)
        rig = model.rig
        n = self.n = model.n
        self.L, self.D, self.k, self.T0, self.l0 = rig.L, rig.D, rig.k, rig.T0, model.l0
        self.soft = model.axial_softening
        self.cables = model.cables
        self.spin = model.rotating_frame or model.centrifugal
        self.track = self.cables and self.T0 > 0
        self.m = 3 * n + 7
        self.iy = 3 * n + 1                  # slots of X: y, y' (X[iy], X[iy + 1]); d: X[id_:]
        self.id_ = 3 * n + 3
        self.jy = 2 * n                      # rows of a general step's U: y, y'
        self.lim_g = (self.T0 + self.k * self.L + 1.0) if self.track else self.L
        # by (taut cables, step length): a general step's (f, Q1), a kinked step's rows, a regular step's M
        self.const_cache: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}
        self.kink_rows: dict[tuple[int, float], tuple] = {}
        self.pec_mats: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------------ the remainder's scalars
    def gamma_at(self, t):
        """theta'(t)^2 [1/s^2], 0 without the rotating-frame terms."""
        if not self.spin:
            return 0.0
        w = self.man.rate(t)
        return w * w

    def scalars(self, reg, y):
        """alpha, beta (remainder's coefficients of a and G q) and g1, g2 (tensions before clipping)."""
        if not self.cables:
            return 0.0, 0.0, -1.0, -1.0
        L = self.L
        d1, d2, l1, l2, g1, g2, T1, T2 = cables_at(L, y, self.D, self.T0, self.k, self.l0)
        alpha = reg.kappa * y - transverse_pull(T1, T2, d1, d2, l1, l2)
        beta = (compression(T1, T2, l1, l2, L) - reg.mu) if self.soft else 0.0
        return alpha, beta, g1, g2

    def switching(self, y, yd, g1, g2):
        """(g1, g2, g1', g2'): the tensions before clipping (T0 > 0; ``g_i' = k (y -+ D) y'/l_i``) or
        -y, y (T0 = 0: the swap at v(L) = 0)."""
        if self.track:
            LL, D, k = self.L * self.L, self.D, self.k
            d1, d2 = y - D, y + D
            return g1, g2, k * d1 * yd / math.sqrt(LL + d1 * d1), k * d2 * yd / math.sqrt(LL + d2 * d2)
        return -y, y, -yd, yd

    def state(self, reg, u, t):
        """X from the rows [z, y, y', G q, Sc q] at time t (the remainder evaluated there)."""
        n, jy = self.n, self.jy
        y, yd = u[jy:jy + 2].tolist()
        alpha, beta, g1, g2 = self.scalars(reg, y)
        F = np.array((beta, self.gamma_at(t))).dot(u[jy + 2:].reshape(2, n)) + alpha * self.model.a
        return np.concatenate((u[:2 * n], F, (1.0, y, yd, 0.0, 0.0, 0.0, 0.0))), (y, yd, g1, g2)

    def evaluate_z(self, reg, z, t):
        """:meth:`state` of the state z = (q, q')."""
        return self.state(reg, reg.real.ev.dot(z), t)

    # ------------------------------------------------------------------ steps
    def consts(self, reg, tau, moving):
        """The phi-function constants of a general step of length tau (those of the last switch kept)."""
        C = self.const_cache.get((reg.count, tau))
        if C is None:
            C = reg.real.step_consts([tau], forcing=moving)[0]
        return C

    def kinked_step(self, reg, X, r, h):
        """The step [t, t + h] with the remainder through 0 at t + r: (X_new, y predicted).

        The predictor ``z_a = Phi(h) z + B0(h) F + (B1(h - r) F - B1(h) F)/r``: the remainder falls
        linearly from F to 0 at r and stays 0 (its slope -F/r, then +F/r from r on); the corrector
        adds ``B1(h - r) F_a/(h - r)``, the rise from 0 at r to F_a at the step's end.
        """
        n, n2, r4, jy = self.n, 2 * self.n, 4 * self.n + 2, self.jy
        K = self.kink_rows.get((reg.count, h))
        if K is None:
            R = reg.real
            K = self.kink_rows[(reg.count, h)] = (R.kink(h, self.prefetch), R.kink_transfer(), reg.lam,
                                                  1.0 / reg.lam ** 2, R.Vte[:r4], reg.Wn)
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
        alpha, beta, _, _ = self.scalars(reg, ya)
        Fa = beta * pred[jy + 2:jy + 2 + n] + alpha * self.model.a
        z = pred[:n2] + Bt[:n2].dot(Fa) * (1.0 / tau2)
        return np.concatenate((z, Fa, (1.0, ya, pred.item(jy + 1), 0.0, 0.0, 0.0, 0.0))), ya

    def general_step(self, reg, X, t, tau, C):
        """ETD2RK over tau from X (d set) in the eigenbasis, remainder evaluated at the end.

        Returns (X_new, end values, the remainder's slope in eigen-coordinates)."""
        n2, r4, jy = 2 * self.n, 4 * self.n + 2, self.jy
        R = reg.real
        f, Q1 = C
        w = R.VW[:len(f) * n2].dot(X).reshape(len(f), n2)      # eta, nu (and the forcing's d_j wb)
        eta_a = (f * w).sum(axis=0)
        u = R.Vte.dot(eta_a)                                   # z, y, y', G q, Sc q; then MG, MS (eta)
        alpha, beta, g1, g2 = self.scalars(reg, float(u[jy].real))
        s_eta = (np.array((beta, self.gamma_at(t + tau))).dot(u[r4:].reshape(2, n2)) + alpha * reg.wa - w[1]) \
            * (1.0 / tau)
        u2 = R.Vte[:r4].dot(eta_a + Q1 * s_eta).real
        X_new, vals = self.state(reg, u2, t + tau)
        return X_new, vals, s_eta

    def lin_key(self, count):
        """The regime of ``count`` taut cables: with T0 = 0 (not tracked) the one-cable regime always."""
        return (1 if self.cables else 0) if not self.track else count

    # ------------------------------------------------------------------ the run
    def run(self, z0, t_end, h, h_move=None, t_fine=None, states_only=False):
        """``(records, events)``; records: dict of arrays ``t, tau, key, X, slope`` (the remainder's
        slope over each step), the steps taken through a swap (``kinks``: index, offset of the swap,
        jump of the slope there) and the regimes, for :func:`.dense.dense_real`; with ``states_only``
        only ``t`` and ``X`` (for the default step choice's comparisons).

        ``h_move`` (default h; h / 2^j) is the step from the start of the motion to ``t_fine``
        (default: its end; a boundary of the steps), on its own grid j h_move (:mod:`.schedule`).
        """
        model, man = self.model, self.man
        h_move, t_fine, boundaries = step_phases(man, t_end, h, h_move, t_fine)
        id_, cables, lim_g = self.id_, self.cables, self.lim_g
        m_start, m_end = man.start, man.end
        # the run's records (lists: appended to step by step)
        self.rec_t, self.rec_tau, self.rec_key, self.rec_X = rec_t, rec_tau, rec_key, rec_X = [], [], [], []
        self.kinks = {}                       # record index -> (offset of the swap, state at the step's end)
        self.slopes = slopes = {}             # record index -> slope, for the steps with an end evaluation
        self.events = []
        m = self.m
        self._U4, self._U3 = np.empty(4 * m), np.empty(3 * m)  # a regular step's products, overwritten each step
        self._c4, self._c3 = np.ones(4), np.ones(3)           # its coefficients (1, alpha, beta, gamma)

        reg = model.regime(self.lin_key(0))
        _, v0 = self.evaluate_z(reg, z0, 0.0)
        reg = model.regime(self.lin_key(int(cable_taut(v0[2])) + int(cable_taut(v0[3]))))
        X, (y0, yd0, g1, g2) = self.evaluate_z(reg, z0, 0.0)
        taut = [cable_taut(g1), cable_taut(g2)]
        t = 0.0
        bi = 0
        guard = 0
        while t < t_end - 1e-12:
            while boundaries[bi] <= t + 1e-12:
                bi += 1
            b = boundaries[bi]
            moving = man.moving and m_start <= t < m_end
            hs, tau = next_step(man, t, b, h, h_move, t_fine)
            if tau == hs:
                X, taut, t_next, cut = self.regular_steps(reg, X, t, hs, b, moving, taut)
                if cut is None:
                    t = t_next
                    guard = 0
                    continue
                t, ya, yda, g1n, g2n = cut
                gb = self.switching(ya, yda, g1n, g2n)
            else:
                # ---- a step off the grid (after a switch, or to a boundary of the motion)
                if moving:
                    X = X.copy()
                    X[id_:] = man.acceleration_derivatives(t)
                X_n, (ya, yda, g1n, g2n), slope = self.general_step(reg, X, t, tau, self.consts(reg, tau, moving))
                if cables:
                    gb = self.switching(ya, yda, g1n, g2n)
                    if not (abs(gb[0]) < lim_g and abs(gb[1]) < lim_g):
                        raise diverged(t)
                if not cables or (cable_taut(gb[0]) == taut[0] and cable_taut(gb[1]) == taut[1]):
                    slopes[len(rec_t)] = (reg, slope)
                    rec_t.append(t); rec_tau.append(tau); rec_key.append(reg.count); rec_X.append(X)
                    t += tau
                    X = X_n
                    guard = 0
                    continue
            reg, X, t, taut, cut_there = self.cut_at_switch(reg, X, t, tau, hs, moving, taut, gb)
            if cut_there:
                guard = 0
            else:
                guard += 1
                if guard > 100:
                    raise RuntimeError("taut/slack switching does not settle")
        rec_t.append(t); rec_tau.append(0.0); rec_key.append(reg.count); rec_X.append(X)
        return self._records(h, h_move, states_only), self.events

    def regular_steps(self, reg, X, t, hs, b, moving, taut):
        """Regular steps of length hs on the grid from t, until the next would pass the boundary b or a
        cable switches: ``(X, taut, t after the last step, cut)``; ``cut = (t, y, y', g1, g2)`` of the step
        in which a switch was found (not taken; with T0 = 0 in the hold a swap is taken through the step).

        Each step is one product ``M X`` (:meth:`.propagators.RealPropagators.pec`), the cables at the
        predictor's y in scalar arithmetic (:mod:`.cables`), and one combination with (1, alpha, beta, gamma).
        """
        m, iy, id_ = self.m, self.iy, self.id_
        L, D, k, T0, l0 = self.L, self.D, self.k, self.T0, self.l0
        soft, cables, lim_g = self.soft, self.cables, self.lim_g
        accel, gamma_at, kinked_step = self.man.acceleration_derivatives, self.gamma_at, self.kinked_step
        rec_t, rec_X, events, kinks = self.rec_t, self.rec_X, self.events, self.kinks
        U4, U3, c4, c3 = self._U4, self._U3, self._c4, self._c3
        U4v, U3v = U4.reshape(4, m), U3.reshape(3, m)
        one = not self.track and cables          # T0 = 0: one cable taut, the one on the far side of v(L)
        pm = self.pec_mats.get((reg.count, hs))
        if pm is None:
            M = reg.real.pec(hs, self.prefetch)
            pm = self.pec_mats[(reg.count, hs)] = (M, M[:3 * m])
        M, M3 = pm
        j = round(t / hs)
        kappa, mu = reg.kappa, reg.mu
        t1, t2 = taut
        cut = None
        blim = b - 1e-9
        kink_ok = one and not moving and not self.cut_swaps
        n0 = len(rec_t)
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
                if ya != 0.0:
                    d1, d2, l1, l2, g1n, g2n, T1, T2 = cables_at(L, ya, D, T0, k, l0)
                    alpha = kappa * ya - transverse_pull(T1, T2, d1, d2, l1, l2)
                    beta = (compression(T1, T2, l1, l2, L) - mu) if soft else 0.0
                else:                   # v(L) = 0: no cable stretched, no remainder
                    alpha = beta = 0.0
                if not abs(ya) < L:
                    raise diverged(tj)
                if (ya < 0.0) != t1 or (ya > 0.0) != t2:
                    yda = U.item(iy + 1)
                    if kink_ok:
                        # T0 = 0 in the hold: the remainder is 0 where v(L) = 0 (no cable stretched, no
                        # compression), so the step takes it piecewise linear through 0 at the located
                        # swap: no cut (see kinked_step); else (grazing, edge cases) cut as in general
                        y_s, yd_s = X.item(iy), X.item(iy + 1)
                        if (y_s > 0.0) != (ya > 0.0) and (y_s < 0.0) != (ya < 0.0):
                            root = hermite_root(y_s, ya, yd_s, yda, hs)
                            if 1e-6 * hs < root < (1 - 1e-6) * hs:
                                u = root / hs
                                ma, mb = yd_s * hs, yda * hs
                                rate = ma + (6 * (ya - y_s) - 4 * ma - 2 * mb) * u \
                                    + 3 * (2 * (y_s - ya) + ma + mb) * u * u
                                X_n, yk = kinked_step(reg, X, root, hs) if rate != 0.0 else (None, 0.0)
                                if yk != 0.0 and (yk > 0.0) == (rate > 0.0):
                                    if not abs(yk) < L:
                                        raise diverged(tj)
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
                d1, d2, l1, l2, g1n, g2n, T1, T2 = cables_at(L, ya, D, T0, k, l0)
                alpha = kappa * ya - transverse_pull(T1, T2, d1, d2, l1, l2)
                beta = (compression(T1, T2, l1, l2, L) - mu) if soft else 0.0
                if not (abs(g1n) < lim_g and abs(g2n) < lim_g):
                    raise diverged(tj)
                if cable_taut(g1n) != t1 or cable_taut(g2n) != t2:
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
        nreg = len(rec_t) - n0
        self.rec_tau.extend([hs] * nreg)
        self.rec_key.extend([reg.count] * nreg)
        return X, [t1, t2], j * hs, cut

    def cut_at_switch(self, reg, X, t, tau, hs, moving, taut, gb):
        """A switch inside the step [t, t + tau] from X (``gb``: the switching functions at its end):
        locate it, cut the step there, switch the cable states and the regime.

        Returns ``(regime, X, t, taut, cut)`` at the switch; ``cut`` False when the switch is at t
        itself (no step taken: the state is re-evaluated in the new states).
        """
        n, iy = self.n, self.iy
        rec_t, rec_tau, rec_key, rec_X, slopes = self.rec_t, self.rec_tau, self.rec_key, self.rec_X, self.slopes
        y_s, yd_s = X[iy:iy + 2].tolist()
        _, _, g1s, g2s = self.scalars(reg, y_s)
        ga = self.switching(y_s, yd_s, g1s, g2s)
        root, i = first_switch(((ga[0], gb[0], ga[2], gb[2]), (ga[1], gb[1], ga[3], gb[3])), taut, tau)
        if root > 1e-10:
            t_e = t + root
            # the constants of the cut step and (T0 = 0: same regime) of the remainder to the grid, in one go
            rem = hs * math.floor(t_e / hs + 1e-7) + hs - t_e
            taus = [root] + ([rem] if rem > 0 and not self.track else [])
            cs = reg.real.step_consts(taus, forcing=moving)
            self.const_cache.clear()
            for ii, tt in enumerate(taus):
                self.const_cache[(reg.count, tt)] = cs[ii]
            X_e, (_, yde, _, _), slope = self.general_step(reg, X, t, root, cs[0])
            slopes[len(rec_t)] = (reg, slope)
            rec_t.append(t); rec_tau.append(root); rec_key.append(reg.count); rec_X.append(X)
            t = t_e
        else:
            X_e = None
            yde = yd_s
            # X is about to be re-evaluated: the regular step that ended here keeps its own slope
            last = len(rec_t) - 1
            if last >= 0 and last not in slopes and rec_tau[last] > 0:
                slopes[last] = (None, (X[2 * n:3 * n] - rec_X[last][2 * n:3 * n]) / rec_tau[last])
        if self.track:
            taut = switched(taut, [taut[j] != (j == i) for j in (0, 1)], t, self.events)   # cable i flips
        else:
            taut = switched(taut, swap_states(gb[0], gb[1], None if root <= 1e-10 else yde), t, self.events)
        new_reg = self.model.regime(self.lin_key(taut[0] + taut[1]))
        if X_e is None or new_reg is not reg:
            # the remainder at the switch, in the (new) regime (the cut step's end evaluation otherwise)
            reg = new_reg
            X, _ = self.evaluate_z(reg, (X if X_e is None else X_e)[:2 * n], t)
        else:
            X = X_e
        return reg, X, t, taut, X_e is not None

    def _records(self, h, h_move, states_only):
        """The run's records as arrays, with the remainder's slope over each step."""
        n = self.n
        rec_tau, rec_key, slopes, kinks = self.rec_tau, self.rec_key, self.slopes, self.kinks
        RX = np.array(self.rec_X)
        Rt = np.array(self.rec_t)
        if states_only:
            return {"t": Rt, "X": RX}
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
                "regimes": self.model.built_regimes(), "h": h, "h_move": h_move}


def integrate_fast(model, man: HubMotion, z0, t_end, h, h_move=None, t_fine=None, states_only=False, *,
                   prefetch=(), cut_swaps=False):
    """:meth:`RealETD2.run` of a model through a manoeuvre: ``(records, events)``."""
    return RealETD2(model, man, prefetch=prefetch, cut_swaps=cut_swaps).run(z0, t_end, h, h_move, t_fine,
                                                                           states_only)
