"""A class's measurement, made by the tests: a 20 g phone taped to the tip of a ruler clamped to a table.

The truth is the classical clamped-free beam with a tip mass M (no rotary inertia), whose
frequency equation is (Laura et al. 1974; Blevins, "Formulas for natural frequency", table 8-1)

    1 + cos(bL) cosh(bL) + (M/(rho L)) bL (cos(bL) sinh(bL) - sin(bL) cosh(bL)) = 0,
    f_n = (b_n L)^2 / (2 pi L^2) sqrt(EI/rho),

solved here by bracketing on a grid and Brent's method: nothing of the project's solver. The phone
records the tip's acceleration (damped sines, :func:`cablelink.solver.synthetic.tip_response`'s
derivatives written out) as the phone app phyphox exports it ("Acceleration y" across the ruler,
gravity on z), or an Arduino prints it over serial (``millis()`` and an ADC count).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from cablelink.solver.synthetic import tip_response

#: the ruler: the paper's steel strip (scenario tang2021-steel: EI 0.1775 N m^2, rho 0.164 kg/m) cut to 0.3 m
SCENARIO = "tang2021-steel"
EI, RHO, L = 0.1775, 0.164, 0.3
#: the phone on its tip [kg] (a point mass: its rotary inertia Jp = 0 in the truth and in the form)
PHONE_KG = 0.020
#: the phone app's export header (phyphox, "Acceleration without g" off: gravity on z)
PHYPHOX_HEADER = ('"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)",'
                  '"Absolute acceleration (m/s^2)"')
#: the rig's overrides as the calibration page's form gives them
FORM_PARAMS = {"L": L, "mp": PHONE_KG, "Jp": 0.0, "cables": False}


def tip_mass_frequencies(EI: float, rho: float, L: float, M: float, modes: int = 3) -> list[float]:
    """The first ``modes`` natural frequencies [Hz] of a clamped-free beam with a tip point mass M [kg]."""
    ratio = M / (rho * L)

    def equation(b):
        return 1 + math.cos(b) * math.cosh(b) + ratio * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))

    grid = np.linspace(0.3, 4.0 * modes + 4.0, 4000)
    values = [equation(b) for b in grid]
    roots = [brentq(equation, grid[i], grid[i + 1], xtol=1e-14) for i in range(grid.size - 1)
             if values[i] * values[i + 1] < 0][:modes]
    return [b**2 / (2 * math.pi * L**2) * math.sqrt(EI / rho) for b in roots]


def tap_acceleration(freqs_hz, *, fs: float = 200.0, duration: float = 20.0, seed: int = 7,
                     snr_db: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """``(t [s], a [m/s^2])`` of a tap: the first two modes (tip amplitudes 2 mm and 0.05 mm, 1 % damping),
    white noise ``snr_db`` below the signal, sampled at ``fs`` with a phone's jitter (2 % of a step)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * fs)) / fs + rng.normal(0.0, 0.02 / fs, int(duration * fs))
    t[0] = 0.0
    a = tip_response(t, freqs_hz[:2], [0.01, 0.01], [2e-3, 5e-5], "acceleration")
    sigma = math.sqrt(float(np.mean(a**2)) / 10 ** (snr_db / 10))
    return t, a + rng.normal(0.0, sigma, t.size)


def phyphox_csv(t, a, seed: int = 8) -> str:
    """phyphox's CSV export: the quoted header, numbers as ``1.234567890E-2``, the tap across the ruler on y."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 0.02, t.size)
    z = 9.81 + rng.normal(0.0, 0.02, t.size)
    lines = [PHYPHOX_HEADER]
    for row in zip(t, x, a, z, np.sqrt(x**2 + a**2 + z**2)):
        lines.append(",".join(f"{v:.9E}" for v in row))
    return "\n".join(lines) + "\n"


#: an ADXL345's step at +-16 g, full resolution: 3.9 mg per count [m/s^2]
ADXL345_SCALE = 3.9e-3 * 9.80665


def arduino_log(freqs_hz, *, fs: float = 100.0, duration: float = 20.0, seed: int = 9) -> str:
    """An Arduino's serial log as the Serial Monitor saves it: a banner line, then ``millis()`` and the
    accelerometer's count across the ruler, tab-separated, no header (the count rounded, gravity not on this axis)."""
    rng = np.random.default_rng(seed)
    ms = np.arange(int(duration * fs)) * round(1000 / fs) + 51234          # the board has been on for 51 s
    t = (ms - ms[0]) / 1000.0
    a = tip_response(t, freqs_hz[:2], [0.01, 0.01], [2e-3, 5e-5], "acceleration")
    counts = np.round((a + rng.normal(0.0, 0.02, t.size)) / ADXL345_SCALE).astype(int)
    return "ADXL345 ready, logging\n" + "".join(f"{m}\t{c}\n" for m, c in zip(ms, counts))
