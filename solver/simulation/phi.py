"""The phi functions of exponential integrators.

``phi_0(x) = exp(x)``, ``phi_(k+1)(x) = (phi_k(x) - 1/k!)/x``, equivalently
``phi_k(x) = int_0^1 exp((1 - s) x) s^(k-1)/(k-1)! ds`` (k >= 1). The exact solution of
``eta' = lam eta + sum_j c_j t^j/j!`` over a step tau is
``eta(tau) = phi_0(tau lam) eta + sum_j c_j tau^(j+1) phi_(j+1)(tau lam)``: the propagator of every
step and of the dense output (ETD2RK, Cox and Matthews 2002).
"""
from __future__ import annotations

import math

import numpy as np

#: 1/j!, j = 0..23 (the Taylor coefficients of exp)
SERIES = [1.0 / math.factorial(j) for j in range(24)]


def phis(x):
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
            p = (p - SERIES[k - 1]) / xs
            out[k] = p
    if any_small:
        p = np.full(x.shape, SERIES[16], dtype=complex)
        for j in range(15, 3, -1):
            p = SERIES[j] + x * p
        ser = np.empty_like(out)
        ser[4] = p
        for k in range(3, -1, -1):
            ser[k] = SERIES[k] + x * ser[k + 1]
        if all_small:
            return ser
        out = np.where(small[None], ser, out)
    return out
