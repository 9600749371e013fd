"""Shapers as impulse sequences designed from the model (issue 12): the residual vibration (S2), the ZV, ZVD
and EI shapers (S3)-(S5) and their convolution over modes (S6); (S1), the shaped command, is in
:mod:`solver.shaping`.

Residual vibration of one mode (Singer and Seering 1990)
--------------------------------------------------------
A mode ``q'' + 2 zeta w q' + w^2 q = f(t)`` driven by any command convolved with the impulses
responds, after the last impulse and the end of the command, as the superposition of the
unshaped response shifted by ``t_j`` and scaled by ``A_j``. With ``w_d = w sqrt(1 - zeta^2)`` the
unshaped free vibration is ``R e^(-zeta w t) sin(w_d t + phi)``, so the shaped one is
``R e^(-zeta w t) Im[e^(i (w_d t + phi)) sum_j A_j e^(zeta w t_j) e^(-i w_d t_j)]``. Compared with
the unshaped move's vibration when *each* move ends (the shaped one ``t_N`` later, so after
``t_N`` more of decay) the ratio of the amplitudes is the percentage residual vibration

    V(w, zeta) = e^(-zeta w t_N) sqrt(C^2 + S^2),                                      (S2)
    C = sum_j A_j e^(zeta w t_j) cos(w_d t_j),   S = sum_j A_j e^(zeta w t_j) sin(w_d t_j),

Singer and Seering (1990), "Preshaping command inputs to reduce system vibration", ASME J. Dyn.
Syst. Meas. Control 112, 76-82. It is independent of the command, so the shaper can be
designed for impulses and used with any profile. :func:`percentage_vibration` evaluates (S2).

The shapers (``K = exp(-zeta pi / sqrt(1 - zeta^2))``, ``T_d = 2 pi / w_d``)
------------------------------------------------------------------------------
* **ZV** (Singer and Seering 1990): ``V(w_m) = 0`` with two impulses:
  ``A = [1, K]/(1 + K)``, ``t = [0, T_d/2]``. With (S2): ``A_2 e^(zeta w t_2) = A_1`` and the
  phases differ by ``pi``, so C = S = 0.                                               (S3)
* **ZVD** (Singer and Seering 1990): also ``dV/dw(w_m) = 0`` (robust to a frequency error):
  ``A = [1, 2K, K^2]/(1 + K)^2``, ``t = [0, T_d/2, T_d]``, the ZV convolved with itself. (S4)
* **EI**, extra-insensitive (Singhose, Seering and Singer 1994, "Residual vibration reduction
  using vector diagrams to generate shaping inputs", ASME J. Mech. Design 116, 654-659;
  Singhose, Derezinski and Singer 1996, J. Guidance Control Dyn. 19, 385-391): the vibration at
  the model frequency is allowed up to a tolerance ``V_tol`` instead of zero, in exchange for
  zero vibration at two frequencies ``w_l < w_m < w_h``, which widens the band where
  ``V <= V_tol``. Three impulses; the conditions are ``sum A = 1``, ``V(w_m) = V_tol``,
  ``dV/dw(w_m) = 0`` (the hump's top at the model frequency), ``C = S = 0`` at ``w_l`` and at
  ``w_h``: six equations for ``A_1, A_3, t_2, t_3, w_l, w_h``. Undamped they have the closed
  form ``A = [(1 + V_tol)/4, (1 - V_tol)/2, (1 + V_tol)/4]``, ``t = [0, T/2, T]``
  (then ``V(w) = |A_2 - 2 A_1 cos(w T/2)|``, which is ``V_tol`` with zero slope at
  ``w T/2 = pi``); damped, they are solved here by Newton's method (least squares) from the
  undamped solution, continued in zeta, in the time ``w_m t``, and checked.            (S5)
* **Multi-mode** (Singhose, Crain and Seering 1997, "Convolved and simultaneous two-mode input
  shapers", IEE Proc. Control Theory Appl. 144, 515-520): the convolution of the shapers of
  each mode. Its transfer function is the product of theirs, so the vibration of mode i is
  ``V_i(w_i) prod_(j != i) V_j(w_i)`` and each factor is at most 1: every mode keeps at least
  its own shaper's suppression. The time penalty is the sum of the shapers' durations.  (S6)

The design frequencies are the rig's (:func:`solver.frequencies.natural_frequencies`, any effect,
with or without cables as ``rig.cables`` says), the damping the scenario's modal ``zeta``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache, reduce

import numpy as np

from ..frequencies import natural_frequencies
from ..parameters import ParameterError, Rig
from ..simulation import DEFAULT_ZETA
from ..simulation.damping import zeta_array

SHAPERS = ("zv", "zvd", "ei")
#: the EI shaper's vibration tolerance V_tol when none is given (5 %, Singhose et al.'s usual choice)
DEFAULT_EI_TOLERANCE = 0.05
#: modes a multi-mode shaper may cover (the convolution of N three-impulse shapers has up to 3^N impulses)
MAX_SHAPER_MODES = 4
#: the design-frequency errors of the robustness sweep: -30 % to +30 %, 61 values
DEFAULT_DELTAS = np.linspace(-0.3, 0.3, 61)
#: impulse times closer than this are merged [s]
_MERGE_S = 1e-12


# ---------------------------------------------------------------------------------------- (S2)
def percentage_vibration(times_s, amplitudes, omega, zeta):
    """Eq. (S2): residual vibration of a mode ``(omega [rad/s], zeta)`` after the impulses, as a
    fraction of the unshaped move's (1 = no suppression). ``omega`` may be an array."""
    t = np.asarray(times_s, float)
    A = np.asarray(amplitudes, float)
    w = np.asarray(omega, float)[..., None]
    z = float(zeta)
    wd = w * math.sqrt(1.0 - z * z)
    grow = np.exp(z * w * (t - t[-1]))              # e^(-zeta w t_N) e^(zeta w t_j), never overflowing
    C = (A * grow * np.cos(wd * t)).sum(axis=-1)
    S = (A * grow * np.sin(wd * t)).sum(axis=-1)
    return np.hypot(C, S)


