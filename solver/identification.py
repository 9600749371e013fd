r"""Modal identification of a free-decay record: poles, then a least-squares fit.

1. **Poles** by the matrix pencil (ESPRIT, least squares) on a Hankel matrix
   of the mean-removed record: the model order is the number of singular
   values above the noise floor (the median of the lower half, times
   :data:`ORDER_FACTOR`), and a pole is kept only if it is *stable*: found
   again, within 0.5 % in frequency, at the orders ``M + 2`` and ``M + 4``.
2. **Refinement** by nonlinear least squares (Levenberg-Marquardt, analytic
   Jacobian) of ``y(t) = c + sum_k exp(-s_k t) (a_k cos w_k t + b_k sin w_k t)``
   with the constant ``c`` (a laser's offset) as a free parameter. Standard
   errors come from ``sigma^2 (J^T J)^-1``, ``sigma^2 = RSS/(N - P)``: with
   white noise this is the Cramer-Rao bound at the estimate.
3. **Significance**: a component whose amplitude is below
   :data:`MIN_AMPLITUDE_SNR` of its standard error is dropped and the fit redone.
4. **Harmonics**: a component at ``n f_i`` (n = 2, 3, 4) within four combined
   standard errors (plus 0.05 %) of a stronger mode ``i`` is flagged
   ``harmonic_of = i``: a slack cable's bilinear spring makes those, and they
   are not structural modes (:attr:`Identification.structural`).

Frequencies are natural (undamped) ones, ``f = |s|/2 pi``, and the damping
ratio is ``zeta = -Re(s)/|s|``, so they compare with a model's eigenvalues.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .parameters import ParameterError

__all__ = ["Mode", "Identification", "identify", "matrix_pencil", "fit_damped_sinusoids", "crb_damped_sinusoids",
           "fft_peak", "damped_sinusoids"]

ORDER_FACTOR = 3.0
MIN_AMPLITUDE_SNR = 4.5
MAX_ZETA = 0.3
HANKEL_COLUMNS = 400
#: longer records are decimated (zero-phase FIR) to at most this many samples before identification
MAX_IDENT_SAMPLES = 20000


@dataclass(frozen=True)
class Mode:
    frequency_hz: float
    frequency_se_hz: float
    damping_ratio: float
    damping_se: float
    amplitude: float
    amplitude_se: float
    harmonic_of: int | None = None     # index (in ``modes``) of the mode it is a harmonic of
    harmonic_order: int | None = None

    def to_json(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "frequency_se_hz": self.frequency_se_hz,
                "damping_ratio": self.damping_ratio, "damping_se": self.damping_se,
                "amplitude": self.amplitude, "amplitude_se": self.amplitude_se,
                "harmonic_of": self.harmonic_of, "harmonic_order": self.harmonic_order}


@dataclass(frozen=True)
class Identification:
    modes: tuple                     # every significant component, ascending frequency
    offset: float
    offset_se: float
    noise_rms: float
    fs: float
    n_samples: int
    order: int
    spectrum_hz: np.ndarray = field(repr=False, default=None)
    spectrum: np.ndarray = field(repr=False, default=None)

    @property
    def structural(self) -> tuple:
        return tuple(m for m in self.modes if m.harmonic_of is None)

    @property
    def harmonics(self) -> tuple:
        return tuple(m for m in self.modes if m.harmonic_of is not None)

    def to_json(self) -> dict:
        return {"modes": [m.to_json() for m in self.modes], "offset": self.offset, "offset_se": self.offset_se,
                "noise_rms": self.noise_rms, "fs": self.fs, "n_samples": self.n_samples, "order": self.order}


# --------------------------------------------------------------------------
# model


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


def _hankel_svd(y, cols):
    N = y.size
    Lp = int(min(max(cols, 4), max(N // 5, 4)))
    rows = N - Lp
    idx = np.arange(rows)[:, None] + np.arange(Lp + 1)[None, :]
    H = y[idx]
    # right singular vectors from the Gram matrix: far cheaper than the SVD of H
    w, V = np.linalg.eigh(H.T @ H)
    order = np.argsort(w)[::-1]
    s = np.sqrt(np.maximum(w[order], 0.0))
    return s, V[:, order].T


def _poles_of(Vh, order):
    V = Vh[:order].conj().T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    return z


def matrix_pencil(y, fs, *, order: int | None = None, cols: int = HANKEL_COLUMNS, max_order: int = 40,
                  stabilise: bool = True):
    """Continuous poles ``s`` (Im > 0, decaying) of ``y`` and the model order used.

    With ``order=None`` the order is chosen from the singular values (noise
    floor) and only poles stable across ``order, order + 2, order + 4`` are kept.
    """
    y = np.asarray(y, float)
    y = y - y.mean()
    s, Vh = _hankel_svd(y, cols)
    if order is None:
        floor = float(np.median(s[len(s) // 2:]))
        order = int(np.count_nonzero(s > ORDER_FACTOR * floor))
        order = max(2, min(order, max_order))
    order = min(order, Vh.shape[0] - 1)

    def continuous(M):
        z = _poles_of(Vh, min(M, Vh.shape[0] - 1))
        z = z[np.abs(z) > 1e-12]
        sp = np.log(z.astype(complex)) * fs
        keep = (sp.imag > 2 * math.pi * fs / max(y.size, 1) * 0.5) & (sp.imag < 0.95 * math.pi * fs)
        sp = sp[keep]
        wn = np.abs(sp)
        zeta = -sp.real / wn
        return sp[(zeta > -0.01) & (zeta < MAX_ZETA)]

    base = continuous(order)
    if not stabilise:
        return base, order
    others = [continuous(order + 2), continuous(order + 4)]
    stable = []
    for p in base:
        f = abs(p.imag)
        ok = all(o.size and np.min(np.abs(o.imag - p.imag)) < 0.005 * f for o in others)
        if ok:
            stable.append(p)
    return np.array(stable, dtype=complex), order


# --------------------------------------------------------------------------
# nonlinear least squares


def fit_damped_sinusoids(t, y, sig0, om0):
    """Least-squares refinement from initial poles; ``(params, cov, rss)``."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    sig0 = np.maximum(np.asarray(sig0, float), 0.0)
    om0 = np.asarray(om0, float)
    n = sig0.size
    c, a, b = _linear_amplitudes(t, y, sig0, om0)
    p0 = np.concatenate([[c], sig0, om0, a, b])
    res = least_squares(lambda p: damped_sinusoids(t, *_unpack(p, n)) - y, p0,
                        jac=lambda p: _jacobian(t, p, n), method="lm", x_scale="jac", xtol=1e-12, ftol=1e-12,
                        max_nfev=200 * (1 + 4 * n))
    p = res.x
    r = res.fun
    dof = max(t.size - p.size, 1)
    s2 = float(r @ r) / dof
    J = _jacobian(t, p, n)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = s2 * np.linalg.pinv(J.T @ J)
    return p, cov, float(r @ r)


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


