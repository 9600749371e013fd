"""Time integration of the Hermite FE model (:mod:`solver.fem`): the independent check of the simulator.

Newmark's average acceleration (beta = 1/4, gamma = 1/2) on the FE matrices
of the bare link and payload (``assemble(rig, n, cables=False)``), with the
same physics as :mod:`solver.simulation` written again from the FE side:

    M u'' + C u' + K_b u = - theta'' M r + theta'^2 S u + F_cables(u)

* ``r`` interpolates the rigid field ``s`` (node deflection s_j, slope 1, on both sides of a
  hinge), so ``M r`` is the inertial forcing of the link, its stations and the payload;
* ``S = M`` minus the rotary inertias (the payload's ``Jp``, the stations' ``J``; rotating-frame term);
* located effects (point masses, rotary inertias, hinges: ``layout_of(rig)``) as
  :func:`solver.fem.assemble` meshes them (a node at every station);
* the cables as they are: tip at ``(L, u_tip)`` (or, with ``foreshortening``,
  ``x = L - 1/2 u^T Kg u``), anchors at ``(0, +-D)``,
  ``T_i = max(0, T0 + k (l_i - l0))``, transverse pull at the tip and, with
  the axial softening, ``P Kg u``, ``P = sum T_i x/l_i``;
* ``C = M Phi diag(2 zeta omega) Phi^T M`` in the FE's own modes of the
  linearised rig (cables as the rig says).

Each step is solved by a modified Newton iteration (effective matrix of
the linearised system, factorised once). It shares nothing with the modal
simulator except :class:`~solver.parameters.Rig` and the manoeuvre.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import eigh, lu_factor, lu_solve

from .fem import assemble
from .link_layout import LinkLayout
from .manoeuvre import Manoeuvre
from .parameters import Rig, rig_tip_spring_and_axial_load

__all__ = ["FETransient", "fe_simulate", "FEFreeDecay", "fe_free_decay"]


@dataclass
class FETransient:
    time_s: np.ndarray
    theta_rad: np.ndarray
    tip_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    u: np.ndarray | None
    n_elements: int
    iterations: int


def fe_simulate(rig: Rig, *, duration: float, dt: float = 5e-4, n_elements: int = 40,
                manoeuvre: Manoeuvre | None = None, zeta=0.0, axial_softening: bool = True,
                foreshortening: bool = False, rotating_frame: bool = True, u0=None,
                keep_states: bool = False, tol: float = 1e-11, layout: LinkLayout | None = None) -> FETransient:
    """Integrate the FE model through the manoeuvre; outputs at every step (``dt``). ``layout``: the
    link's segments and stations as :func:`solver.fem.assemble` takes them (default the rig's own)."""
    man = manoeuvre or Manoeuvre()
    model = assemble(rig, n_elements, cables=False, layout=layout)
    M, Kb, Kg = model.M, model.K_bending, model.K_geometric_unit
    dofs = model.dofs
    nd = len(dofs)
    tip = model.tip_index
    # the rigid rotation: deflection s at every node, slope 1 on every slope DOF (both sides of a hinge)
    full_r = np.ones(int(dofs.max()) + 1)
    full_r[0:2 * (model.n_elements + 1):2] = model.nodes
    b = M @ full_r[dofs]
    S = M.copy() if model.M_rotary is None else M - model.M_rotary
    if not rotating_frame:
        S[:] = 0.0
    L, D, k, T0 = rig.L, rig.D, rig.k, rig.T0
    l0 = math.hypot(L, D)
    cables = rig.cables
    soft = axial_softening or foreshortening
    # linearised system (the rig's own): damping modes and the Newton matrix
    K_tip, P0 = rig_tip_spring_and_axial_load(rig)
    K_lin = Kb.copy()
    K_lin[tip, tip] += K_tip
    if soft:
        K_lin -= P0 * Kg
    w2, Phi = eigh(K_lin, M)
    omega = np.sqrt(np.maximum(w2, 0.0))
    z = np.atleast_1d(np.asarray(zeta, float))
    z = np.concatenate([z, np.full(max(0, nd - z.size), z[-1])])[:nd]
    MP = M @ Phi
    C = (MP * (2 * z * omega)) @ MP.T

    def cable_force(u):
        """(force vector, T1, T2)."""
        f = np.zeros(nd)
        if not cables:
            return f, 0.0, 0.0
        y = u[tip]
        Kgu = Kg @ u if soft else None
        x = L - 0.5 * float(u @ Kgu) if foreshortening else L
        l1, l2 = math.hypot(x, y - D), math.hypot(x, y + D)
        T1 = max(0.0, T0 + k * (l1 - l0))
        T2 = max(0.0, T0 + k * (l2 - l0))
        f[tip] -= T1 * (y - D) / l1 + T2 * (y + D) / l2
        if soft:
            f += (T1 * x / l1 + T2 * x / l2) * Kgu
        return f, T1, T2

    nsteps = int(round(duration / dt))
    t = np.arange(nsteps + 1) * dt
    th, dth, ddth = man(t)
    u = np.zeros(nd) if u0 is None else np.asarray(u0, float).copy()
    v = np.zeros(nd)
    fc, T1, T2 = cable_force(u)
    a = np.linalg.solve(M, -ddth[0] * b + dth[0] ** 2 * (S @ u) + fc - C @ v - Kb @ u)
    c0, c1 = 4.0 / dt**2, 2.0 / dt
    Keff = K_lin + c0 * M + c1 * C
    lu = lu_factor(Keff)
    tips = np.empty(nsteps + 1)
    ten1, ten2 = np.empty(nsteps + 1), np.empty(nsteps + 1)
    tips[0], ten1[0], ten2[0] = u[tip], T1, T2
    states = [u.copy()] if keep_states else None
    iters = 0
    for i in range(1, nsteps + 1):
        f_ext = -ddth[i] * b
        w2i = dth[i] ** 2
        # predictor: u_{n+1} = u_n + dt v + dt^2/4 (a + a_{n+1})
        un = u + dt * v + 0.25 * dt * dt * a
        for it in range(50):
            an = c0 * (un - u - dt * v) - a      # Newmark: a_{n+1} = 4/dt^2 (u_{n+1} - u_n - dt v_n) - a_n
            vn = v + 0.5 * dt * (a + an)
            fc, T1, T2 = cable_force(un)
            R = M @ an + C @ vn + Kb @ un - f_ext - w2i * (S @ un) - fc
            du = lu_solve(lu, -R)
            un = un + du
            iters += 1
            if np.max(np.abs(du)) <= tol * max(1e-12, np.max(np.abs(un))):
                break
        an = c0 * (un - u - dt * v) - a
        vn = v + 0.5 * dt * (a + an)
        u, v, a = un, vn, an
        fc, T1, T2 = cable_force(u)
        tips[i], ten1[i], ten2[i] = u[tip], T1, T2
        if keep_states:
            states.append(u.copy())
    return FETransient(time_s=t, theta_rad=th, tip_m=tips, tension1_N=ten1, tension2_N=ten2,
                       u=np.array(states) if keep_states else None, n_elements=n_elements, iterations=iters)


@dataclass
class FEFreeDecay:
    """A free decay of :func:`fe_free_decay`: the tip and the tensions at the sample times."""

    time_s: np.ndarray
    tip_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    switches: int             # cable switches located as events
    frequencies_hz: np.ndarray   # the linearised FE modes kept (the damping's modes) [Hz]


def fe_free_decay(rig: Rig, *, duration: float, fs: float = 200.0, tap_Ns: float = 4e-3, tap_station: float | None = None,
                  zeta=0.01, n_modes: int = 6, n_elements: int = 40, T0_cables: tuple[float, float] | None = None,
                  T0_rate: float = 0.0, axial_softening: bool = True, rtol: float = 1e-10) -> FEFreeDecay:
    """The hub held, the link tapped: the FE free decay, cables switching as located events (issue 21).

    The FE model of :func:`fe_simulate` (bare link and payload of :func:`solver.fem.assemble`, the
    cables as they are, ``T_i = max(0, T0_i + k (l_i - l0))``, their transverse pull at the tip and,
    with ``axial_softening``, the compression ``P Kg u``) reduced to its ``n_modes`` lowest modes of the
    linearised rig (``u = Phi q``, ``Phi^T M Phi = I``), with modal damping ``zeta`` in those modes.
    The reduced equations are integrated by DOP853 (``rtol``) from one cable switch to the next: the
    switching functions ``g_i = T0_i + k (l_i - l0)`` are events, so each smooth piece is integrated
    as smooth. Nothing is shared with the modal simulator (its mode shapes, cable law or integrators).

    Parameters
    ----------
    tap_Ns : float
        The tap's impulse [N s] on the deflection at ``tap_station`` [m] (default the tip),
        given at t = 0 to the link at rest in its static equilibrium.
    T0_cables : (float, float), optional
        The two cables' pretensions [N] (cable 1 at ``+D``, cable 2 at ``-D``); default ``rig.T0`` both:
        an unequal pair pulls the tip off the axis (the static equilibrium is found first).
    T0_rate : float
        Creep [N/s]: both pretensions fall as ``T0_i - T0_rate t`` (not below 0).
    """
    model = assemble(rig, n_elements, cables=False)
    M, Kb, Kg = model.M, model.K_bending, model.K_geometric_unit
    tip = model.tip_index
    K_tip, P0 = rig_tip_spring_and_axial_load(rig)
    K_lin = Kb.copy()
    K_lin[tip, tip] += K_tip
    if axial_softening:
        K_lin -= P0 * Kg
    w2, Phi = eigh(K_lin, M)
    Phi = Phi[:, :n_modes]
    omega = np.sqrt(np.maximum(w2[:n_modes], 0.0))
    z = np.atleast_1d(np.asarray(zeta, float))
    z = np.concatenate([z, np.full(max(0, n_modes - z.size), z[-1])])[:n_modes]
    Kbm, Kgm, a_tip = Phi.T @ Kb @ Phi, Phi.T @ Kg @ Phi, Phi[tip].copy()
    damp = 2 * z * omega
    L, D, k = rig.L, rig.D, rig.k
    l0 = math.hypot(L, D)
    T01, T02 = (rig.T0, rig.T0) if T0_cables is None else (float(T0_cables[0]), float(T0_cables[1]))
    cables = rig.cables

    def switching(t, y):
        """``(g1, g2, l1, l2)``: the tensions before clipping [N] and the lengths [m] at time t, tip y."""
        l1, l2 = math.hypot(L, y - D), math.hypot(L, y + D)
        return (max(T01 - T0_rate * t, 0.0) + k * (l1 - l0), max(T02 - T0_rate * t, 0.0) + k * (l2 - l0), l1, l2)

    def force(t, q):
        if not cables:
            return np.zeros(n_modes), 0.0, 0.0
        y = float(a_tip @ q)
        g1, g2, l1, l2 = switching(t, y)
        T1, T2 = max(g1, 0.0), max(g2, 0.0)
        f = -(T1 * (y - D) / l1 + T2 * (y + D) / l2) * a_tip
        if axial_softening:
            f = f + (T1 * L / l1 + T2 * L / l2) * (Kgm @ q)
        return f, T1, T2

    def rhs(t, s):
        q, qd = s[:n_modes], s[n_modes:]
        return np.concatenate([qd, -Kbm @ q - damp * qd + force(t, q)[0]])

    # the static equilibrium (unequal pretensions pull the tip off the axis): Newton on Kb q = f(q)
    q = np.zeros(n_modes)
    for _ in range(50):
        r = Kbm @ q - force(0.0, q)[0]
        if np.max(np.abs(r)) < 1e-14 * max(1.0, float(np.max(np.abs(Kbm @ q)))):
            break
        q = q - np.linalg.solve(np.diag(omega**2), r)
    station = model.nodes[-1] if tap_station is None else float(tap_station)
    node = int(round(station / rig.L * model.n_elements))
    dof = int(np.flatnonzero(model.dofs == 2 * node)[0])
    qd = tap_Ns * Phi[dof]                       # M v0 = J e_dof, qd0 = Phi^T M v0
    events = []
    for i in (0, 1):
        def ev(t, s, i=i):
            return switching(t, float(a_tip @ s[:n_modes]))[i]
        ev.terminal = True
        events.append(ev)
    t_out = np.arange(int(round(duration * fs)) + 1) / fs
    tips = np.empty(t_out.size)
    state = np.concatenate([q, qd])
    t_now, j, switches = 0.0, 0, 0
    while j < t_out.size:
        sol = solve_ivp(rhs, (t_now, duration + 1.0 / fs), state, method="DOP853", rtol=rtol, atol=1e-14,
                        events=events if cables else None, dense_output=True)
        t_end = float(sol.t[-1])
        upto = int(np.searchsorted(t_out, t_end, side="right")) if sol.status == 1 else t_out.size
        if upto > j:
            tips[j:upto] = a_tip @ sol.sol(t_out[j:upto])[:n_modes]
            j = upto
        if sol.status != 1:
            break
        switches += 1
        # step past the switch: the event's root, nudged so the integrator does not stop at it again
        state = sol.y[:, -1]
        state = state + rhs(t_end, state) * 1e-9
        t_now = t_end + 1e-9
    ten = np.array([switching(t, y)[:2] for t, y in zip(t_out, tips)])
    return FEFreeDecay(time_s=t_out, tip_m=tips, tension1_N=np.maximum(ten[:, 0], 0.0),
                       tension2_N=np.maximum(ten[:, 1], 0.0), switches=switches,
                       frequencies_hz=omega / (2 * math.pi))