# ---------------------------------------------------------------------------------------- (S3-S5)
def _check_zeta(zeta) -> float:
    z = float(zeta)
    if not math.isfinite(z) or not 0.0 <= z < 1.0:
        raise ParameterError("zeta", f"must be in [0, 1), got {zeta!r}")
    return z


def check_tolerance(tolerance) -> float:
    """The EI shaper's vibration tolerance (a fraction, 0 < V_tol < 1) or a ParameterError naming it."""
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.floating, np.integer)):
        raise ParameterError("shaper_tolerance", f"must be a number, got {tolerance!r}")
    v = float(tolerance)
    if not math.isfinite(v) or not 0.0 < v < 1.0:
        raise ParameterError("shaper_tolerance", f"must be above 0 % and below 100 %, got {100 * v:g} %")
    return v


@lru_cache(maxsize=64)
def _ei_normalised(zeta: float, vtol: float):
    """The EI shaper of (S5) in the time ``tau = w_m t``: ``(tau (3,), A (3,), w_l/w_m, w_h/w_m)``."""
    from scipy.optimize import least_squares

    x_half = math.acos((1.0 - vtol) / (1.0 + vtol)) / math.pi       # undamped zeros at 1 -+ x_half
    A1, A3 = (1.0 + vtol) / 4.0, (1.0 + vtol) / 4.0
    x = np.array([A1, A3, math.pi, 2 * math.pi, 1.0 - x_half, 1.0 + x_half])
    if zeta == 0.0:
        return (np.array([0.0, math.pi, 2 * math.pi]), np.array([A1, 1.0 - A1 - A3, A3]), x[4], x[5])
    def equations(x, z):
        A1, A3, t2, t3, wl, wh = x
        A = np.array([A1, 1.0 - A1 - A3, A3])
        tau = np.array([0.0, t2, t3])
        c = complex(z, math.sqrt(1.0 - z * z))
        e = A * np.exp(tau * c)                       # H(w) = sum A_j exp(w tau_j c) at w = 1, and dH/dw
        Hm, dHm = e.sum(), (e * tau * c).sum()
        decay = math.exp(-z * t3)
        V = decay * abs(Hm)
        # dV/dw = decay (|H|' - z t3 |H|), |H|' = Re(conj(H) H')/|H|  (V > 0 near the solution: V = V_tol)
        dV = decay * ((Hm.conjugate() * dHm).real / max(abs(Hm), 1e-300) - z * t3 * abs(Hm))
        Hl = (A * np.exp(wl * tau * c)).sum()
        Hh = (A * np.exp(wh * tau * c)).sum()
        return np.array([V - vtol, dV, Hl.real, Hl.imag, Hh.real, Hh.imag])

    # continuation in zeta from the undamped closed form (the damped solution moves smoothly with zeta)
    steps = max(1, int(math.ceil(zeta / 0.05)))
    res = math.inf
    try:
        with np.errstate(all="ignore"):
            for z in np.linspace(0.0, zeta, steps + 1)[1:]:
                sol = least_squares(equations, x, args=(float(z),), xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm")
                x = sol.x
            res = float(np.max(np.abs(equations(x, zeta))))
    except (ValueError, ArithmeticError):
        pass
    A1, A3, t2, t3, wl, wh = x
    A = np.array([A1, 1.0 - A1 - A3, A3])
    if not (res < 1e-9 and np.all(A > 0) and 0 < t2 < t3 and wl < 1.0 < wh):
        raise ParameterError("shaper_tolerance", f"no extra-insensitive shaper found for zeta = {zeta:g} with a "
                                                 f"tolerance of {100 * vtol:g} % (its conditions left at {res:.2g}): "
                                                 "try ZVD, or another tolerance")
    return np.array([0.0, t2, t3]), A, wl, wh


def mode_shaper(kind: str, frequency_hz: float, zeta: float = 0.0, tolerance: float = DEFAULT_EI_TOLERANCE):
    """``(times_s, amplitudes)`` of the one-mode shaper (S3), (S4) or (S5) for a mode at
    ``frequency_hz`` with damping ratio ``zeta``; ``tolerance`` is the EI shaper's V_tol (fraction)."""
    if kind not in SHAPERS:
        raise ParameterError("shaper", f"unknown shaper {kind!r} (known: {', '.join(SHAPERS)})")
    f = float(frequency_hz)
    if not (math.isfinite(f) and f > 0):
        raise ParameterError("frequencies_hz", f"must be finite and > 0, got {frequency_hz!r}")
    z = _check_zeta(zeta)
    w = 2 * math.pi * f
    wd = w * math.sqrt(1.0 - z * z)
    K = math.exp(-z * math.pi / math.sqrt(1.0 - z * z))
    if kind == "zv":
        return np.array([0.0, math.pi / wd]), np.array([1.0, K]) / (1.0 + K)
    if kind == "zvd":
        return np.array([0.0, math.pi / wd, 2 * math.pi / wd]), np.array([1.0, 2 * K, K * K]) / (1.0 + K) ** 2
    tau, A, _, _ = _ei_normalised(z, check_tolerance(tolerance))
    return tau / w, A.copy()


def convolve(a, b):
    """(S6): the convolution of two impulse sequences ``(times, amplitudes)``, coincident times merged."""
    t = (np.asarray(a[0], float)[:, None] + np.asarray(b[0], float)[None, :]).ravel()
    A = (np.asarray(a[1], float)[:, None] * np.asarray(b[1], float)[None, :]).ravel()
    order = np.argsort(t, kind="stable")
    t, A = t[order], A[order]
    keep = np.concatenate([[True], np.diff(t) > _MERGE_S])
    groups = np.cumsum(keep) - 1
    return t[keep], np.bincount(groups, weights=A)


@dataclass(frozen=True)
class Shaper:
    """An impulse sequence designed for the modes ``frequencies_hz`` with damping ``zeta``.

    ``times_s`` from 0, ``amplitudes`` positive, summing to 1; ``tolerance`` is the EI shaper's
    V_tol (fraction; None for ZV and ZVD)."""

    kind: str
    times_s: tuple
    amplitudes: tuple
    frequencies_hz: tuple
    zeta: tuple
    tolerance: float | None = None

    @property
    def modes(self) -> int:
        return len(self.frequencies_hz)

    @property
    def duration_s(self) -> float:
        """The time penalty: the shaped move ends this much later than the profile alone [s]."""
        return float(self.times_s[-1])

    def vibration(self, frequency_hz, zeta) -> np.ndarray:
        """(S2) of this sequence for a mode at ``frequency_hz`` (array) with damping ``zeta``."""
        return percentage_vibration(self.times_s, self.amplitudes, 2 * np.pi * np.asarray(frequency_hz, float), zeta)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "modes": self.modes, "times_s": list(self.times_s),
                "amplitudes": list(self.amplitudes), "design_frequencies_hz": list(self.frequencies_hz),
                "design_zeta": list(self.zeta),
                "tolerance_pct": None if self.tolerance is None else 100 * self.tolerance,
                "duration_s": self.duration_s,
                "design_vibration_pct": [100 * float(self.vibration(f, z)) for f, z in zip(self.frequencies_hz, self.zeta)]}


