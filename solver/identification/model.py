"""The record's model, ``c + sum_k exp(-s_k t) (a_k cos w_k t + b_k sin w_k t)``: values, Jacobian, modes from parameters."""
from __future__ import annotations

import math

import numpy as np

from .constants import QUANTITIES
from .results import Mode


def damped_sinusoids(t, c, sig, om, a, b):
    """``c + sum exp(-sig t) (a cos om t + b sin om t)`` (arrays over components)."""
    t = np.asarray(t)[:, None]
    e = np.exp(-t * sig)
    return c + (e * (a * np.cos(om * t) + b * np.sin(om * t))).sum(axis=1)


def _unpack(p, n):
    return p[0], p[1:1 + n], p[1 + n:1 + 2 * n], p[1 + 2 * n:1 + 3 * n], p[1 + 3 * n:1 + 4 * n]


def _jacobian(t, p, n):
    c, sig, om, a, b = _unpack(p, n)
    tt = t[:, None]
    e = np.exp(-tt * sig)
    co, si = np.cos(om * tt), np.sin(om * tt)
    g = e * (a * co + b * si)
    J = np.empty((t.size, 1 + 4 * n))
    J[:, 0] = 1.0
    J[:, 1:1 + n] = -tt * g
    J[:, 1 + n:1 + 2 * n] = tt * e * (-a * si + b * co)
    J[:, 1 + 2 * n:1 + 3 * n] = e * co
    J[:, 1 + 3 * n:] = e * si
    return J


def _linear_amplitudes(t, y, sig, om):
    n = sig.size
    tt = t[:, None]
    e = np.exp(-tt * sig)
    A = np.hstack([np.ones((t.size, 1)), e * np.cos(om * tt), e * np.sin(om * tt)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return coef[0], coef[1:1 + n], coef[1 + n:]


# --------------------------------------------------------------------------
# matrix pencil


def _modes_from(p, cov, n):
    c, sig, om, a, b = _unpack(p, n)
    out = []
    for k in range(n):
        i_s, i_w, i_a, i_b = 1 + k, 1 + n + k, 1 + 2 * n + k, 1 + 3 * n + k
        wn = math.hypot(sig[k], om[k])
        f = wn / (2 * math.pi)
        z = sig[k] / wn
        C = cov[np.ix_([i_s, i_w], [i_s, i_w])]
        gf = np.array([sig[k], om[k]]) / wn / (2 * math.pi)
        gz = np.array([om[k] ** 2, -sig[k] * om[k]]) / wn**3
        A = math.hypot(a[k], b[k])
        Ca = cov[np.ix_([i_a, i_b], [i_a, i_b])]
        ga = np.array([a[k], b[k]]) / max(A, 1e-300)
        out.append(Mode(frequency_hz=f, frequency_se_hz=float(math.sqrt(max(gf @ C @ gf, 0.0))),
                        damping_ratio=z, damping_se=float(math.sqrt(max(gz @ C @ gz, 0.0))),
                        amplitude=A, amplitude_se=float(math.sqrt(max(ga @ Ca @ ga, 0.0)))))
    return out


def _to_displacement(modes, quantity):
    """Amplitudes of a velocity or acceleration record as tip displacement [m].

    A component ``A e^{s t}`` of the displacement is ``s A e^{s t}`` in velocity
    and ``s^2 A e^{s t}`` in acceleration, with ``|s| = omega_n``: the poles
    are the same, the amplitude is divided by ``omega_n`` or ``omega_n^2``.
    """
    power = QUANTITIES.index(quantity)
    if power == 0:
        return list(modes)
    out = []
    for m in modes:
        g = (2 * math.pi * m.frequency_hz) ** power
        out.append(Mode(**{**m.__dict__, "amplitude": m.amplitude / g, "amplitude_se": m.amplitude_se / g}))
    return out
