"""Input shaping designed from the model: ZV, ZVD, EI and multi-mode shapers (issue 12).

A shaper is a sequence of impulses ``A_j delta(t - t_j)`` (``t_1 = 0``, ``sum A_j = 1``, all
``A_j > 0``); the shaped hub command is the chosen profile convolved with it,

    theta_s(t) = sum_j A_j theta(t - t_j),                                             (S1)

so a smooth profile stays smooth (each term is the profile, shifted and scaled; a quintic stays a
piecewise quintic with continuous theta, theta', theta'') and ends at the same angle, ``t_N``
later: ``t_N`` is the time penalty.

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

What the full model adds
------------------------
The simulator (:mod:`solver.simulation`) is not one linear mode: several modes, the cables' force
(one-sided, geometric), their pull along the link (the frequency depends on the tension during
the move), pretension (both cables taut at small amplitude, one slack at large: an
amplitude-dependent frequency), the rotating-frame term ``- rho v theta'^2``. :func:`compare`
runs the shaped and the unshaped move through it and measures the residual after each move ends;
:func:`sensitivity` sweeps the design-frequency error. In the linear single-mode limit (one mode,
no cables, no rotating-frame term) the ratio of the residual amplitudes is exactly (S2).

Residual measures (:func:`residual`)
-----------------------------------
After a move ends the hub is held: the residual is measured in a window of the same length after
each move's end. ``tip_amplitude_m`` is the envelope of the free tip vibration at the end of the
move, ``sum_i |Psi_i(L)| A_i`` with the modal amplitudes
``A_i = sqrt(q_i^2 + ((q_i' + zeta_i w_i q_i)/w_d,i)^2)`` (a damped mode ``A e^(-zeta w t)
cos(w_d t - phi)`` gives exactly ``A e^(-zeta w t)``; taken at the first output sample after the
end and carried back by ``e^(zeta_i w_i dt)``), the bound the tip deflection can reach; the peak
and rms of ``v(L, t)`` and of the tension changes ``T_i - T0`` over the window are measured from
the simulated time series.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache, reduce
from typing import Any

import numpy as np

from .frequencies import natural_frequencies
from .manoeuvre import HubMotion, Manoeuvre
from .parameters import ParameterError, Rig
from .simulation import DEFAULT_ZETA, ModalModel, SimulationResult, simulate
from .simulation.damping import zeta_array

__all__ = ["SHAPERS", "DEFAULT_EI_TOLERANCE", "MAX_SHAPER_MODES", "Shaper", "ShapedManoeuvre", "mode_shaper",
           "convolve", "design_shaper", "percentage_vibration", "residual", "compare", "Comparison",
           "sensitivity", "shortest_move", "DEFAULT_DELTAS"]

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


# ---------------------------------------------------------------------------------------- (S1)
@dataclass(frozen=True)
class ShapedManoeuvre:
    """The profile ``base`` convolved with ``shaper`` (S1): a manoeuvre the simulator accepts.

    It has the interface of :class:`solver.manoeuvre.Manoeuvre` (``start``, ``end``, ``moving``,
    ``theta``, ``rate``, ``acceleration_derivatives``, ``to_dict``) and ``breakpoints``, the times
    where one shifted copy starts or ends: the simulator's steps do not straddle them, so the
    forcing of each step is one polynomial (exactly integrated for the quintic)."""

    base: Manoeuvre
    shaper: Shaper
    _shifts: np.ndarray = field(init=False, repr=False, compare=False)
    _copies: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_shifts", np.asarray(self.shaper.times_s, float))
        object.__setattr__(self, "_copies", tuple(zip(self.shaper.amplitudes, self.shaper.times_s)))

    # the attributes the simulator reads
    @property
    def profile(self) -> str:
        return self.base.profile

    @property
    def angle(self) -> float:
        return self.base.angle

    @property
    def start_angle(self) -> float:
        return self.base.start_angle

    @property
    def start(self) -> float:
        return self.base.start

    @property
    def end(self) -> float:
        return self.base.end + (self.shaper.duration_s if self.base.moving else 0.0)

    @property
    def move_time(self) -> float:
        """Duration of the shaped motion [s]: the profile's plus the time penalty."""
        return self.end - self.start

    @property
    def moving(self) -> bool:
        return self.base.moving

    @property
    def breakpoints(self) -> tuple:
        if not self.base.moving:
            return ()
        b = np.concatenate([self.base.start + self._shifts, self.base.end + self._shifts])
        b = np.unique(b)
        return tuple(float(v) for v in b[np.concatenate([[True], np.diff(b) > 1e-9])])

    def __call__(self, t):
        t = np.asarray(t, float)
        A = self.shaper.amplitudes
        th = np.zeros_like(t) + self.base.start_angle
        dth = np.zeros_like(t)
        ddth = np.zeros_like(t)
        for a, tj in zip(A, self._shifts):
            x, v, acc = self.base(t - tj)
            th += a * (x - self.base.start_angle)
            dth += a * v
            ddth += a * acc
        return th, dth, ddth

    def theta(self, t):
        t = np.asarray(t, float)
        th = np.zeros_like(t) + self.base.start_angle
        for a, tj in zip(self.shaper.amplitudes, self._shifts):
            th += a * (self.base.theta(t - tj) - self.base.start_angle)
        return th

    def rate(self, t: float) -> float:
        """theta' at one time (a float): the sum over the copies moving at ``t`` (each is 0 at its ends)."""
        s, e = self.base.start, self.base.end
        rate = self.base.rate
        out = 0.0
        for a, tj in self._copies:
            u = t - tj
            if s < u < e:
                out += a * rate(u)
        return out

    def acceleration_derivatives(self, t: float):
        """theta'' and its 1st to 3rd derivatives at ``t``, right-hand values: a copy whose start is
        within 1e-9 s of ``t`` counts as started, one whose end is as ended (the simulator reaches a
        breakpoint up to rounding)."""
        s, e = self.base.start, self.base.end
        derivs = self.base.acceleration_derivatives
        d0 = d1 = d2 = d3 = 0.0
        for a, tj in self._copies:
            u = t - tj
            if u < s - 1e-9 or u >= e - 1e-9:
                continue
            c0, c1, c2, c3 = derivs(u if u > s else s)
            d0 += a * c0
            d1 += a * c1
            d2 += a * c2
            d3 += a * c3
        return d0, d1, d2, d3

    def to_dict(self) -> dict:
        return {**self.base.to_dict(), "shaper": self.shaper.to_dict()}


