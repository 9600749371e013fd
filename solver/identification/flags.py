"""Flags on the components: harmonics, interference (undamped lines, mains), close pairs."""
from __future__ import annotations

import math


from .constants import CLOSE_BANDWIDTHS, MAINS_TOL_HZ, MAINS_ZETA, UNDAMPED_ZETA
from .results import Mode


def _flag_harmonics(modes):
    modes = sorted(modes, key=lambda m: m.frequency_hz)
    flagged = list(modes)
    for j, mj in enumerate(modes):
        if mj.interference is not None:
            continue
        for i, mi in enumerate(modes[:j]):
            if flagged[i].harmonic_of is not None or mi.interference is not None or mi.amplitude <= mj.amplitude:
                continue
            si = mi.damping_ratio * mi.frequency_hz
            sj = mj.damping_ratio * mj.frequency_hz
            se_si = math.hypot(mi.damping_se * mi.frequency_hz, mi.damping_ratio * mi.frequency_se_hz)
            se_sj = math.hypot(mj.damping_se * mj.frequency_hz, mj.damping_ratio * mj.frequency_se_hz)
            for n in (2, 3, 4):
                tol = 4.0 * math.hypot(mj.frequency_se_hz, n * mi.frequency_se_hz) + 2e-4 * mj.frequency_hz
                # a harmonic of a piecewise-linear (slack cable) spring decays with its mode (sigma_j = sigma_i);
                # one of a smooth nonlinearity about n times faster
                decay_ok = any(abs(sj - q * si) < 4.0 * math.hypot(se_sj, q * se_si) + 0.15 * q * si for q in (1, n))
                # the harmonic locks to n times the *damped* frequency
                fdi = mi.frequency_hz * math.sqrt(max(1 - mi.damping_ratio**2, 0.0))
                fdj = mj.frequency_hz * math.sqrt(max(1 - mj.damping_ratio**2, 0.0))
                if abs(fdj - n * fdi) < tol and decay_ok:
                    flagged[j] = Mode(**{**mj.__dict__, "harmonic_of": i, "harmonic_order": n})
                    break
            if flagged[j].harmonic_of is not None:
                break
    return tuple(flagged)


def _mains(f):
    """``"n x 50 Hz"`` when ``f`` is within :data:`MAINS_TOL_HZ` of a mains harmonic (n x 50 or n x 60 Hz)."""
    for base in (50.0, 60.0):
        n = int(round(f / base))
        if 1 <= n <= 40 and abs(f - n * base) <= MAINS_TOL_HZ * max(1, n / 4):
            return f"{n} x {base:g} Hz"
    return None


def _flag_interference(modes):
    """Undamped lines are interference, not modes (a structure always dissipates).

    Flagged: a line whose damping ratio is shown to be below
    :data:`UNDAMPED_ZETA` (``zeta + 3 se`` under it: a poorly determined
    damping ratio is no evidence of an undamped line), anywhere; and at a
    mains harmonic (n x 50 or n x 60 Hz), a damping ratio below
    :data:`MAINS_ZETA` (a hum's amplitude wanders a little) or zero within
    three standard errors.
    """
    out = []
    for m in modes:
        why = None
        mains = _mains(m.frequency_hz)
        if m.damping_ratio + 3.0 * m.damping_se < UNDAMPED_ZETA:
            why = f"undamped line at mains {mains}" if mains else "undamped line"
        elif mains and (m.damping_ratio < MAINS_ZETA or abs(m.damping_ratio) < 3.0 * m.damping_se):
            why = f"mains {mains}"
        out.append(Mode(**{**m.__dict__, "interference": why}) if why else m)
    return out


def _flag_close_pairs(modes, resolution_hz):
    """``close_to_hz`` for components closer than :data:`CLOSE_BANDWIDTHS` half-power bandwidths or the resolution.

    Two modes are *close* when their separation is below the larger of
    ``CLOSE_BANDWIDTHS x 2 zeta f`` of the narrower one (their half-power
    bands overlap: the spectrum shows one peak or a saddle, and each one's
    estimate leans on the other's model) and ``resolution_hz``, the record's (or segment's) Fourier
    resolution ``1/T``. Interference lines are left out.
    """
    out = list(modes)
    for i, mi in enumerate(modes):
        for j, mj in enumerate(modes):
            if i == j or mi.interference is not None or mj.interference is not None:
                continue
            # the narrower one's bandwidth: a broad component (leakage, a wandering fit) is not everyone's pair
            bw = min(2.0 * abs(mi.damping_ratio) * mi.frequency_hz, 2.0 * abs(mj.damping_ratio) * mj.frequency_hz)
            if abs(mi.frequency_hz - mj.frequency_hz) < max(CLOSE_BANDWIDTHS * bw, resolution_hz):
                near = tuple(out[i].close_to_hz)
                if not any(abs(x - mj.frequency_hz) < 1e-9 * mj.frequency_hz for x in near):
                    out[i] = Mode(**{**out[i].__dict__, "close_to_hz": near + (mj.frequency_hz,)})
    return out