def check_shaper_modes(modes, model_modes: int | None = None) -> int:
    """The number of modes a shaper covers: an integer from 1 to MAX_SHAPER_MODES and at most the model's."""
    if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)):
        raise ParameterError("shaper_modes", f"must be an integer, got {modes!r}")
    hi = MAX_SHAPER_MODES if model_modes is None else min(MAX_SHAPER_MODES, int(model_modes))
    if not 1 <= modes <= hi:
        why = (f"the model has {model_modes} mode{'s' if model_modes != 1 else ''}"
               if model_modes is not None and model_modes < MAX_SHAPER_MODES and modes > model_modes
               else f"at most {MAX_SHAPER_MODES} (a convolution of up to 3^{MAX_SHAPER_MODES} impulses)")
        raise ParameterError("shaper_modes", f"must be from 1 to {hi} ({why}), got {modes}")
    return int(modes)


def design_shaper(rig: Rig, kind: str = "zvd", modes: int = 1, *, zeta=DEFAULT_ZETA,
                  tolerance: float | None = None, frequencies_hz=None, design_scale=1.0,
                  model_modes: int | None = None) -> Shaper:
    """The shaper for the first ``modes`` modes of ``rig`` (S3-S6).

    Parameters
    ----------
    rig : Rig
        The design model: its frequencies from :func:`solver.frequencies.natural_frequencies`
        (with or without cables as ``rig.cables``, any effect).
    kind : {"zv", "zvd", "ei"}
    modes : int
        Modes covered, by convolution (1 to MAX_SHAPER_MODES, at most ``model_modes``).
    zeta : float or sequence
        Modal damping ratios (one, or one per mode, the last repeated), as the simulator takes them.
    tolerance : float
        EI's vibration tolerance V_tol (fraction, default 0.05); validated for any kind.
    frequencies_hz : sequence, optional
        Design frequencies instead of the rig's [Hz].
    design_scale : float or sequence
        The design frequencies are multiplied by it (1 + delta: a design-frequency error; one
        value, or one per mode).
    """
    if kind not in SHAPERS:
        raise ParameterError("shaper", f"unknown shaper {kind!r} (known: {', '.join(SHAPERS)})")
    modes = check_shaper_modes(modes, model_modes)
    vtol = DEFAULT_EI_TOLERANCE if tolerance is None else check_tolerance(tolerance)
    if frequencies_hz is None:
        f = natural_frequencies(rig, modes)
    else:
        f = np.asarray(frequencies_hz, float).ravel()
        if f.size < modes:
            raise ParameterError("frequencies_hz", f"needs {modes} values, got {f.size}")
        f = f[:modes]
    scale = np.broadcast_to(np.asarray(design_scale, float), (modes,)) if np.ndim(design_scale) == 0 \
        else np.asarray(design_scale, float)[:modes]
    f = f * scale
    if not np.all(np.isfinite(f) & (f > 0)):
        raise ParameterError("design_scale", "the design frequencies must be finite and > 0")
    z = zeta_array(zeta, modes)
    seq = reduce(convolve, (mode_shaper(kind, fi, zi, vtol) for fi, zi in zip(f, z)))     # modes >= 1
    return Shaper(kind=kind, times_s=tuple(float(v) for v in seq[0]), amplitudes=tuple(float(v) for v in seq[1]),
                  frequencies_hz=tuple(float(v) for v in f), zeta=tuple(float(v) for v in z),
                  tolerance=vtol if kind == "ei" else None)