# ---------------------------------------------------------------------------------------- residual
def _modal_amplitudes(model: ModalModel, q, qd):
    """A_i = sqrt(q_i^2 + ((q_i' + zeta_i w_i q_i)/w_d,i)^2) of each row of q, qd."""
    w, z = model.omega, model.zeta
    wd = w * np.sqrt(1.0 - z * z)
    return np.sqrt(q * q + ((qd + z * w * q) / wd) ** 2)


def residual(res: SimulationResult, end: float, window: float) -> dict:
    """The residual vibration of a run after ``end`` (the move's end) over ``window`` seconds.

    ``tip_amplitude_m``: the free tip vibration's envelope at ``end`` (module docstring);
    ``tip_peak_m``, ``tip_rms_m``: of v(L, t) over [end, end + window]; ``tension_peak_N``,
    ``tension_rms_N``: of T_i - T0 over the window (both cables; zero without cables)."""
    t = res.time_s
    i0 = int(np.searchsorted(t, end - 1e-9))
    if i0 >= t.size:
        raise ParameterError("duration", f"the run ({t[-1]:g} s) ends before the move's end {end:g} s")
    sel = slice(i0, max(i0 + 1, int(np.searchsorted(t, end + window + 1e-9))))     # at least the first sample
    model = res.model
    dt = max(0.0, float(t[i0]) - end)
    amp = _modal_amplitudes(model, res.q[i0], res.qd[i0]) * np.exp(model.zeta * model.omega * dt)
    tip = res.tip_m[sel]
    T0 = res.rig.T0 if res.rig.cables else 0.0
    dT = np.concatenate([res.tension1_N[sel] - T0, res.tension2_N[sel] - T0]) if res.rig.cables else np.zeros(1)
    return {"end_s": float(end), "window_s": float(window),
            "tip_amplitude_m": float(np.abs(model.a) @ amp),
            "modal_amplitudes_m": (np.abs(model.a) * amp).tolist(),
            "tip_peak_m": float(np.max(np.abs(tip))) if tip.size else 0.0,
            "tip_rms_m": float(np.sqrt(np.mean(tip * tip))) if tip.size else 0.0,
            "tension_peak_N": float(np.max(np.abs(dT))),
            "tension_rms_N": float(np.sqrt(np.mean(dT * dT)))}


