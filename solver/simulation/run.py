"""simulate: the rig through a manoeuvre and the free vibration after it.

The one entry of the time simulator: checks the arguments, builds the modal model (:mod:`.model`),
runs an integrator (:mod:`.fast` for the tip at (L, v(L)), :mod:`.etd` with ``foreshortening``,
:mod:`.torque` with ``drive="torque"``) on the step schedule (:mod:`.schedule`, the default step
choice :mod:`.step_choice`), samples the dense output (:mod:`.dense`) and returns a
:class:`.result.SimulationResult` with the cables' tensions and compression (:mod:`.cables`), the
payload's distance from its rigid-link place and the link-shape frames of the 3D scene.
"""
from __future__ import annotations

import math

import numpy as np

from ..limits import LIMITS, check_samples, check_steps
from ..frames import to_fixed
from ..manoeuvre import HubMotion, Manoeuvre
from ..parameters import ParameterError, Rig, inert_cables_hint, without_inert_cables
from .cables import compression
from .damping import DEFAULT_ZETA
from .dense import dense_eigen, dense_real
from .etd import integrate_etd
from .fast import integrate_fast
from .model import ModalModel
from .products import mm
from .result import SimulationResult
from .schedule import DEFAULT_STEP
from .step_choice import choose_hold_step, choose_steps, held_energy_gain
from .torque import integrate_torque, servo_gains

#: test switches of :func:`simulate`: the general integrator for the tip at (L, v(L)) too (the
#: reference), and (``_KINK = False``) the T0 = 0 swaps in the hold cut as the reference cuts them
_REFERENCE = False
_KINK = True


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