def _flag_harmonics(modes):
    modes = sorted(modes, key=lambda m: m.frequency_hz)
    flagged = list(modes)
    for j, mj in enumerate(modes):
        for i, mi in enumerate(modes[:j]):
            if flagged[i].harmonic_of is not None or mi.amplitude <= mj.amplitude:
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


def identify(t, y, *, max_modes: int = 12, fmin: float = 0.0, fmax: float | None = None,
             order: int | None = None, label: str = "record") -> Identification:
    """Modes of a free-decay record ``y(t)`` (uniform ``t``): frequency, damping, standard errors."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 16:
        raise ParameterError(label, "needs matching time and signal arrays of at least 16 samples")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise ParameterError(label, "has NaN or infinite samples")
    dt = float(np.median(np.diff(t)))
    if y.size > MAX_IDENT_SAMPLES:
        from scipy.signal import decimate

        q = int(math.ceil(y.size / MAX_IDENT_SAMPLES))
        offset0 = float(np.mean(y))
        y = decimate(y - offset0, q, ftype="fir", zero_phase=True) + offset0
        t = t[0] + dt * q * np.arange(y.size)
        dt *= q
    fs = 1.0 / dt
    tt = t - t[0]
    fmax = 0.45 * fs if fmax is None else fmax
    poles, used = matrix_pencil(y, fs, order=order)
    if poles.size == 0:
        poles, used = matrix_pencil(y, fs, order=order, stabilise=False)
    f = np.abs(poles) / (2 * math.pi)
    poles = poles[(f >= fmin) & (f <= fmax)]
    # merge near-duplicates, strongest first below
    poles = poles[np.argsort(np.abs(poles.imag))]
    merged = []
    for p in poles:
        if merged and abs(p.imag - merged[-1].imag) < 1e-3 * abs(p.imag):
            continue
        merged.append(p)
    poles = np.array(merged, dtype=complex)
    modes, p, cov, rss = [], None, None, float(np.sum((y - y.mean()) ** 2))
    offset, offset_se = float(y.mean()), float(np.std(y) / math.sqrt(y.size))
    for _ in range(8):
        if poles.size == 0:
            modes = []
            break
        sig, om = -poles.real, poles.imag
        p, cov, rss = fit_damped_sinusoids(tt, y, sig, om)
        n = sig.size
        ms = _modes_from(p, cov, n)
        snr = np.array([m.amplitude / max(m.amplitude_se, 1e-300) for m in ms])
        zeta = np.array([m.damping_ratio for m in ms])
        fr = np.array([m.frequency_hz for m in ms])
        bad = (snr < MIN_AMPLITUDE_SNR) | (zeta < 0) | (zeta > MAX_ZETA) | (fr > fmax) | (fr < fmin)
        _, s_, w_, _, _ = _unpack(p, n)
        new_poles = -s_ + 1j * w_
        if bad.any():
            # drop the least significant bad component and refit
            worst = np.flatnonzero(bad)[np.argmin(snr[bad])]
            poles = np.delete(new_poles, worst)
            continue
        modes = ms
        offset, offset_se = float(p[0]), float(math.sqrt(cov[0, 0]))
        break
    if len(modes) > max_modes:
        modes = sorted(modes, key=lambda m: -m.amplitude / max(m.amplitude_se, 1e-300))[:max_modes]
    modes = _flag_harmonics(modes)
    dof = max(y.size - (1 + 4 * len(modes)), 1)
    freqs, spec = _spectrum(y, fs)
    return Identification(modes=modes, offset=offset, offset_se=offset_se, noise_rms=math.sqrt(rss / dof), fs=fs,
                          n_samples=int(y.size), order=int(used), spectrum_hz=freqs, spectrum=spec)


def _spectrum(y, fs):
    y = np.asarray(y, float) - np.mean(y)
    n = 1 << int(math.ceil(math.log2(max(4 * y.size, 16))))
    w = np.hanning(y.size)
    Y = np.abs(np.fft.rfft(y * w, n)) * 2.0 / w.sum()
    return np.fft.rfftfreq(n, 1.0 / fs), Y


# --------------------------------------------------------------------------
# references: plain FFT peak, Cramer-Rao bound


def fft_peak(t, y, n_peaks: int, *, near=None, min_separation_hz: float = 0.3, window: float = 0.15):
    """The paper's method: peaks of the plain FFT magnitude, half-power damping.

    With ``near`` (approximate frequencies, as an operator reading the plot
    knows them) the highest bin within ``+-window`` of each is taken;
    otherwise the ``n_peaks`` largest local maxima. Returns ``(freqs, zetas)``.
    """
    y = np.asarray(y, float) - np.mean(y)
    fs = 1.0 / float(np.median(np.diff(t)))
    Y = np.abs(np.fft.rfft(y))
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    if near is not None:
        chosen = []
        for f0 in near:
            idx = np.flatnonzero((f > f0 * (1 - window)) & (f < f0 * (1 + window)))
            chosen.append(int(idx[np.argmax(Y[idx])]) if idx.size else int(np.argmin(np.abs(f - f0))))
    else:
        loc = np.flatnonzero((Y[1:-1] > Y[:-2]) & (Y[1:-1] >= Y[2:])) + 1
        loc = loc[np.argsort(-Y[loc])]
        chosen = []
        for i in loc:
            if all(abs(f[i] - f[j]) > min_separation_hz for j in chosen):
                chosen.append(i)
            if len(chosen) == n_peaks:
                break
        chosen = sorted(chosen)
    freqs, zetas = [], []
    for i in chosen:
        half = Y[i] / math.sqrt(2)
        lo = i
        while lo > 0 and Y[lo] > half:
            lo -= 1
        hi = i
        while hi < Y.size - 1 and Y[hi] > half:
            hi += 1

        def cross(a, b):
            if Y[a] == Y[b]:
                return f[a]
            return f[a] + (half - Y[a]) * (f[b] - f[a]) / (Y[b] - Y[a])
        f_lo, f_hi = cross(lo, lo + 1), cross(hi - 1, hi)
        freqs.append(f[i])
        zetas.append((f_hi - f_lo) / (2 * f[i]))
    return np.array(freqs), np.array(zetas)


def crb_damped_sinusoids(t, c, freqs_hz, zetas, amps, phases, noise_sigma):
    """Cramer-Rao bound (one standard deviation) of each natural frequency and damping ratio.

    For white Gaussian noise of standard deviation ``noise_sigma`` on the model
    of :func:`damped_sinusoids` (offset included as a nuisance parameter).
    """
    t = np.asarray(t, float) - float(np.asarray(t)[0])
    fr, z = np.asarray(freqs_hz, float), np.asarray(zetas, float)
    wn = 2 * math.pi * fr
    sig = z * wn
    om = wn * np.sqrt(1 - z**2)
    A, ph = np.asarray(amps, float), np.asarray(phases, float)
    a, b = A * np.cos(ph), -A * np.sin(ph)
    n = fr.size
    p = np.concatenate([[c], sig, om, a, b])
    J = _jacobian(t, p, n)
    cov = noise_sigma**2 * np.linalg.inv(J.T @ J)
    ms = _modes_from(p, cov, n)
    return np.array([m.frequency_se_hz for m in ms]), np.array([m.damping_se for m in ms])