def _ratio(a: float, b: float):
    return None if b == 0.0 else a / b


@dataclass
class Comparison:
    """A shaped move and the unshaped one through the simulator, with their residuals."""

    shaper: Shaper
    manoeuvre: ShapedManoeuvre
    shaped: SimulationResult
    unshaped: SimulationResult
    residual_shaped: dict
    residual_unshaped: dict

    @property
    def ratios(self) -> dict:
        """shaped / unshaped of each residual measure (None where the unshaped one is 0)."""
        keys = ("tip_amplitude_m", "tip_peak_m", "tip_rms_m", "tension_peak_N", "tension_rms_N")
        return {k.rsplit("_", 1)[0]: _ratio(self.residual_shaped[k], self.residual_unshaped[k]) for k in keys}

    def to_dict(self) -> dict:
        """The JSON of the shaper and the residuals (``shaper``, ``time_penalty_s``, ``residual``)."""
        return {"shaper": self.shaper.to_dict(), "time_penalty_s": self.shaper.duration_s,
                "residual": {"shaped": self.residual_shaped, "unshaped": self.residual_unshaped,
                             "ratio": self.ratios}}


def _base_of(manoeuvre) -> Manoeuvre:
    return manoeuvre.base if isinstance(manoeuvre, ShapedManoeuvre) else (manoeuvre or Manoeuvre())


def check_fits(man: ShapedManoeuvre, duration: float) -> None:
    """A shaped move must end inside the simulated time: else a ParameterError naming ``duration``."""
    if not man.end < duration:
        raise ParameterError("duration", f"the shaped move ends at {man.end:.4g} s (the {man.shaper.kind} shaper adds "
                                         f"{man.shaper.duration_s:.4g} s), not inside the simulated {duration:g} s: "
                                         "give a longer duration")


def compare(rig: Rig, shaper: Shaper, *, manoeuvre: Manoeuvre | None = None, duration: float = 6.0,
            window: float | None = None, model: ModalModel | None = None, **sim) -> Comparison:
    """Simulate ``manoeuvre`` (default: the paper's) shaped by ``shaper`` and alone, on ``rig``.

    ``sim`` are :func:`solver.simulation.simulate`'s keywords (``modes``, ``zeta``,
    ``axial_softening``, ``fs``, ...). The residuals are measured over ``window`` seconds (default:
    from the shaped move's end to ``duration``) after each move's end, the same length for both.
    """
    base = _base_of(manoeuvre)
    man = ShapedManoeuvre(base, shaper)
    check_fits(man, duration)
    if model is None:
        model = ModalModel(rig, sim.pop("modes", 8), zeta=sim.pop("zeta", DEFAULT_ZETA),
                           axial_softening=sim.pop("axial_softening", True),
                           centrifugal=sim.pop("centrifugal", False), rotating_frame=sim.pop("rotating_frame", True),
                           foreshortening=sim.pop("foreshortening", False))
    else:
        for key in ("modes", "zeta", "axial_softening", "centrifugal", "rotating_frame", "foreshortening"):
            sim.pop(key, None)
    check_shaper_modes(shaper.modes, model.n)
    window = duration - man.end if window is None else float(window)
    shaped = simulate(rig, duration=duration, manoeuvre=man, model=model, **sim)
    unshaped = simulate(rig, duration=duration, manoeuvre=base, model=model, **sim)
    return Comparison(shaper=shaper, manoeuvre=man, shaped=shaped, unshaped=unshaped,
                      residual_shaped=residual(shaped, man.end, window),
                      residual_unshaped=residual(unshaped, base.end, window))


