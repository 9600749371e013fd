r"""The model's frequencies at a record's amplitudes: the cables linearised by averaging (issue 21).

The cables are a piecewise-smooth spring: with a pretension both are taut at small motion and one goes
slack each half cycle once the tip passes the slack amplitude ``y_s = T0 l0/(k D)``; with ``T0 = 0`` one
is always taut and its tension, ``~ k D |y|/l0``, compresses the link (the pull). Either way a mode's
frequency depends on how far the tip moves. This module gives each mode's frequency at given modal tip
amplitudes by **equivalent linearisation** (harmonic balance, Krylov-Bogoliubov averaging), then the
exact frequency solver on the linearised rig: far cheaper than the simulator's backbone
(:mod:`solver.simulation.backbone`), against which it is verified (docs/validation.md).

Derivation
----------
Let the tip move as a sum of the modes' motions, ``y = sum_i A_i cos theta_i`` (``A_i`` the tip
amplitude of mode i [m], the phases ``theta_i`` uniform and independent: incommensurate frequencies).
The cables act on the link through two forces (:mod:`solver.simulation.cables`, the one owner of the law):
the transverse pull at the tip ``F(y) = T1 (y - D)/l1 + T2 (y + D)/l2`` [N] and the compression
``P(y) = T1 L/l1 + T2 L/l2`` [N] (its generalised force ``P G q``). Balancing the first harmonic of mode j
(averaging over one period of theta_j and over the other phases) replaces them by the linear ones

.. math::

    K_j = \frac{2}{A_j} \langle F(y) \cos\theta_j \rangle, \qquad
    P_j = 2 \langle P(y) \cos^2\theta_j \rangle                          \qquad (1)

(for ``A_j -> 0``, ``K_j -> <F'(y)>`` over the other modes' motion: the incremental gain). Mode j's
frequency is then mode j of the exact solver with the tip spring ``K_j`` and the compression ``P_j``
(Groups ``Kt``, ``p``): the shape of the mode follows the average stiffness, which a one-mode Galerkin
reduction would not. At small amplitude (1) gives the rig's linearisation
(:func:`solver.parameters.tip_spring_and_axial_load`): ``K = 2 (k D^2/l0^2 + T0 L^2/l0^3)``,
``P = 2 T0 L/l0`` with ``T0 > 0``; ``K = k D^2/l0^2``, ``P = 0`` with ``T0 = 0``.

**The classical case** (one mode, the geometry linearised, ``T_i = max(0, T0 -+ k D y/l0)``): the pull is
``F(y) = k_t y + k_t sat(y; y_s)`` with ``k_t = k D^2/l0^2`` and the saturation ``sat = y`` for
``|y| < y_s``, ``y_s sign y`` beyond: a bilinear spring with preload. The describing function of the
saturation (Gelb and Vander Velde 1968, ch. 2) gives, with ``r = y_s/A``,

.. math::

    K(A) = k_t + \frac{2 k_t}{\pi}\left(\arcsin r + r\sqrt{1 - r^2}\right) \quad (A > y_s),
    \qquad K(A) = 2 k_t \quad (A \le y_s),                                \qquad (2)

and with ``T0 = 0`` the taut cable's tension ``k D |y|/l0`` gives ``P(A) = (8/3\pi) k D A L/l0^2``
(``<|cos| cos^2> = 4/(3 pi)``). The tests check (1) against (2) and the averages below against
quadrature by other means.

Numerics: the averages are trapezoidal sums on a uniform grid of the phases of the modes that move the
tip (at most :data:`MAX_AVERAGED_MODES`, the largest), exact for the harmonics and of order ``N^-2``
across the kinks where a cable switches (``N`` points per phase, about :data:`PHASE_POINTS` in all).
"""
from __future__ import annotations

import math

import numpy as np

from .beam_column import frequency_hz
from .frequency_equation import Groups, eigenvalues, groups_of
from .parameters import ParameterError, Rig, axial_group, stiffness_group
from .simulation.cables import cable_arrays, compression, rest_length, transverse_pull

__all__ = ["equivalent_cables", "amplitude_frequencies", "mode_frequencies_at", "slack_amplitude", "PHASE_POINTS",
           "MAX_AVERAGED_MODES"]

