"""Torque drive: the hub angle a degree of freedom, driven by a motor torque on Jm.

``drive="torque"``: theta is free, with the motor inertia Jm; the motor torque is a feed-forward
(the rigid inertia times the profile's acceleration) plus a PD servo on the profile::

    tau_m = J theta_r'' + kp (theta_r - theta) + kd (theta_r' - theta'),
    J = Jm + int rho s^2 ds + sum_j (m_j s_j^2 + J_j) + mp (L + e)^2 + Jp   [kg m^2]

(the stations' share: :mod:`.model`; ``rho L^3/3`` for the uniform link)

(default: a 20 Hz servo, damping ratio 0.7, on J). With the modal coordinates q (:mod:`.model`)
the coupled equations are::

    [[J + q^T Sc q, b^T], [b, I]] [theta'', q''] = [tau_m - 2 theta' (Sc q . q'),
                                                   -C q' - K_b q - dVc/dq + theta'^2 Sc q]

integrated by ``scipy.integrate.solve_ivp`` (LSODA, rtol 1e-8, atol 1e-12, at most the step h),
the taut/slack switches as its events (the tensions before clipping, :mod:`.cables`).
"""
from __future__ import annotations

import math

import numpy as np

from .cables import compression, transverse_pull


def servo_gains(model, kp, kd):
    """``(kp [N m/rad], kd [N m s/rad], J [kg m^2])``: the given gains, or the default 20 Hz servo on J."""
    J = model.rig.Jm + model.rigid_inertia
    wn = 2 * math.pi * 20.0
    kp = J * wn**2 if kp is None else float(kp)
    kd = 2 * 0.7 * J * wn if kd is None else float(kd)
    return kp, kd, J


def integrate_torque(model, man, z0, t_end, h, kp, kd):
    """theta as a DOF driven by a motor torque on Jm (feed-forward + PD servo), solve_ivp LSODA.

    Returns ``(solution with dense output of (theta, theta', q, q'), events (t, cable, None), steps)``.
    """
    from scipy.integrate import solve_ivp

    n = model.n
    rig = model.rig
    kp, kd, J_rigid = servo_gains(model, kp, kd)
    Sc = model.spin_matrix
    J0 = J_rigid
    b = model.b
    soft = model.axial_softening

    def grad_cables(q):
        if not model.cables:
            return np.zeros(n)
        x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
        x, y, l1, l2, T1, T2 = (float(v) for v in (x, y, l1, l2, T1, T2))
        gr = transverse_pull(T1, T2, y - rig.D, y + rig.D, l1, l2) * model.a
        if soft:
            gr = gr - compression(T1, T2, l1, l2, x) * (model.G @ q)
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