def sensitivity(rig: Rig, kind: str = "zvd", modes: int = 1, *, deltas=DEFAULT_DELTAS, zeta=DEFAULT_ZETA,
                tolerance: float | None = None, manoeuvre: Manoeuvre | None = None, sim_modes: int = 8,
                axial_softening: bool = True, rotating_frame: bool = True, window: float | None = None,
                fs: float = 200.0, max_step: float | None = None, model: ModalModel | None = None) -> dict:
    """Residual vibration against the design-frequency error, through the simulator (robustness).

    For each ``delta`` the shaper is designed from the rig's frequencies scaled by ``1 + delta``
    and the shaped move simulated on the rig itself; the residual (the tip envelope, and the
    peak of v(L) over ``window``, default one period of the first mode) is divided by the
    unshaped move's. Returns ``delta``, ``residual_pct`` (envelope), ``peak_pct`` and
    ``closed_form_pct``: (S2) of the first mode alone (the linear single-mode limit), for comparison.
    """
    deltas = np.asarray(deltas, float).ravel()
    if deltas.size == 0 or not np.all(np.isfinite(deltas)) or np.any(deltas <= -1):
        raise ParameterError("deltas", "must be finite numbers above -1")
    if model is None:
        model = ModalModel(rig, sim_modes, zeta=zeta, axial_softening=axial_softening, rotating_frame=rotating_frame)
    check_shaper_modes(modes, model.n)
    base = _base_of(manoeuvre)
    f = natural_frequencies(rig, modes)
    z = model.zeta
    w1 = float(model.omega[0])
    window = 2 * math.pi / w1 if window is None else float(window)

    def run_through(man: HubMotion) -> SimulationResult:
        """The run of ``man`` and the window after its end (no frames: only the records are read)."""
        return simulate(rig, duration=man.end + window + 1.0 / fs, manoeuvre=man, fs=fs, model=model,
                        max_step=max_step, frame_fps=1.0, frame_points=2)

    ref = run_through(base)
    r0 = residual(ref, base.end, window)
    if not (r0["tip_amplitude_m"] > 0 and r0["tip_peak_m"] > 0):     # the percentages below would be 0/0
        raise ParameterError("angle", "the unshaped move leaves no residual vibration to compare a shaped one with "
                                      f"(a rotation of {math.degrees(base.angle):g} degrees); give the move an angle")
    out_amp, out_peak, out_cf = [], [], []
    for d in deltas:
        sh = design_shaper(rig, kind, modes, zeta=z[:modes], tolerance=tolerance, frequencies_hz=f, design_scale=1 + d)
        man = ShapedManoeuvre(base, sh)
        r = residual(run_through(man), man.end, window)
        out_amp.append(100 * r["tip_amplitude_m"] / r0["tip_amplitude_m"])
        out_peak.append(100 * r["tip_peak_m"] / r0["tip_peak_m"])
        out_cf.append(100 * float(sh.vibration(w1 / (2 * math.pi), z[0])))
    return {"kind": kind, "modes": modes, "tolerance_pct": None if kind != "ei" else
            100 * (DEFAULT_EI_TOLERANCE if tolerance is None else tolerance),
            "delta": deltas.tolist(), "residual_pct": out_amp, "peak_pct": out_peak, "closed_form_pct": out_cf,
            "unshaped": r0, "window_s": window}