#: phase points of the averaging grid in all (trapezoidal, uniform: this many to the power 1/modes averaged per
#: phase, at most MAX_PHASE_POINTS)
PHASE_POINTS = 20000
MAX_PHASE_POINTS = 256
#: a mode that hardly moves the tip is probed at this many points of its own phase (its gain is linear in cos)
PROBE_POINTS = 8
#: the modes whose motion is averaged over (the largest at the tip); the rest move the tip too little
MAX_AVERAGED_MODES = 3


def slack_amplitude(rig: Rig) -> float | None:
    """The tip amplitude [m] past which one cable goes slack, ``T0 l0/(k D)`` (None without cables or
    without a spring; 0 with ``T0 = 0``: one cable is slack at any motion)."""
    if not rig.cables or rig.k * rig.D <= 0:
        return None
    return float(rig.T0 * rest_length(rig.L, rig.D) / (rig.k * rig.D))


def _phase_grid(amplitudes: np.ndarray, n_points: int):
    """The averaged modes' indices and their phase grid (``len(active)`` axes, ``n_points`` points in all)."""
    order = np.argsort(-amplitudes)
    top = float(amplitudes[order[0]]) if amplitudes.size else 0.0
    active = [int(i) for i in order[:MAX_AVERAGED_MODES] if amplitudes[i] > 1e-6 * top]
    per_phase = min(MAX_PHASE_POINTS, max(8, int(round(n_points ** (1.0 / max(len(active), 1))))))
    theta = 2 * math.pi * np.arange(per_phase) / per_phase
    grids = np.meshgrid(*([theta] * len(active)), indexing="ij")
    return active, [g.ravel() for g in grids]


def _pull_and_compression(L: float, y, D: float, T0: float, k: float, l0: float):
    """The cables' transverse pull and the link's compression [N] at tip deflections ``y`` [m] (the link straight
    along x = L: the linearisation's geometry), by :mod:`solver.simulation.cables`."""
    d1, d2, l1, l2, _, _, T1, T2 = cable_arrays(L, y, D, T0, k, l0)
    return transverse_pull(T1, T2, d1, d2, l1, l2), compression(T1, T2, l1, l2, L)