def check_positive(name, value, *, allow_zero=False):
    """``value`` as a float if it is a finite number > 0 (>= 0 with ``allow_zero``), else a ParameterError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(name, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value}")
    if allow_zero and value < 0 or not allow_zero and value <= 0:
        raise ParameterError(name, f"must be {'>=' if allow_zero else '>'} 0, got {value:g}")
    return value



def simulate(rig: Rig, *, duration: float = 6.0, fs: float = 1000.0, modes: int = 8,
             manoeuvre: HubMotion | None = None, profile: str | None = None, zeta=DEFAULT_ZETA,
             axial_softening: bool = True, centrifugal: bool = False, rotating_frame: bool = True,
             foreshortening: bool = False, drive: str = "angle", servo=(None, None), max_step: float | None = None,
             initial_tip: float | None = None, q0=None, qd0=None,
             frame_fps: float = 30.0, frame_points: int = 31, model: ModalModel | None = None) -> SimulationResult:
    """Simulate the rig through a manoeuvre and the free vibration after it.

    Parameters
    ----------
    rig : Rig
        With its located effects (point masses, rotary inertias, hinges from ``layout_of(rig)``): the
        segmented link's modes and the couplings of a piecewise link (:mod:`.model`).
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
        Geometric softening by the cables' compression (docs/conventions.md), default on.
    centrifugal : bool
        Centrifugal stiffening of the rotating beam (default off).
    rotating_frame : bool
        The ``- rho v theta'^2`` term (default on).
    foreshortening : bool
        Cable lengths from the foreshortened tip ``x = L - 1/2 int v'^2``
        (the potential form of the softening, exactly conservative; default
        off: the tip at ``(L, v(L))`` as docs/conventions.md states).
    drive : {"angle", "torque"}
        Prescribed hub angle, or a motor torque on Jm (feed-forward + PD servo
        ``servo = (kp [N m/rad], kd [N m s/rad])``, default a 20 Hz servo on the rigid inertia).
    max_step : float
        Integration step [s], the same throughout (switches cut steps). Default (None): 20 ms,
        and from the start of the motion a step h / 2^j for as long as needed to keep the
        estimated error of the tip deflection within 0.2 % of its peak (step doubling, see
        :func:`.step_choice.choose_steps`; ``options["move_step"]``, ``["fine_step_until"]``,
        ``["step_error_estimate"]``); a ParameterError if even 20/128 ms does not. With the hub held
        throughout (an initial deflection's free vibration) the whole run's step is 20 ms / 2^j by
        the same estimate over all of it (:func:`.step_choice.choose_hold_step`; ``options["max_step"]``
        is the step taken). ``options["energy_gain"]``: the largest rise of the energy with the hub
        held (:func:`.step_choice.held_energy_gain`), the compression's non-potential work.
    initial_tip, q0, qd0 :
        Initial deflection: mode 1 scaled to a tip deflection [m], or modal
        coordinates and velocities.
    frame_fps, frame_points : link-shape frames for the 3D scene.
    """
    duration = check_positive("duration", duration)
    fs = check_positive("fs", fs)
    frame_fps = check_positive("frame_fps", frame_fps)
    if isinstance(frame_points, bool) or not isinstance(frame_points, (int, np.integer)) or frame_points < 2:
        raise ParameterError("frame_points", f"must be an integer >= 2, got {frame_points!r}")
    check_samples(duration, fs, LIMITS.run_samples)
    if manoeuvre is None:
        manoeuvre = Manoeuvre() if profile is None else Manoeuvre(profile=profile)
    elif profile is not None:
        manoeuvre = Manoeuvre(**{**manoeuvre.to_dict(), "profile": profile})
    h = DEFAULT_STEP if max_step is None else check_positive("max_step", max_step)
    check_steps(duration, h, LIMITS.run_steps, LIMITS.min_step_s)
    if drive not in ("angle", "torque"):
        raise ParameterError("drive", f"must be 'angle' or 'torque', got {drive!r}")
    inert = inert_cables_hint(rig if model is None else model.rig)
    layout = None if model is None else model.layout       # a model's own layout (a band) is kept
    if inert is not None:            # k = 0 or D = 0 without pretension: the rig without cables (cables_inert)
        if model is not None:        # a model of it given: the same settings, cables off
            rig, modes, zeta = model.rig, model.n, model.zeta
            axial_softening, centrifugal = model.axial_softening, model.centrifugal
            rotating_frame, foreshortening = model.rotating_frame, model.foreshortening
            model = None
        rig = without_inert_cables(rig)
    if model is None:
        model = ModalModel(rig, modes, zeta=zeta, axial_softening=axial_softening, centrifugal=centrifugal,
                           rotating_frame=rotating_frame, foreshortening=foreshortening, layout=layout)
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
    # the hub held throughout: the default step for the whole free vibration, by step doubling
    auto_hold = max_step is None and drive == "angle" and not auto and bool(np.any(z0))
    h_move = h

    options = {"duration": duration, "fs": fs, "modes": n, "manoeuvre": {**manoeuvre.to_dict(), "end": manoeuvre.end},
               "zeta": model.zeta.tolist(), "axial_softening": model.axial_softening,
               "foreshortening": model.foreshortening,
               "centrifugal": model.centrifugal, "rotating_frame": model.rotating_frame, "drive": drive,
               "max_step": h, "move_step": h_move}
    if inert is not None:
        options["cables_inert"] = inert
    t_out = np.arange(int(math.floor(duration * fs + 1e-9)) + 1) / fs
    t_frames = np.arange(int(math.floor(duration * frame_fps + 1e-9)) + 1) / frame_fps
    if drive == "angle":
        general = model.foreshortening or _REFERENCE
        cut_swaps = not _KINK
        if auto:
            # the steps the default step choice will ask for first (h and 2 h): their propagators in one go
            h_move, t_fine, rec, events, est, energy_gain = choose_steps(
                model, manoeuvre, z0, duration, h,
                lambda man, z, t_end, hh, hf, tf, part=False: (
                    integrate_etd(model, man, z, t_end, hh, hf, tf) if general
                    else integrate_fast(model, man, z, t_end, hh, hf, tf, states_only=part, prefetch=(h, 2 * h),
                                        cut_swaps=cut_swaps)))
            options["move_step"] = h_move
            options["fine_step_until"] = t_fine
            options["step_error_estimate"] = est
        elif auto_hold:
            h, rec, events, est = choose_hold_step(
                model, duration, h,
                lambda hh, part: (integrate_etd(model, manoeuvre, z0, duration, hh, hh) if general
                                  else integrate_fast(model, manoeuvre, z0, duration, hh, hh, states_only=part,
                                                      cut_swaps=cut_swaps)))
            options["max_step"] = options["move_step"] = h
            options["step_error_estimate"] = est
        elif general:
            rec, events = integrate_etd(model, manoeuvre, z0, duration, h, h_move)
        else:
            rec, events = integrate_fast(model, manoeuvre, z0, duration, h, h_move, cut_swaps=cut_swaps)
        if general:
            Z_out = dense_eigen(model, rec, t_out)
            Z_fr = dense_eigen(model, rec, t_frames)
            nsteps = len(rec[0]) - 1
        else:
            Z_out = dense_real(model, rec, t_out, fs)
            Z_fr = dense_real(model, rec, t_frames, frame_fps)
            nsteps = len(rec["t"]) - 1
        theta_out = manoeuvre.theta(t_out)
        theta_fr = manoeuvre.theta(t_frames)
        options["energy_gain"] = (energy_gain if auto else
                                  held_energy_gain(model, rec, manoeuvre.end if manoeuvre.moving else 0.0))
    else:
        kp, kd = servo
        sol, events, nsteps = integrate_torque(model, manoeuvre, z0, duration, h, kp, kd)
        Y = sol.sol(t_out)
        Z_out, theta_out = Y[2:].T, Y[0]
        Yf = sol.sol(t_frames)
        Z_fr, theta_fr = Yf[2:].T, Yf[0]
        options["servo"] = list(servo_gains(model, kp, kd))
    if not (np.isfinite(Z_out.sum()) and np.isfinite(Z_fr.sum())):       # (a sum is non-finite if any term is)
        raise ParameterError("rig", "the simulation diverges (non-finite state): a mode of this rig is unstable "
                             "or too soft for the small-deflection model")
    q, qd = Z_out[:, :n], Z_out[:, n:]
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    P = compression(T1, T2, l1, l2, x) if model.cables else np.zeros_like(y)
    # payload centre and its ideal (rigid-link) location, rotating frame
    rig = model.rig
    psiL = mm(q, model.r)
    xf = np.einsum("ij,ij->i", mm(q, model.G), q)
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
    """Link-shape frames for the 3D scene: the link in the hub frame at ``npts`` points, the tip, anchors, tensions."""
    rig = model.rig
    s, psi = model.shape_basis(npts)             # (npts,), (n, npts)
    v = q @ psi                                  # (frames, npts)
    X, Y = to_fixed(s[None, :], v, theta[:, None])
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    anchor1 = np.column_stack(to_fixed(0.0, rig.D, theta))
    return {"time_s": t, "s_m": s, "theta_rad": theta, "v_m": v, "x_m": X, "y_m": Y,
            "tip_xy_m": np.column_stack([X[:, -1], Y[:, -1]]), "anchor1_xy_m": anchor1, "anchor2_xy_m": -anchor1,
            "tension1_N": T1, "tension2_N": T2}