def shortest_move(rig: Rig, tolerance_m: float, *, shaper: Shaper | None = None, manoeuvre: Manoeuvre | None = None,
                  move_times=None, model: ModalModel | None = None, fs: float = 200.0, **sim) -> dict:
    """The shortest move of the profile that keeps the residual tip envelope at most ``tolerance_m``.

    The profile (``manoeuvre``'s, its angle) is run with move times ``move_times`` (default: 60
    values from 0.1 to 10 periods of the first mode), shaped by ``shaper`` if given (fixed: its
    penalty is added), through the simulator; the answer is the smallest move time from which on
    every longer one on the grid stays within the tolerance, refined by bisection against the next
    shorter one. A move the simulator cannot run (the cables' compression near buckling) counts
    as over the tolerance. Returns ``move_time_s`` (the profile's), ``total_time_s`` (with the
    shaper), ``residual_m`` there, and the scan (``move_times_s``, ``residual_m_scan``)."""
    tol = float(tolerance_m)
    if not (math.isfinite(tol) and tol > 0):
        raise ParameterError("residual_tolerance", f"must be > 0, got {tolerance_m!r}")
    if model is None:
        model = ModalModel(rig, sim.pop("modes", 8), zeta=sim.pop("zeta", DEFAULT_ZETA),
                           axial_softening=sim.pop("axial_softening", True))
    base = _base_of(manoeuvre)
    period = 2 * math.pi / float(model.omega[0])
    grid = np.geomspace(0.1 * period, 10 * period, 60) if move_times is None else np.sort(np.asarray(move_times, float))
    penalty = shaper.duration_s if shaper is not None else 0.0

    def resid(T):
        b = Manoeuvre(**{**base.to_dict(), "move_time": float(T)})
        man = ShapedManoeuvre(b, shaper) if shaper is not None else b
        try:
            run = simulate(rig, duration=man.end + 1.0 / fs, manoeuvre=man, model=model, fs=fs, frame_fps=1.0,
                           frame_points=2, **sim)
        except ParameterError:
            return math.inf
        return residual(run, man.end, 0.0)["tip_amplitude_m"]

    vals = [resid(T) for T in grid]
    ok = np.array([v <= tol for v in vals])
    if not ok[-1]:
        return {"move_time_s": None, "total_time_s": None, "residual_m": None, "tolerance_m": tol,
                "move_times_s": grid.tolist(), "residual_m_scan": vals,
                "note": f"no move up to {grid[-1]:.3g} s keeps the residual within the tolerance"}
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        T, r = float(grid[0]), vals[0]
    else:
        lo, hi = float(grid[bad[-1]]), float(grid[bad[-1] + 1])
        r = vals[bad[-1] + 1]
        for _ in range(30):                     # bisection on the last crossing, to 1e-4 of the move time
            mid = 0.5 * (lo + hi)
            rm = resid(mid)
            if rm <= tol:
                hi, r = mid, rm
            else:
                lo = mid
            if hi - lo < 1e-4 * hi:
                break
        T = hi
    return {"move_time_s": T, "total_time_s": T + penalty, "residual_m": r, "tolerance_m": tol,
            "move_times_s": grid.tolist(), "residual_m_scan": vals}


# ---------------------------------------------------------------------------------------- one study
#: the CSV of ``cablelink shape``: the design error, then per shaper its residual (envelope), peak and (S2)
def sensitivity_columns(kinds) -> list:
    return ["delta_pct"] + [f"{k}_{c}" for k in kinds for c in ("residual_pct", "peak_pct", "closed_form_pct")]