def equivalent_cables(rig: Rig, tip_amplitudes_m, *, n_points: int = PHASE_POINTS,
                      only=None) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 1: per mode j, the equivalent tip spring ``K_j`` [N/m] and compression ``P_j`` [N].

    ``tip_amplitudes_m``: the modes' tip amplitudes ``A_i`` [m] (>= 0), one per mode (mode order).
    A mode of amplitude 0 gets the incremental gain over the others' motion. ``only``: the modes whose
    ``K_j, P_j`` are wanted (the others are left 0; default all).
    """
    A = np.asarray(tip_amplitudes_m, float).ravel()
    if A.size == 0 or not np.all(np.isfinite(A)) or np.any(A < 0):
        raise ParameterError("tip_amplitudes_m", "must be finite and >= 0, at least one")
    L, D, k, T0 = rig.L, rig.D, rig.k, rig.T0
    l0 = rest_length(L, D)
    K, P = np.zeros(A.size), np.zeros(A.size)
    if not rig.cables:
        return K, P
    active, phases = _phase_grid(A, n_points if A.max() > 0 else 1)
    y_rest = np.zeros_like(phases[0]) if phases else np.zeros(1)
    for i, th in zip(active, phases):
        y_rest = y_rest + A[i] * np.cos(th)
    th_probe = 2 * math.pi * np.arange(PROBE_POINTS) / PROBE_POINTS
    # the active modes share one tip motion (the grid), and every mode that hardly moves the tip shares
    # one probe of it: the cables' forces are evaluated once for each, not once a mode
    F_rest = P_rest = F_probe = P_probe = c_probe = None
    a_probe = max(1e-4 * float(A.max()), 1e-9)
    for j in (range(A.size) if only is None else only):
        if j in active:
            if F_rest is None:
                F_rest, P_rest = _pull_and_compression(L, y_rest, D, T0, k, l0)
            c, a_j, F, Pc = np.cos(phases[active.index(j)]), A[j], F_rest, P_rest
        else:
            # a mode that hardly moves the tip: probe it on its own phase over the others' motion
            if F_probe is None:
                y = (y_rest[:, None] + a_probe * np.cos(th_probe)[None, :]).ravel()
                c_probe = np.broadcast_to(np.cos(th_probe)[None, :], (y_rest.size, PROBE_POINTS)).ravel()
                F_probe, P_probe = _pull_and_compression(L, y, D, T0, k, l0)
            c, a_j, F, Pc = c_probe, a_probe, F_probe, P_probe
        K[j] = 2.0 * float(np.mean(F * c)) / a_j
        P[j] = 2.0 * float(np.mean(Pc * c * c))
    return K, P


def amplitude_frequencies(rig: Rig, tip_amplitudes_m, *, modes: int | None = None,
                          n_points: int = PHASE_POINTS) -> np.ndarray:
    """Each mode's frequency [Hz] with the modes moving the tip by ``tip_amplitudes_m`` [m] (Eq. 1).

    Returns one frequency per amplitude given (``modes``: how many, default all given). All zero
    amplitudes give the linear frequencies of the rig with the cables at rest (both taut with T0 > 0,
    one with T0 = 0, as the frequency solver).
    """
    A = np.asarray(tip_amplitudes_m, float).ravel()
    n = A.size if modes is None else int(modes)
    A = np.concatenate([A, np.zeros(max(0, n - A.size))])[:n]
    K, P = equivalent_cables(rig, A, n_points=n_points)
    G0 = groups_of(rig)
    if not rig.cables or not np.any(A > 0):
        lam = eigenvalues(G0, n)[0]
        return frequency_hz(lam, float(G0.omega_scale[0]))
    G = Groups(p=axial_group(P, rig.L, rig.EI), Kt=stiffness_group(K, rig.L, rig.EI),
               **{f: np.repeat(getattr(G0, f), n) for f in ("kh", "Mp", "Gamma", "eps", "omega_scale")})
    lam = eigenvalues(G, n)
    return frequency_hz(lam[np.arange(n), np.arange(n)], float(G0.omega_scale[0]))


def mode_frequencies_at(rig: Rig, tip_amplitudes_m, modes) -> np.ndarray:
    """Per row ``i`` of ``tip_amplitudes_m`` (the modes' tip amplitudes [m], one row per moment), the frequency
    [Hz] of mode ``modes[i]`` alone: :func:`amplitude_frequencies`'s ``[modes[i]]`` entry of that row, with
    Eq. 1 averaged for that mode only and the exact solver called once for all rows (a backbone's segments)."""
    rows = np.atleast_2d(np.asarray(tip_amplitudes_m, float))
    which = np.asarray(modes, int).ravel()
    if which.size != rows.shape[0] or np.any(which < 0) or np.any(which >= rows.shape[1]):
        raise ParameterError("modes", "one mode index per row of tip amplitudes, each within the row")
    G0 = groups_of(rig)
    n = int(which.max()) + 1
    if not rig.cables:
        lam = eigenvalues(G0, n)[0]
        return frequency_hz(lam[which], float(G0.omega_scale[0]))
    K, P = np.zeros(which.size), np.zeros(which.size)
    moving = np.array([bool(np.any(r > 0)) for r in rows])
    lin_K, lin_P = equivalent_cables(rig, np.zeros(rows.shape[1]), only=[0])   # at rest (any mode: the same)
    for i, (r, j) in enumerate(zip(rows, which)):
        if moving[i]:
            Kj, Pj = equivalent_cables(rig, r, only=[int(j)])
            K[i], P[i] = Kj[j], Pj[j]
        else:
            K[i], P[i] = lin_K[0], lin_P[0]
    G = Groups(p=P * rig.L**2 / rig.EI, Kt=stiffness_group(K, rig.L, rig.EI),
               **{f: np.repeat(getattr(G0, f), which.size) for f in ("kh", "Mp", "Gamma", "eps", "omega_scale")})
    lam = eigenvalues(G, n)
    f = frequency_hz(lam[np.arange(which.size), which], float(G0.omega_scale[0]))
    if not np.all(moving):                 # all zero amplitudes: the rig's linear frequencies (as the solver)
        lin = frequency_hz(eigenvalues(G0, n)[0], float(G0.omega_scale[0]))
        f = np.where(moving, f, lin[which])
    return f