def study(rig: Rig, kinds=SHAPERS, modes: int = 1, *, tolerance: float | None = None,
          manoeuvre: Manoeuvre | None = None, zeta=DEFAULT_ZETA, sim_modes: int = 8, axial_softening: bool = True,
          duration: float = 6.0, fs: float = 200.0, deltas=DEFAULT_DELTAS, shortest_tolerance_m: float | None = None,
          max_step: float | None = None) -> dict:
    """The ``cablelink shape`` answer: each shaper's design, its shaped and the unshaped move through the
    simulator with their residuals, the robustness sweep, optionally the shortest moves; and the tip
    series of the runs (at ``fs``). JSON-ready (lists and floats)."""
    kinds = list(kinds)
    if not kinds:
        raise ParameterError("shaper", "give at least one shaper")
    for k in kinds:
        if k not in SHAPERS:
            raise ParameterError("shaper", f"unknown shaper {k!r} (known: {', '.join(SHAPERS)})")
    model = ModalModel(rig, sim_modes, zeta=zeta, axial_softening=axial_softening)
    modes = check_shaper_modes(modes, model.n)
    vtol = None if tolerance is None else check_tolerance(tolerance)
    base = _base_of(manoeuvre)
    z = model.zeta[:modes]
    designs = [design_shaper(rig, k, modes, zeta=z, tolerance=vtol) for k in kinds]
    for sh in designs:
        check_fits(ShapedManoeuvre(base, sh), duration)
    sim = dict(fs=fs, max_step=max_step, frame_fps=1.0, frame_points=2)
    entries = []
    series: dict[str, Any] = {}     # time_s: a list; per run: its theta_rad and tip_m lists
    for sh in designs:
        cmp = compare(rig, sh, manoeuvre=base, duration=duration, model=model, **sim)
        entry = cmp.to_dict()
        if shortest_tolerance_m is not None:
            entry["shortest_move"] = _brief(shortest_move(rig, shortest_tolerance_m, shaper=sh, manoeuvre=base,
                                                          model=model, max_step=max_step))
        entries.append(entry)
        series.setdefault("time_s", cmp.unshaped.time_s.tolist())
        series.setdefault("unshaped", {"theta_rad": cmp.unshaped.theta_rad.tolist(), "tip_m": cmp.unshaped.tip_m.tolist()})
        series[sh.kind] = {"theta_rad": cmp.shaped.theta_rad.tolist(), "tip_m": cmp.shaped.tip_m.tolist()}
    sens = {"delta_pct": (100 * np.asarray(deltas, float)).tolist(), "residual_pct": {}, "peak_pct": {},
            "closed_form_pct": {}}
    for k in kinds:
        s = sensitivity(rig, k, modes, deltas=deltas, zeta=z, tolerance=vtol, manoeuvre=base, model=model,
                        max_step=max_step)
        for key in ("residual_pct", "peak_pct", "closed_form_pct"):
            sens[key][k] = s[key]
        sens["window_s"] = s["window_s"]
    answer = {"params": rig.to_dict(),
              "options": {"modes": model.n, "zeta": model.zeta.tolist(), "axial_softening": model.axial_softening,
                          "manoeuvre": {**base.to_dict(), "end": base.end}, "duration": duration, "fs": fs,
                          "shaper_modes": modes, "max_step": max_step,
                          "shaper_tolerance_pct": 100 * (DEFAULT_EI_TOLERANCE if vtol is None else vtol)},
              "design_frequencies_hz": list(designs[0].frequencies_hz),
              "shapers": entries, "sensitivity": sens, "series": series}
    if shortest_tolerance_m is not None:
        answer["shortest_move_unshaped"] = _brief(shortest_move(rig, shortest_tolerance_m, manoeuvre=base, model=model,
                                                                max_step=max_step))
    return answer


def _brief(sm: dict) -> dict:
    """A shortest-move answer without its scan."""
    return {k: v for k, v in sm.items() if k not in ("move_times_s", "residual_m_scan")}


def sensitivity_rows(answer: dict):
    """Header and rows of the ``cablelink shape`` CSV from a :func:`study` answer."""
    sens = answer["sensitivity"]
    kinds = list(sens["residual_pct"])
    cols = [sens["delta_pct"]]
    for k in kinds:
        cols += [sens["residual_pct"][k], sens["peak_pct"][k], sens["closed_form_pct"][k]]
    return sensitivity_columns(kinds), np.column_stack(cols)
