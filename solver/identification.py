r"""Modal identification of a free-decay record: poles, then a least-squares fit.

0. **The record as written** (:func:`identify`): the time stamps' uniform
   grid is fitted by least squares (:mod:`solver.timebase`; jittered stamps
   are read at the grid by a cubic spline); the window ``t_start``/``t_end``
   is cut, or a quiet stretch before the tap skipped (:func:`find_tap`); the
   band is ``[fmin, fmax]`` (``fmax`` found in the spectrum when not given,
   :func:`band_of_interest`), and a record over :data:`MAX_IDENT_SAMPLES` is
   decimated to about :data:`DECIMATE_FS_OVER_FMAX` x fmax by a zero-phase FIR
   (a filter multiplies each ``e^{st}`` by ``H(s)``: the poles are kept). The
   whole-record fit uses the first :data:`MAX_FIT_SAMPLES`, so the cost is
   about linear in the record's length.
1. **Poles** by the matrix pencil (ESPRIT, least squares) on a Hankel matrix
   of the mean-removed record (its Gram matrix by FFT correlation): the model
   order is the number of singular values above the noise floor (the median of
   the lower half, times :data:`ORDER_FACTOR`), and a pole is kept only if it
   is *stable*: found again, within 0.5 % in frequency, at the orders
   ``M + 2`` and ``M + 4``. The stabilisation diagram of orders 2 to
   ``max(M + 8, 24)`` is returned.
2. **Refinement** by nonlinear least squares (Levenberg-Marquardt on the
   poles only, the amplitudes eliminated by variable projection, Kaufman's
   Jacobian, at most :data:`MAX_NFEV` evaluations) of
   ``y(t) = c + sum_k exp(-s_k t) (a_k cos w_k t + b_k sin w_k t)``
   with the constant ``c`` (a laser's offset) as a free parameter. Standard
   errors come from ``sigma^2 (J^T J)^-1``, ``sigma^2 = RSS/(N - P)``: with
   white noise this is the Cramer-Rao bound at the estimate.
3. **Significance**: a component whose amplitude is below
   :data:`MIN_AMPLITUDE_SNR` of its standard error, clearly negatively damped,
   above :data:`MAX_ZETA` or outside the band is dropped and the fit redone
   (at most once per component; never empty when the first fit had good
   components); then components within :data:`EDGE_FRACTION` of the band's
   edge with a damping ratio above :data:`EDGE_MAX_ZETA` are rejected. Every
   drop is listed in ``rejected``.
4. **Quantity**: a velocity or acceleration record has the same poles; its
   amplitudes are divided by ``omega_n`` or ``omega_n^2`` (displacement [m]).
5. **Segments** (records of at least 3 x :data:`SEGMENT_CYCLES` periods of the
   lowest mode): successive segments are fitted from the global poles, close
   components merged. Per mode, frequency against amplitude (``backbone``,
   with the Duffing fit ``f0 + c A^2``); when the segments disagree with one
   frequency (chi^2 above its 99 % quantile) the excess scatter is added to the
   frequency's standard error; a close pair of the global fit whose segments
   show one frequency moving with amplitude is merged into one mode
   (``amplitude_dependent``; frequency the segments' mean, standard error
   their spread), otherwise it is kept and flagged ``close_to_hz``.
6. **Interference**: undamped lines (``zeta + 3 se`` below
   :data:`UNDAMPED_ZETA`, anywhere; at n x 50 or n x 60 Hz ``zeta`` below
   :data:`MAINS_ZETA` or zero within 3 se) are flagged, not modes.
7. **Harmonics**: a component at ``n f_i`` (n = 2, 3, 4) within four combined
   standard errors (plus 0.05 %) of a stronger mode ``i`` is flagged
   ``harmonic_of = i``: a slack cable's bilinear spring makes those, and they
   are not structural modes (:attr:`Identification.structural`).

Frequencies are natural (undamped) ones, ``f = |s|/2 pi``, and the damping
ratio is ``zeta = -Re(s)/|s|``, so they compare with a model's eigenvalues.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .parameters import ParameterError
from .timebase import TimeBase, check_time_base, uniform_samples

__all__ = ["Mode", "Identification", "identify", "matrix_pencil", "fit_damped_sinusoids", "crb_damped_sinusoids",
           "fft_peak", "damped_sinusoids", "find_tap", "band_of_interest", "QUANTITIES", "find_taps",
           "find_clipping"]

#: what a record measures at the tip; the exponent of omega_n between it and the displacement is its index
QUANTITIES = ("displacement", "velocity", "acceleration")
ORDER_FACTOR = 3.0
MIN_AMPLITUDE_SNR = 4.5
MAX_ZETA = 0.3
HANKEL_COLUMNS = 400
#: records longer than this are decimated (zero-phase FIR) to about DECIMATE_FS_OVER_FMAX x fmax
MAX_IDENT_SAMPLES = 20000
DECIMATE_FS_OVER_FMAX = 4.0
#: the whole-record fit (poles and least squares) uses at most this many samples from the start
MAX_FIT_SAMPLES = 32768
#: Levenberg-Marquardt evaluations per fit: a bounded cost (a well-started fit converges in 5-20)
MAX_NFEV = 150
#: segments: at most this many, each at least SEGMENT_CYCLES periods of the lowest mode, at most SEGMENT_SAMPLES
MAX_SEGMENTS = 8
SEGMENT_CYCLES = 20.0
SEGMENT_SAMPLES = 8192
#: a frequency-against-amplitude slope is real at this many standard errors
BACKBONE_T = 4.0
#: interference: zeta + 3 se below this anywhere, or zeta below MAINS_ZETA (or zero within 3 se) within
#: MAINS_TOL_HZ (x n/4 for high n) of n x 50/60 Hz (structures: zeta of 5e-4 and up; the issue's hum: 6e-5)
UNDAMPED_ZETA = 3e-4
MAINS_ZETA = 5e-4
MAINS_TOL_HZ = 0.3
#: band edge: within this fraction of fmax (or above fmin), a damping ratio above EDGE_MAX_ZETA is rejected
EDGE_FRACTION = 0.1
EDGE_MAX_ZETA = 0.1
#: a record starts before the tap when its first block's rms is below this fraction of the loudest block's
TAP_QUIET = 0.1
TAP_QUIET_BLOCKS = 4
#: a spectral peak marks the band of interest at this multiple of the max-hold spectrum's median
BAND_PEAK_FACTOR = 30.0
#: clipping: this many equal samples in a row on the record's extreme value are a converter at its rail
CLIP_RUN = 3
#: ... on at least this many separate peaks (a quantised peak of a clean decay is a plateau too, once)
CLIP_PEAKS = 3
#: repeated taps: envelope blocks of this many periods of the dominant frequency; a rise by TAP_RISE (and
#: TAP_RISE times faster than the fall before it) above TAP_MIN_LEVEL of the loudest block is a new tap
TAP_BLOCK_PERIODS = 1.5
TAP_RISE = 2.5
TAP_MIN_LEVEL = 0.05
#: close pairs: separation below this many half-power bandwidths (2 zeta f), or the Fourier resolution 1/T
CLOSE_BANDWIDTHS = 2.0
#: a pole of the stabilisation diagram stable over this many successive orders is not lost at the chosen one
STABLE_RUN = 4
#: ... starting at this order or below: the strongest components (noise poles stabilise only at high orders)
LOW_ORDER = 8
#: a spectral peak is one noise makes with this probability over the band (spectral_peaks)
PEAK_FALSE_ALARM = 0.01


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
    interference: str | None = None    # why it is not a mode: "undamped line", "mains 2 x 60 Hz", ...
    frequency_se_fit_hz: float | None = None   # the fit's own standard error (before the segments' scatter)
    frequency_scatter_hz: float = 0.0  # between-segment scatter beyond the noise, added in quadrature
    amplitude_dependent: bool = False  # its frequency moves with its amplitude (see Identification.backbone)
    n_segments: int = 0                # segments it was significant in
    close_to_hz: tuple = ()            # other components within a segment's resolution (a close pair)
    merged_hz: tuple = ()              # the constant-frequency fit's components merged into this mode
    n_taps: int = 0                    # decays of a repeated-tap record it was found in (0: one decay)
    amplitude_dependence: tuple = ()   # what moves with the amplitude: "frequency", "damping"

    def to_json(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "frequency_se_hz": self.frequency_se_hz,
                "damping_ratio": self.damping_ratio, "damping_se": self.damping_se,
                "amplitude": self.amplitude, "amplitude_se": self.amplitude_se,
                "harmonic_of": self.harmonic_of, "harmonic_order": self.harmonic_order,
                "interference": self.interference, "frequency_se_fit_hz": self.frequency_se_fit_hz,
                "frequency_scatter_hz": self.frequency_scatter_hz,
                "amplitude_dependent": self.amplitude_dependent, "n_segments": self.n_segments,
                "close_to_hz": list(self.close_to_hz), "merged_hz": list(self.merged_hz),
                "n_taps": self.n_taps, "amplitude_dependence": list(self.amplitude_dependence)}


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
    band_hz: tuple = (0.0, math.inf)   # (fmin, fmax) searched [Hz]
    band_auto: bool = False            # fmax found in the spectrum (band_of_interest), not given
    decimation: int = 1                # down-sampling factor before identification (fs is after it)
    quantity: str = "displacement"     # what the samples measured; amplitudes are displacement [m]
    time_base: TimeBase | None = None  # the fitted time axis and the stamps' jitter
    window_s: tuple | None = None      # (first, last) time analysed [s], in the record's times
    tap_s: float | None = None         # where the free decay was found to begin, for a record that starts before the tap
    segments: dict | None = None       # {"count", "length_s", "starts_s"} of the segment fits
    backbone: tuple = ()               # per mode: frequency against amplitude over the segments (see _backbone)
    rejected: tuple = ()               # components dropped, each {"frequency_hz", "damping_ratio", "snr", "reason"}
    stabilisation: tuple = ()          # per model order: {"order", "frequency_hz", "damping_ratio", "stable"}
    clipped: dict | None = None        # samples on a rail: {"count", "first_s", "last_s", "low", "high", "note"}
    taps: dict | None = None           # repeated taps: {"count", "starts_s", "frequencies_hz"} (per decay)

    @property
    def structural(self) -> tuple:
        """The modes: neither harmonics nor interference."""
        return tuple(m for m in self.modes if m.harmonic_of is None and m.interference is None)

    @property
    def harmonics(self) -> tuple:
        return tuple(m for m in self.modes if m.harmonic_of is not None)

    @property
    def interference(self) -> tuple:
        """Undamped lines (mains hum and the like), flagged, not modes."""
        return tuple(m for m in self.modes if m.interference is not None)

    def to_json(self) -> dict:
        return {"modes": [m.to_json() for m in self.modes], "offset": self.offset, "offset_se": self.offset_se,
                "noise_rms": self.noise_rms, "fs": self.fs, "n_samples": self.n_samples, "order": self.order,
                "band_hz": list(self.band_hz), "band_auto": self.band_auto, "decimation": self.decimation,
                "quantity": self.quantity,
                "time_base": self.time_base.to_json() if self.time_base is not None else None,
                "window_s": list(self.window_s) if self.window_s else None, "tap_s": self.tap_s,
                "interference_hz": [m.frequency_hz for m in self.interference],
                "segments": self.segments, "backbone": list(self.backbone), "rejected": list(self.rejected),
                "stabilisation": list(self.stabilisation), "clipped": self.clipped, "taps": self.taps}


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
    # right singular vectors from the Gram matrix: far cheaper than the SVD of H
    # LAPACK's MRRR driver: on a shared 2-core machine the default divide-and-conquer one is 10x slower
    from scipy.linalg import eigh as scipy_eigh   # scipy imported when used: a fast command line

    w, V = scipy_eigh(_hankel_gram(y, rows, Lp + 1), driver="evr")
    order = np.argsort(w)[::-1]
    s = np.sqrt(np.maximum(w[order], 0.0))
    return s, V[:, order].T


def _hankel_gram(y, rows, m):
    r"""``H^T H`` of the Hankel matrix ``H[k, j] = y[k + j]`` (``k < rows``, ``j < m``) in O(N log N + m^2).

    The first row is a correlation (by FFT), :math:`G_{0d} = \sum_{k<R} y_k y_{k+d}`;
    down each diagonal :math:`G_{i+1,j+1} = G_{ij} + y_{R+i} y_{R+j} - y_i y_j`.
    """
    N = y.size
    nfft = 1 << int(math.ceil(math.log2(N + m)))
    r = np.fft.irfft(np.conj(np.fft.rfft(y[:rows], nfft)) * np.fft.rfft(y, nfft), nfft)[:m]
    G = np.empty((m, m))
    for d in range(m):
        q = np.arange(m - 1 - d)
        inc = y[rows + q] * y[rows + q + d] - y[q] * y[q + d]
        diag = r[d] + np.concatenate([[0.0], np.cumsum(inc)])
        i = np.arange(m - d)
        G[i, i + d] = diag
        G[i + d, i] = diag
    return G


def _poles_of(Vh, order):
    V = Vh[:order].conj().T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    return z


def matrix_pencil(y, fs, *, order: int | None = None, cols: int = HANKEL_COLUMNS, max_order: int = 40,
                  stabilise: bool = True, diagram: bool = False):
    """Continuous poles ``s`` (Im > 0, decaying) of ``y`` and the model order used.

    With ``order=None`` the order is chosen from the singular values (noise
    floor) and only poles stable across ``order, order + 2, order + 4`` are kept.
    With ``diagram`` a third value is returned: the stabilisation diagram, per
    order ``2, 4, ... max(order + 8, 24)`` (at most ``max_order``) the poles'
    ``frequency_hz`` and ``damping_ratio`` and ``stable`` (a pole of the order
    before within 0.5 % in frequency and 20 % in damping).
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
    if diagram:
        rows, prev = [], None
        for M in range(2, min(max(order + 8, 24), max_order, Vh.shape[0] - 1) + 1, 2):
            sp = continuous(M)
            sp = sp[np.argsort(sp.imag)]
            fr = np.abs(sp) / (2 * math.pi)
            zz = -sp.real / np.maximum(np.abs(sp), 1e-300)
            st = []
            for fk, zk in zip(fr, zz):
                ok = prev is not None and prev[0].size > 0 and bool(np.any(
                    (np.abs(prev[0] - fk) < 0.005 * fk) & (np.abs(prev[1] - zk) < 0.2 * np.maximum(abs(zk), 1e-4))))
                st.append(ok)
            rows.append({"order": M, "frequency_hz": fr.tolist(), "damping_ratio": zz.tolist(), "stable": st})
            prev = (fr, zz)
        diag_rows = tuple(rows)
    if not stabilise:
        return (base, order, diag_rows) if diagram else (base, order)
    others = [continuous(order + 2), continuous(order + 4)]
    stable = []
    for p in base:
        f = abs(p.imag)
        ok = all(o.size and np.min(np.abs(o.imag - p.imag)) < 0.005 * f for o in others)
        if ok:
            stable.append(p)
    if diagram:
        return np.array(stable, dtype=complex), order, diag_rows
    return np.array(stable, dtype=complex), order


# --------------------------------------------------------------------------
# nonlinear least squares


def _pole_powers(t, sig, om):
    """``exp((-sig + i om) t)`` as an ``N x n`` complex array.

    On a uniform grid ``t_k = t_0 + k h`` (every fit of :func:`identify`) the
    exponentials are products of two short tables, ``e^{s h B m} e^{s h j}``
    with ``k = B m + j`` and ``B ~ sqrt(N)``: ``2 sqrt(N) n`` transcendentals
    instead of ``3 N n``, each entry within a few ulp of the direct one.
    """
    s = -np.asarray(sig, float) + 1j * np.asarray(om, float)
    N = t.size
    if N > 256:
        h = (t[-1] - t[0]) / (N - 1)
        if h > 0 and np.max(np.abs(np.diff(t) - h)) < 1e-9 * h:
            B = int(math.isqrt(N)) + 1
            M = -(-N // B)
            small = np.exp(np.outer(h * np.arange(B), s))
            big = np.exp(np.outer(t[0] + h * B * np.arange(M), s))
            return (big[:, None, :] * small[None, :, :]).reshape(M * B, s.size)[:N]
    return np.exp(np.outer(t, s))


def _orthonormal_columns(A):
    """``(Q, R)``, ``A = Q R``: classical Gram-Schmidt applied twice ("twice is enough", Giraud et al. 2005).

    In numpy's own loops (einsum), not LAPACK: with the machine's other work, OpenBLAS's threads made one
    Householder QR of a 16 000 x 13 matrix take 1.4 s instead of 1.4 ms. A column in the span of the ones
    before it gets a zero (its ``R`` diagonal too: the solve then falls back to ``lstsq``).
    """
    N, m = A.shape
    Q = np.empty_like(A)
    R = np.zeros((m, m))
    for j in range(m):
        v = A[:, j].copy()
        for _ in range(2):
            if j:
                r = np.einsum("ij,i->j", Q[:, :j], v)
                v -= np.einsum("ij,j->i", Q[:, :j], r)
                R[:j, j] += r
        norm = math.sqrt(float(np.einsum("i,i->", v, v)))
        R[j, j] = norm
        Q[:, j] = v / norm if norm > 1e-13 * max(math.sqrt(float(np.einsum("i,i->", A[:, j], A[:, j]))), 1e-300) \
            else 0.0
    return Q, R


def _upper_solve(R, b):
    """``R^-1 b`` for an upper-triangular ``R``; LinAlgError when a diagonal is zero (or not finite)."""
    d = np.abs(np.diag(R))
    if not (np.isfinite(R).all() and np.isfinite(b).all()) or d.min() <= 1e-13 * d.max():
        raise np.linalg.LinAlgError("rank-deficient")
    from scipy.linalg import solve_triangular

    return solve_triangular(R, b, lower=False, check_finite=False)


class _SeparableModel:
    """The record's model with the amplitudes eliminated (variable projection, Golub and Pereyra 1973).

    For poles ``theta = (sigma, omega)`` the amplitudes ``(c, a, b)`` are the
    linear least-squares solution ``A(theta)^+ y``; the residual
    ``r(theta) = A A^+ y - y`` has Kaufman's (1975) Jacobian
    ``P_perp dA/dtheta A^+ y`` (``P_perp`` the projector off the columns of
    ``A``). The minimiser is that of the full problem in ``(c, sigma, omega, a,
    b)``, with ``2 n`` nonlinear unknowns instead of ``1 + 4 n``: fewer and
    cheaper Levenberg-Marquardt steps. Evaluations at one ``theta`` are shared
    between the residual and the Jacobian.
    """

    def __init__(self, t, y):
        self.t, self.y = t, y
        self._key = None

    def _at(self, theta):
        key = theta.tobytes()
        if key != self._key:
            n = theta.size // 2
            W = _pole_powers(self.t, theta[:n], theta[n:])
            A = np.hstack([np.ones((self.t.size, 1)), W.real, W.imag])
            Q, R = _orthonormal_columns(A)
            if not np.isfinite(A).all():
                # a trial step that overflowed (a pole grown far negative): a residual the step control rejects
                coef = np.full(A.shape[1], np.nan)
            else:
                try:
                    coef = _upper_solve(R, np.einsum("ij,i->j", Q, self.y))
                except np.linalg.LinAlgError:
                    coef = np.linalg.lstsq(A, self.y, rcond=None)[0]
            self._key, self._val = key, (W, Q, coef, np.einsum("ij,j->i", A, coef) - self.y)
        return self._val

    def residual(self, theta):
        return self._at(theta)[3]

    def jacobian(self, theta):
        W, Q, coef, _ = self._at(theta)
        n = theta.size // 2
        g = W * (coef[1:1 + n] - 1j * coef[1 + n:])
        tt = self.t[:, None]
        D = np.hstack([-tt * g.real, -tt * g.imag])
        return D - np.einsum("ij,jk->ik", Q, np.einsum("ij,ik->jk", Q, D))

    def parameters(self, theta):
        """The full parameter vector ``(c, sigma, omega, a, b)`` at ``theta``."""
        coef = self._at(theta)[2]
        n = theta.size // 2
        return np.concatenate([[coef[0]], theta[:n], theta[n:], coef[1:1 + n], coef[1 + n:]])


def fit_damped_sinusoids(t, y, sig0, om0, max_nfev: int | None = None):
    """Least-squares refinement from initial poles; ``(params, cov, rss)``.

    The amplitudes are eliminated (:class:`_SeparableModel`): Levenberg-Marquardt
    runs on the ``2 n`` decay rates and frequencies only. ``params`` are
    ``(c, sigma, omega, a, b)`` and ``cov = sigma^2 (J^T J)^-1`` with ``J`` the
    full model's Jacobian (:func:`_jacobian`) at the minimum, ``sigma^2 =
    RSS/(N - P)``. ``max_nfev`` bounds the evaluations (default ``100 (1 + 2 n)``):
    a badly conditioned fit (components split by a drifting frequency) otherwise
    iterates for minutes.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    sig0 = np.maximum(np.asarray(sig0, float), 0.0)
    om0 = np.asarray(om0, float)
    n = sig0.size
    from scipy.optimize import least_squares

    model = _SeparableModel(t, y)
    res = least_squares(model.residual, np.concatenate([sig0, om0]), jac=model.jacobian, method="lm",
                        x_scale="jac", xtol=1e-12, ftol=1e-12, max_nfev=max_nfev or 100 * (1 + 2 * n))
    p = model.parameters(res.x)
    r = model.residual(res.x)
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


def _fit_with_drops(tt, y, poles, fmin, fmax, max_nfev=None):
    """Drop-and-refit (section 3): ``(modes, params, cov, rss, rejected)``, never empty when good components exist.

    Components below :data:`MIN_AMPLITUDE_SNR`, with ``zeta`` clearly negative
    or above :data:`MAX_ZETA`, or outside ``[fmin, fmax]`` are dropped: every
    one under an SNR of 1 at once, then the least significant, until none is
    bad (at most one refit per component). When the loop ends empty, the
    components that were good in the first fit are fitted alone.
    """
    rejected = []
    first_good = None
    last = None
    for _ in range(max(poles.size, 1) + 1):
        if poles.size == 0:
            break
        sig, om = -poles.real, poles.imag
        p, cov, rss = fit_damped_sinusoids(tt, y, sig, om, max_nfev=max_nfev)
        n = sig.size
        ms = _modes_from(p, cov, n)
        snr = np.array([m.amplitude / max(m.amplitude_se, 1e-300) for m in ms])
        zeta = np.array([m.damping_ratio for m in ms])
        zse = np.array([m.damping_se for m in ms])
        fr = np.array([m.frequency_hz for m in ms])
        # an undamped line (hum) may fit a hair below zero: flagged later as interference, not dropped
        negative = zeta < -np.maximum(3.0 * zse, 1e-4)
        bad = (snr < MIN_AMPLITUDE_SNR) | negative | (zeta > MAX_ZETA) | (fr > fmax) | (fr < fmin)
        if first_good is None:
            first_good = [k for k in range(n) if not bad[k]]
            first_poles = -p[1:1 + n] + 1j * p[1 + n:1 + 2 * n]
        _, s_, w_, _, _ = _unpack(p, n)
        new_poles = -s_ + 1j * w_
        last = (ms, p, cov, rss)
        if not bad.any():
            return ms, p, cov, rss, rejected
        drop = np.flatnonzero(bad & (snr < 1.0))
        if drop.size == 0:
            drop = np.array([np.flatnonzero(bad)[np.argmin(snr[bad])]])
        for k in drop:
            why = ("amplitude below the noise" if snr[k] < MIN_AMPLITUDE_SNR else
                   "negative damping" if negative[k] else
                   f"damping ratio {zeta[k]:.3g} above {MAX_ZETA}" if zeta[k] > MAX_ZETA else "outside the band")
            rejected.append({"frequency_hz": float(fr[k]), "damping_ratio": float(zeta[k]), "snr": float(snr[k]),
                             "reason": why})
        poles = np.delete(new_poles, drop)
    if first_good:
        sig, om = -first_poles.real[first_good], first_poles.imag[first_good]
        p, cov, rss = fit_damped_sinusoids(tt, y, sig, om, max_nfev=max_nfev)
        return _modes_from(p, cov, len(first_good)), p, cov, rss, rejected
    if last is not None:
        return [], None, None, last[3], rejected
    return [], None, None, float(np.sum((y - y.mean()) ** 2)), rejected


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


def find_tap(y, fs) -> int:
    """Index where the free decay begins in a record that starts before the tap (0 if it does not).

    The record is cut in 400 blocks; it *starts before the tap* when its first
    :data:`TAP_QUIET_BLOCKS` blocks are quiet: rms about the record's median
    (a decay ends at the offset, where the record waited before the tap)
    below :data:`TAP_QUIET` of the loudest block's. Several blocks, because a
    decay that starts at a zero crossing is briefly small. The tap is the first
    sample after the quiet blocks more than 5 pre-tap standard deviations off
    the pre-tap level; the decay is taken from the largest excursion within
    two blocks of it, plus 1 ms for the hammer's contact.
    """
    y = np.asarray(y, float)
    n = y.size
    B = max(8, n // 400)
    nb = n // B
    if nb < 2 * TAP_QUIET_BLOCKS:
        return 0
    base = float(np.median(y))
    blocks = (y[:nb * B] - base).reshape(nb, B)
    rms = np.sqrt(np.mean(blocks**2, axis=1))
    m = int(np.argmax(rms))
    if m < TAP_QUIET_BLOCKS or np.any(rms[:TAP_QUIET_BLOCKS] >= TAP_QUIET * rms[m]):
        return 0
    loud = int(np.flatnonzero(rms > TAP_QUIET * rms[m])[0])
    quiet = max(loud - 1, 1)
    level = float(np.median(y[:quiet * B]))
    sd = float(np.std(y[:quiet * B])) or float(rms[0]) or 1e-300
    lo = (quiet - 1) * B
    dev = np.abs(y[lo:] - level)
    over = np.flatnonzero(dev > 5.0 * sd)
    if over.size == 0:
        return 0
    i0 = lo + int(over[0])
    hi = min(n, i0 + 2 * B)
    peak = i0 + int(np.argmax(np.abs(y[i0:hi] - level)))
    return int(min(peak + max(2, int(round(1e-3 * fs))), n - 16))


def band_of_interest(y, fs) -> float:
    """Top of the band where the record has content [Hz]: 1.3 times the highest spectral peak above the noise.

    Max-hold of Hann-windowed periodograms (a decaying mode stands out in the
    first segments even when the record is mostly noise), against the median
    over frequency as the noise floor: a peak counts at :data:`BAND_PEAK_FACTOR`
    times the floor, far above the largest noise bin (about ln(bins x
    segments) / ln(segments) times the median).
    """
    y = np.asarray(y, float) - np.mean(y)
    nper = int(min(y.size, 4096))
    step = nper // 2
    w = np.hanning(nper)
    starts = range(0, max(y.size - nper, 0) + 1, step)
    hold = None
    for k, i in enumerate(starts):
        if k >= 256:
            break
        P = np.abs(np.fft.rfft((y[i:i + nper] - y[i:i + nper].mean()) * w)) ** 2
        hold = P if hold is None else np.maximum(hold, P)
    f = np.fft.rfftfreq(nper, 1.0 / fs)
    floor = float(np.median(hold[1:])) or 1e-300
    over = np.flatnonzero(hold[1:] > BAND_PEAK_FACTOR * floor) + 1
    if over.size == 0:
        return 0.45 * fs
    return float(min(0.45 * fs, 1.3 * f[over[-1]] + 3 * fs / nper))


def _decimate(y, fs, fmax):
    """``(y, q)``: ``y`` low-passed and down-sampled by ``q`` so that the new rate is about 4 fmax.

    A zero-phase FIR (:func:`scipy.signal.resample_poly`, Kaiser window)
    multiplies each damped exponential ``e^{s t}`` by the constant ``H(s)``: the
    poles are kept; the filter's start and end transients (10 output samples
    each) are cut off.
    """
    from scipy.signal import resample_poly

    q = int(fs // (DECIMATE_FS_OVER_FMAX * fmax))
    if q < 2:
        return y, 1
    mean = float(np.mean(y))
    out = resample_poly(y - mean, 1, q, window=("kaiser", 8.0)) + mean
    edge = 12
    return out[edge:out.size - edge], q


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


def _reject_band_edge(modes, fmin, fmax, rejected):
    """Components at the band's edges with implausible damping are the edge's leakage, not modes."""
    keep = []
    for m in modes:
        near = m.frequency_hz > (1.0 - EDGE_FRACTION) * fmax or (fmin > 0 and m.frequency_hz < (1 + EDGE_FRACTION) * fmin)
        if near and m.damping_ratio > EDGE_MAX_ZETA:
            rejected.append({"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                             "snr": m.amplitude / max(m.amplitude_se, 1e-300),
                             "reason": f"at the band edge with damping ratio {m.damping_ratio:.3g} "
                                       f"(above {EDGE_MAX_ZETA})"})
        else:
            keep.append(m)
    return keep


def _groups(modes, width_hz):
    """Chains of components closer than ``width_hz`` (or 0.5 %): unresolvable within one segment."""
    order = sorted(range(len(modes)), key=lambda k: modes[k].frequency_hz)
    groups = []
    for k in order:
        f = modes[k].frequency_hz
        if groups and f - modes[groups[-1][-1]].frequency_hz < max(width_hz, 0.005 * f):
            groups[-1].append(k)
        else:
            groups.append([k])
    return groups


def _segment_analysis(tt, y, modes, fs, fmin, fmax, quantity, progress=None):
    """Successive segments, one component per group of close ones: ``(groups, per_group, seg_info)``.

    The record is cut into up to :data:`MAX_SEGMENTS` segments of at least
    :data:`SEGMENT_CYCLES` periods of the lowest component (each at most
    :data:`SEGMENT_SAMPLES` samples, taken from the start of its share of the
    record). Each segment is fitted from the whole record's poles, close
    components merged (amplitude-weighted); components insignificant in a
    segment, or gone off their group's frequency by more than the group's
    width, two segment resolutions or 1 % (to another mode's), are dropped
    there and in the later segments. Returns, per group, the segments' times,
    frequencies, standard errors, damping ratios and displacement amplitudes
    at the segment's middle.
    """
    if not modes:
        return [], [], None
    span = float(tt[-1] - tt[0])
    flow = min(m.frequency_hz for m in modes)
    length = max(span / MAX_SEGMENTS, SEGMENT_CYCLES / flow)
    K = int(span // length)
    if K < 3:
        return [], [], None
    share = int(tt.size // K)
    ls = int(min(share, SEGMENT_SAMPLES, round(length * fs)))
    groups = _groups(modes, 1.0 / (ls / fs))
    sig0, om0 = [], []
    for g in groups:
        w = np.array([modes[k].amplitude for k in g])
        f = float(np.sum(w * [modes[k].frequency_hz for k in g]) / w.sum())
        z = float(np.sum(w * [modes[k].damping_ratio for k in g]) / w.sum())
        wn = 2 * math.pi * f
        sig0.append(max(z, 0.0) * wn)
        om0.append(wn * math.sqrt(max(1 - z * z, 0.0)))
    sig0, om0 = np.array(sig0), np.array(om0)
    f_init = np.hypot(sig0, om0) / (2 * math.pi)
    # a segment's component that wandered off to another mode's frequency is not this group's
    seg_dur = ls / fs
    tol = np.array([max(np.ptp([modes[k].frequency_hz for k in g]), 2.0 / seg_dur, 0.01 * fi)
                    for g, fi in zip(groups, f_init)])
    per = [{"t_s": [], "frequency_hz": [], "frequency_se_hz": [], "damping_ratio": [], "damping_se": [],
            "amplitude_m": []}
           for _ in groups]
    starts = []
    active = [True] * len(groups)
    for k in range(K):
        if progress:
            progress(f"segment {k + 1} of {K}", 0.6 + 0.35 * k / K)
        i0 = k * share
        seg_t = tt[i0:i0 + ls]
        seg_y = y[i0:i0 + ls]
        starts.append(float(seg_t[0]))
        # a component gone below the noise in a free decay does not come back: later segments leave it out
        idx = [j for j in range(len(groups)) if active[j]]
        for _ in range(3):
            if not idx:
                break
            p, cov, _ = fit_damped_sinusoids(seg_t - seg_t[0], seg_y, sig0[idx], om0[idx], max_nfev=60)
            ms = _modes_from(p, cov, len(idx))
            snr = np.array([m.amplitude / max(m.amplitude_se, 1e-300) for m in ms])
            fr = np.array([m.frequency_hz for m in ms])
            zz = np.array([m.damping_ratio for m in ms])
            wandered = np.abs(fr - f_init[idx]) > tol[idx]
            bad = (snr < MIN_AMPLITUDE_SNR) | (fr < fmin) | (fr > fmax) | (zz > MAX_ZETA) | (zz < -0.01) | wandered
            if not bad.any():
                break
            for j, b in zip(idx, bad):
                if b and k > 0:
                    active[j] = False
            idx = [j for j, b in zip(idx, bad) if not b]
        else:
            idx = []
        if not idx:
            if not any(active):
                break
            continue
        mid = 0.5 * (seg_t[-1] - seg_t[0])
        for j, m in zip(idx, _to_displacement(ms, quantity)):
            sig = m.damping_ratio * 2 * math.pi * m.frequency_hz
            per[j]["t_s"].append(float(seg_t[0] + mid))
            per[j]["frequency_hz"].append(m.frequency_hz)
            per[j]["frequency_se_hz"].append(m.frequency_se_hz)
            per[j]["damping_ratio"].append(m.damping_ratio)
            per[j]["damping_se"].append(m.damping_se)
            per[j]["amplitude_m"].append(m.amplitude * math.exp(-sig * mid))
    info = {"count": K, "length_s": ls / fs, "starts_s": starts}
    return groups, per, info


def _backbone(points):
    """Frequency against amplitude from the segments: the constant and the ``f0 + c A^2`` fits.

    ``c A^2`` is the first term of a cubic (Duffing) spring's backbone,
    ``omega = omega_0 (1 + 3 eps A^2 / 8)``. ``amplitude_dependent`` when the
    slope is more than :data:`BACKBONE_T` of its standard error *and* the
    segments disagree with one constant frequency (chi^2 above its 99 %
    quantile). ``excess_var`` is the between-segment variance not explained by
    the segments' own standard errors (0 when they agree).
    """
    from scipy.stats import chi2 as chi2_dist

    f = np.asarray(points["frequency_hz"], float)
    se = np.maximum(np.asarray(points["frequency_se_hz"], float), 1e-12 * np.abs(f).max(initial=1.0))
    A = np.asarray(points["amplitude_m"], float)
    K = f.size
    out = {**points, "n_segments": int(K), "amplitude_dependent": False, "excess_var": 0.0,
           "consistent": True, "f0_hz": None, "f0_se_hz": None, "slope_hz_per_m2": None, "slope_se": None}
    if K < 3:
        return out
    w = 1.0 / se**2
    fw = float(np.sum(w * f) / np.sum(w))
    chi2 = float(np.sum(w * (f - fw) ** 2))
    inconsistent = chi2 > chi2_dist.ppf(0.99, K - 1)
    out["consistent"] = not inconsistent
    if inconsistent:
        out["excess_var"] = float(max(np.var(f, ddof=1) - np.mean(se**2), 0.0))
    X = np.column_stack([np.ones(K), A**2])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], f * sw, rcond=None)
    r = f - X @ coef
    s2 = max(1.0, float(np.sum(w * r**2)) / max(K - 2, 1))
    cov = s2 * np.linalg.pinv((X * w[:, None]).T @ X)
    out["f0_hz"], out["slope_hz_per_m2"] = float(coef[0]), float(coef[1])
    out["f0_se_hz"], out["slope_se"] = float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))
    out["amplitude_dependent"] = bool(inconsistent and abs(coef[1]) > BACKBONE_T * out["slope_se"])
    return out


# --------------------------------------------------------------------------
# never miss a strong mode (issue 23): poles stable at low orders, peaks the fit left


def _low_order_poles(poles, stab, fmin, fmax):
    """``poles`` with the poles stable over :data:`STABLE_RUN` successive orders of the diagram added.

    The order+2/+4 test at the chosen order can drop a pole that the
    stabilisation diagram shows stable at every lower order (a dominant mode
    whose model needs more poles at high orders: a frequency moving with the
    amplitude, a second tap): a track of poles within 0.5 % in frequency and
    20 % in damping over :data:`STABLE_RUN` successive orders, starting at
    :data:`LOW_ORDER` or below, that no pole of
    ``poles`` is within 0.5 % of joins them, at its highest order's value.
    """
    run: dict = {}       # pole of the last order -> (successive orders it was stable over, first order)
    found = []
    for row in stab:
        new_run = {}
        for fk, zk, ok in zip(row["frequency_hz"], row["damping_ratio"], row["stable"]):
            prev = [r for (f0, _), r in run.items() if abs(f0 - fk) < 0.005 * fk] if ok else []
            best = max(prev) if prev else (0, row["order"])
            new_run[(fk, zk)] = (best[0] + 1, best[1])
        run = new_run
        # a track from the low orders (the strongest components); noise poles stabilise only at high ones
        found.extend((f, z) for (f, z), (r, first) in run.items() if r >= STABLE_RUN and first <= LOW_ORDER)
    out = list(poles)
    for f, z in sorted(found, key=lambda fz: -fz[0]):
        if not fmin <= f <= fmax or not 0 <= z < MAX_ZETA:
            continue
        if any(abs(abs(p) / (2 * math.pi) - f) < 0.005 * f for p in out):
            continue
        wn = 2 * math.pi * f
        out.append(complex(-z * wn, wn * math.sqrt(1 - z * z)))
    out = np.array(out, dtype=complex)
    return out[np.argsort(np.abs(out.imag))]


def spectral_peaks(y, fs, fmin, fmax, false_alarm: float = None):
    """Peaks of the Hann periodogram of ``y`` that noise would not make: ``[(f_hz, ratio_to_floor), ...]``.

    For white noise each bin is an exponential variable (chi-square with two
    degrees of freedom): ``P(bin > x mean) = e^{-x}``, and the median is ``ln 2``
    times the mean. Over the ``K`` bins of the band ``[fmin, fmax]`` the
    largest noise bin exceeds ``ln(K / alpha) / ln 2`` times the median with
    probability ``alpha`` (:data:`PEAK_FALSE_ALARM`): a local maximum above
    that is a peak. The floor is the median over the band (a record that is
    all modes makes it high: peaks are then missed, never invented).
    """
    alpha = PEAK_FALSE_ALARM if false_alarm is None else false_alarm
    y = np.asarray(y, float) - np.mean(y)
    P = np.abs(np.fft.rfft(y * np.hanning(y.size))) ** 2
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    band = np.flatnonzero((f >= max(fmin, 2.0 * fs / y.size)) & (f <= fmax))
    if band.size < 8:
        return []
    floor = float(np.median(P[band])) or 1e-300
    level = math.log(band.size / alpha) / math.log(2.0)
    Pb = P[band]
    loc = np.flatnonzero((Pb[1:-1] > Pb[:-2]) & (Pb[1:-1] >= Pb[2:]) & (Pb[1:-1] > level * floor)) + 1
    return [(float(f[band[i]]), float(Pb[i] / floor)) for i in loc]


def _uncovered(peaks, components, resolution_hz):
    """The peaks no component explains: none within three resolutions or two half-power bandwidths."""
    out = []
    for fp, ratio in peaks:
        if not any(abs(fp - fc) < max(3.0 * resolution_hz, 4.0 * abs(zc) * fc) for fc, zc in components):
            out.append((fp, ratio))
    return out


def _missed_peaks(tf, yf, fs, fmin, fmax, p, n, rejected):
    """Peaks of the fit's residual above the noise (:func:`spectral_peaks`) that no component is near."""
    if p is None:
        resid = yf
        comps = []
    else:
        c, sig, om, a, b = _unpack(p, n)
        resid = yf - damped_sinusoids(tf, c, sig, om, a, b)
        comps = [(math.hypot(s_, w_) / (2 * math.pi), s_ / max(math.hypot(s_, w_), 1e-300)) for s_, w_ in zip(sig, om)]
    comps += [(r["frequency_hz"], r["damping_ratio"] or 0.0) for r in rejected]
    peaks = _uncovered(spectral_peaks(resid, fs, fmin, fmax), comps, fs / max(yf.size, 1))
    if not peaks or p is None:
        return peaks
    # a peak the model left is most of the record's power there; a mode's misfit (a frequency moving with
    # the amplitude) leaves residual peaks on its skirt that are a small part of the power the model explains
    w = np.hanning(yf.size)
    P_res = np.abs(np.fft.rfft((resid - resid.mean()) * w)) ** 2
    P_rec = np.abs(np.fft.rfft((yf - yf.mean()) * w)) ** 2
    df = fs / yf.size
    level = math.log(max(P_rec.size, 2) / PEAK_FALSE_ALARM) / math.log(2.0)
    out = []
    for fp, r in peaks:
        i = int(round(fp / df))
        half = max(20, int(0.1 * i))
        # and a peak of the record itself against its neighbourhood (a hump of a nonstationary mode is no peak)
        local = float(np.median(P_rec[max(i - half, 1):i + half + 1]))
        if P_res[i] >= 0.5 * P_rec[i] and P_rec[i] >= level * local:
            out.append((fp, r))
    return out


# --------------------------------------------------------------------------
# signal artefacts: clipping, repeated taps, close pairs (issue 23)


def find_clipping(y, clip_range=None) -> dict | None:
    """The clipped samples of a record: ``{"count", "first", "last", "low", "high"}`` (indices), or None.

    A sample is clipped when it lies on a rail: at or beyond ``clip_range``
    ``(low, high)`` when given (an ADXL345's +-16 g, an ADC's 0 and 4095),
    else on the record's own extreme value when that value is taken on at
    least :data:`CLIP_PEAKS` separate peaks, one of them a run of
    :data:`CLIP_RUN` equal samples: a converter at its rail repeats its code
    cycle after cycle, while a decay's successive peaks differ (a quantised
    record's highest peak may be a plateau of equal codes, but only once).
    """
    y = np.asarray(y, float)
    if clip_range is not None:
        low, high = float(clip_range[0]), float(clip_range[1])
        on = (y <= low) | (y >= high)
    else:
        low, high = float(y.min()), float(y.max())
        on = np.zeros(y.size, bool)
        for rail in (low, high):
            at = y == rail
            # runs of equal samples on the rail
            edges = np.flatnonzero(np.diff(np.concatenate([[0], at.view(np.int8), [0]])))
            runs = edges[1::2] - edges[::2]
            # a rail: several peaks flattened on one value (a decay's peaks differ), one of them a plateau
            if runs.size >= CLIP_PEAKS and runs.max() >= CLIP_RUN:
                on |= at
    idx = np.flatnonzero(on)
    if idx.size == 0:
        return None
    return {"count": int(idx.size), "first": int(idx[0]), "last": int(idx[-1]), "low": low, "high": high}


def _dominant_frequency(y, fs) -> float:
    """The highest periodogram bin's frequency above two record-resolutions [Hz]."""
    y = np.asarray(y, float) - np.mean(y)
    P = np.abs(np.fft.rfft(y * np.hanning(y.size))) ** 2
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    ok = f > 2.0 * fs / y.size
    if not ok.any():
        return fs / 4
    return float(f[ok][np.argmax(P[ok])])


def find_taps(y, fs) -> list:
    """``[(start, end), ...]``: the decays of a record of repeated taps (indices; empty for one decay).

    The envelope is the rms over blocks of :data:`TAP_BLOCK_PERIODS` periods
    of the record's dominant frequency (about the median). A new tap is a
    block whose envelope is at least :data:`TAP_RISE` times the minimum of the
    two blocks before it, *and* rises at least :data:`TAP_RISE` times faster
    than the envelope fell into that minimum: a free decay never rises, and the
    beat of a close pair rises out of its null as fast as it fell into it,
    while a tap's rise is sudden after a slow decay. Taps below
    :data:`TAP_MIN_LEVEL` of the loudest block are ignored. The decay is taken
    from the largest excursion in the tap's block and the next.
    """
    y = np.asarray(y, float)
    y = y - np.median(y)
    n = y.size
    B = int(max(8, round(TAP_BLOCK_PERIODS * fs / _dominant_frequency(y, fs))))
    nb = n // B
    if nb < 8:
        return []
    rms = np.sqrt(np.mean(y[:nb * B].reshape(nb, B) ** 2, axis=1))
    top = float(rms.max())
    starts = []
    for k in range(2, nb):
        m = k - 1 if rms[k - 1] <= rms[k - 2] else k - 2
        low = max(float(rms[m]), 1e-300)
        rise = rms[k] / low
        fall = rms[max(m - 2, 0)] / low
        if rise < TAP_RISE or rise < TAP_RISE * fall or rms[k] < TAP_MIN_LEVEL * top:
            continue
        if starts and k - starts[-1] < 3:
            continue
        starts.append(k)
    if not starts:
        return []
    first = int(np.flatnonzero(rms > TAP_MIN_LEVEL * top)[0])
    begin = [first * B + int(np.argmax(np.abs(y[first * B:(first + 2) * B])))]
    for k in starts:
        begin.append(k * B + int(np.argmax(np.abs(y[k * B:(k + 2) * B]))))
    # each decay ends where the block of the next tap's rise begins
    ends = [(k - 1) * B for k in starts] + [n]
    return [(a, b) for a, b in zip(begin, ends) if b > a]


def _combine_taps(parts, starts_s):
    """One list of modes from the decays identified apart: mean, scatter and count per mode.

    Components of the decays are grouped by frequency (within 1 % or four
    combined standard errors of the group's first); per group the frequency and
    damping ratio are the means over the decays, their standard errors the
    larger of the scatter's (``std / sqrt(K)``) and the decays' own
    (``sqrt(sum se^2) / K``); ``n_taps`` is the count ``K`` and
    ``frequency_scatter_hz`` the standard deviation over the decays.
    """
    comps = sorted(((m, i) for i, part in enumerate(parts) for m in part.modes), key=lambda c: c[0].frequency_hz)
    groups = []
    for m, i in comps:
        g = groups[-1] if groups else None
        if g is not None and i not in {j for _, j in g}:
            m0 = g[0][0]
            if abs(m.frequency_hz - m0.frequency_hz) < max(0.01 * m0.frequency_hz,
                                                          4.0 * math.hypot(m.frequency_se_hz, m0.frequency_se_hz)):
                g.append((m, i))
                continue
        groups.append([(m, i)])
    modes = []
    for g in groups:
        ms = [m for m, _ in g]
        K = len(ms)
        f = np.array([m.frequency_hz for m in ms])
        z = np.array([m.damping_ratio for m in ms])
        if K == 1:
            modes.append(Mode(**{**ms[0].__dict__, "n_taps": 1, "harmonic_of": None, "harmonic_order": None}))
            continue
        fse = max(float(np.std(f, ddof=1)) / math.sqrt(K), math.sqrt(sum(m.frequency_se_hz**2 for m in ms)) / K)
        zse = max(float(np.std(z, ddof=1)) / math.sqrt(K), math.sqrt(sum(m.damping_se**2 for m in ms)) / K)
        strongest = max(ms, key=lambda m: m.amplitude)
        modes.append(Mode(**{**strongest.__dict__, "frequency_hz": float(np.mean(f)), "frequency_se_hz": fse,
                             "damping_ratio": float(np.mean(z)), "damping_se": zse,
                             "frequency_scatter_hz": float(np.std(f, ddof=1)), "n_taps": K,
                             "amplitude_dependent": any(m.amplitude_dependent for m in ms),
                             "harmonic_of": None, "harmonic_order": None,
                             "close_to_hz": ()}))
    info = {"count": len(parts), "starts_s": list(starts_s),
            "frequencies_hz": [[m.frequency_hz for m in p.structural] for p in parts]}
    return modes, info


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


def _damping_moves_with_amplitude(points) -> bool:
    """The segments' damping ratios move with the amplitude (air or friction damping, a loosening clamp).

    As :func:`_backbone` for the frequency: one constant damping ratio is refused (chi^2 above its 99 %
    quantile, with the segments' own standard errors) *and* the slope of ``zeta`` against the amplitude is
    more than :data:`BACKBONE_T` standard errors (weighted least squares, scaled by the fit's chi^2).
    """
    from scipy.stats import chi2 as chi2_dist

    z = np.asarray(points.get("damping_ratio", []), float)
    se = np.asarray(points.get("damping_se", []), float)
    A = np.asarray(points.get("amplitude_m", []), float)
    K = z.size
    if K < 3 or se.size != K or not np.all(se > 0):
        return False
    w = 1.0 / se**2
    zw = float(np.sum(w * z) / np.sum(w))
    if float(np.sum(w * (z - zw) ** 2)) <= chi2_dist.ppf(0.99, K - 1):
        return False
    X = np.column_stack([np.ones(K), A])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], z * sw, rcond=None)
    r = z - X @ coef
    s2 = max(1.0, float(np.sum(w * r**2)) / max(K - 2, 1))
    cov = s2 * np.linalg.pinv((X * w[:, None]).T @ X)
    return bool(abs(coef[1]) > BACKBONE_T * math.sqrt(cov[1, 1]))


def identify(t, y, *, max_modes: int = 12, fmin: float | None = 0.0, fmax: float | None = None,
             order: int | None = None, label: str = "record", quantity: str = "displacement",
             t_start: float | None = None, t_end: float | None = None, find_start: bool = True,
             segments: bool = True, progress: Callable | None = None, clip_range=None,
             taps: bool = True) -> Identification:
    """Modes of a free-decay record ``y(t)``: frequency, damping, standard errors, and what is not a mode.

    Parameters
    ----------
    t, y : array
        Time stamps [s] (uniform up to a jitter: :mod:`solver.timebase`) and
        the tip's ``quantity`` (displacement [m], velocity [m/s] or
        acceleration [m/s^2]).
    max_modes : int
        Most components kept (the most significant).
    fmin, fmax : float or None
        Band searched [Hz]; ``fmax=None``: found in the spectrum
        (:func:`band_of_interest`). Records longer than
        :data:`MAX_IDENT_SAMPLES` are decimated to about 4 fmax.
    t_start, t_end : float or None
        Analysis window [s], in the record's own times. Without ``t_start`` a
        quiet stretch before the tap is skipped (:func:`find_tap`) when
        ``find_start``.
    segments : bool
        Fit successive segments (records of at least 3 x
        :data:`SEGMENT_CYCLES` periods): frequency against amplitude
        (``backbone``), close pairs that are one amplitude-dependent mode
        merged, and the between-segment scatter added to each frequency's
        standard error.
    progress : callable(stage: str, fraction: float), optional
    clip_range : (low, high) or None
        The instrument's range in the record's unit (an ADXL345's +-16 g in
        m/s^2, an ADC's codes): samples at or beyond it are clipped. Without
        it, runs of :data:`CLIP_RUN` equal samples on the record's extreme
        values are (:func:`find_clipping`). The clipped span at the start of the
        decay is left out (``clipped`` says what).
    taps : bool
        Look for repeated taps (:func:`find_taps`, when no window is given):
        each decay is identified apart and the modes combined
        (:func:`_combine_taps`; ``taps`` and each mode's ``n_taps``).

    Returns
    -------
    Identification
    """
    def tell(stage, frac):
        if progress:
            progress(stage, frac)

    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 16:
        raise ParameterError(label, "needs matching time and signal arrays of at least 16 samples")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise ParameterError(label, "has NaN or infinite samples")
    if quantity not in QUANTITIES:
        raise ParameterError("quantity", f"must be one of {', '.join(QUANTITIES)}, got {quantity!r}")
    if not (isinstance(max_modes, (int, np.integer)) and max_modes >= 1):
        raise ParameterError("max_modes", f"must be a positive integer, got {max_modes!r}")
    tell("time base", 0.0)
    tb, problem = check_time_base(t)
    if problem is not None:
        raise ParameterError(f"{label}:sample {problem[0]}", problem[1])
    t, y, tb = uniform_samples(t, y, tb)
    fs = 1.0 / tb.step_s
    # window: explicit, else the decay after a tap
    lo, hi = 0, t.size
    if t_start is not None:
        if not t[0] - 0.5 * tb.step_s <= t_start < t[-1]:
            raise ParameterError("t_start", f"{t_start:g} s is outside the record ({t[0]:.6g} to {t[-1]:.6g} s)")
        lo = int(np.searchsorted(t, t_start - 1e-9 * tb.step_s))
    if t_end is not None:
        if not t[0] < t_end <= t[-1] + 0.5 * tb.step_s:
            raise ParameterError("t_end", f"{t_end:g} s is outside the record ({t[0]:.6g} to {t[-1]:.6g} s)")
        hi = int(np.searchsorted(t, t_end + 1e-9 * tb.step_s, side="right"))
    if hi - lo < 16:
        raise ParameterError("t_end" if t_end is not None else "t_start", "the window holds fewer than 16 samples")
    if taps and t_start is None and t_end is None:
        windows = find_taps(y[lo:hi], fs)
        if len(windows) >= 2:
            return _identify_taps(t[lo:hi], y[lo:hi], windows, tb, label=label, max_modes=max_modes, fmin=fmin,
                                  fmax=fmax, order=order, quantity=quantity, segments=segments,
                                  clip_range=clip_range)
    tap = None
    if t_start is None and find_start:
        k = find_tap(y[lo:hi], fs)
        if k > 0:
            lo += k
            tap = float(t[lo])
    clipped = _leave_out_clipped(t, y, lo, hi, fs, clip_range, label)
    if clipped is not None:
        lo = clipped.pop("resume")
    t, y = t[lo:hi], y[lo:hi]
    nyq = 0.5 * fs
    fmin = 0.0 if fmin is None else float(fmin)
    band_auto = fmax is None
    if fmax is None:
        fmax = band_of_interest(y, fs) if y.size > MAX_IDENT_SAMPLES else 0.45 * fs
    fmax = float(min(fmax, 0.45 * fs)) if band_auto else float(min(fmax, nyq))
    if not 0 <= fmin < fmax:
        raise ParameterError("fmin", f"must be from 0 to below fmax = {fmax:g} Hz, got {fmin:g}")
    q = 1
    if y.size > MAX_IDENT_SAMPLES:
        tell("decimating", 0.05)
        y, q = _decimate(y, fs, fmax)
        if q > 1:
            t = t[0] + 12 * q / fs + (q / fs) * np.arange(y.size)
            fs = fs / q
    tt = t - t[0]
    n_all = y.size
    # the whole-record fit on the first MAX_FIT_SAMPLES (the decay's strongest part)
    nfit = min(n_all, MAX_FIT_SAMPLES)
    tf, yf = tt[:nfit], y[:nfit]
    tell("poles (matrix pencil)", 0.1)
    poles, used, stab = matrix_pencil(yf, fs, order=order, diagram=True)
    if poles.size == 0:
        poles, used = matrix_pencil(yf, fs, order=order, stabilise=False)
    f = np.abs(poles) / (2 * math.pi)
    poles = poles[(f >= fmin) & (f <= fmax)]
    poles = poles[np.argsort(np.abs(poles.imag))]
    merged = []
    for p in poles:
        if merged and abs(p.imag - merged[-1].imag) < 1e-3 * abs(p.imag):
            continue
        merged.append(p)
    poles = np.array(merged, dtype=complex)
    if order is None:
        poles = _low_order_poles(poles, stab, fmin, fmax)
    tell("least-squares fit", 0.3)
    ms, p, cov, rss, rejected = _fit_with_drops(tf, yf, poles, fmin, fmax, max_nfev=MAX_NFEV)
    # a peak of the residual above the noise that no component is near: listed, not lost (a refit with its
    # pole added made the real record's fit wander off its strongest mode)
    for fp, ratio in _missed_peaks(tf, yf, fs, fmin, fmax, p, len(ms), rejected):
        rejected.append({"frequency_hz": fp, "damping_ratio": None, "snr": None, "peak_to_floor": ratio,
                         "reason": f"spectral peak {ratio:.0f} x the noise floor of the residual that no "
                                   "significant damped sinusoid fits"})
    if p is not None:
        offset, offset_se = float(p[0]), float(math.sqrt(max(cov[0, 0], 0.0)))
    else:
        offset, offset_se = float(yf.mean()), float(np.std(yf) / math.sqrt(yf.size))
    ms = _reject_band_edge(ms, fmin, fmax, rejected)
    ms = _to_displacement(ms, quantity)
    ms = [Mode(**{**m.__dict__, "frequency_se_fit_hz": m.frequency_se_hz}) for m in ms]
    backbone, seg_info = [], None
    if segments and ms:
        tell("segments", 0.6)
        groups, per, seg_info = _segment_analysis(tt, y, ms, fs, fmin, fmax, quantity, progress)
        new = [] if seg_info is not None else list(ms)
        for g, pts in zip(groups, per):
            bb = _backbone(pts)
            bb["damping_amplitude_dependent"] = _damping_moves_with_amplitude(pts)
            comps = [ms[k] for k in g]
            if len(g) > 1 and bb["amplitude_dependent"]:
                # one mode whose frequency moves with its amplitude, split by a constant-frequency fit
                fk = np.asarray(bb["frequency_hz"])
                sek = np.asarray(bb["frequency_se_hz"])
                fbar = float(np.mean(fk))
                se_tot = float(math.sqrt(np.var(fk, ddof=1) + np.mean(sek**2)))
                zk = np.asarray(bb["damping_ratio"])
                strongest = max(comps, key=lambda m: m.amplitude)
                mode = Mode(**{**strongest.__dict__, "frequency_hz": fbar, "frequency_se_hz": se_tot,
                               "frequency_scatter_hz": float(np.std(fk, ddof=1)),
                               "damping_ratio": float(np.mean(zk)),
                               "damping_se": float(max(np.std(zk, ddof=1), strongest.damping_se)),
                               # the first segment's amplitude, carried back to the record's start
                               "amplitude": float(bb["amplitude_m"][0] * math.exp(
                                   2 * math.pi * fbar * float(np.mean(zk)) * bb["t_s"][0])),
                               "amplitude_dependent": True, "amplitude_dependence": ("frequency",),
                               "n_segments": bb["n_segments"],
                               "merged_hz": tuple(m.frequency_hz for m in comps)})
                bb_mode = [mode]
                bb["mode_frequency_hz"] = fbar
            else:
                bb_mode = []
                for m in comps:
                    extra = bb["excess_var"] if len(g) == 1 else 0.0
                    kw = {"n_segments": bb["n_segments"] if len(g) == 1 else 0}
                    if extra > 0:
                        kw.update(frequency_se_hz=float(math.sqrt(m.frequency_se_hz**2 + extra)),
                                  frequency_scatter_hz=float(math.sqrt(extra)))
                    if len(g) == 1 and (bb["amplitude_dependent"] or bb["damping_amplitude_dependent"]):
                        kw["amplitude_dependent"] = True
                        kw["amplitude_dependence"] = tuple(
                            q for q, on in (("frequency", bb["amplitude_dependent"]),
                                            ("damping", bb["damping_amplitude_dependent"])) if on)
                    if len(g) > 1:
                        kw["close_to_hz"] = tuple(c.frequency_hz for c in comps if c is not m)
                    bb_mode.append(Mode(**{**m.__dict__, **kw}))
                bb["mode_frequency_hz"] = bb_mode[0].frequency_hz if len(g) == 1 else None
            new.extend(bb_mode)
            if bb["n_segments"] >= 3:
                backbone.append({k: v for k, v in bb.items() if k != "excess_var"} |
                                {"frequency_mean_hz": float(np.mean(bb["frequency_hz"])),
                                 "components_hz": [c.frequency_hz for c in comps]})
        ms = new
    ms = _flag_interference(ms)
    ms = _flag_close_pairs(ms, 1.0 / (seg_info["length_s"] if seg_info else max(float(tf[-1]), 1.0 / fs)))
    if len(ms) > max_modes:
        ranked = sorted(ms, key=lambda m: -m.amplitude / max(m.amplitude_se, 1e-300))
        ms = ranked[:max_modes]
        rejected += [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                      "snr": m.amplitude / max(m.amplitude_se, 1e-300), "reason": f"beyond max_modes = {max_modes}"}
                     for m in ranked[max_modes:]]
    modes = _flag_harmonics(ms)
    for bb in backbone:
        bb["mode"] = next((i for i, m in enumerate(modes) if m.frequency_hz == bb["mode_frequency_hz"]), None)
    dof = max(yf.size - (1 + 4 * len(modes)), 1)
    tell("spectrum", 0.97)
    freqs, spec = _spectrum(y[:min(y.size, 1 << 16)], fs)
    tell("done", 1.0)
    return Identification(modes=modes, offset=offset, offset_se=offset_se, noise_rms=math.sqrt(rss / dof), fs=fs,
                          n_samples=int(n_all), order=int(used), spectrum_hz=freqs, spectrum=spec,
                          band_hz=(fmin, fmax), band_auto=band_auto, decimation=q, quantity=quantity,
                          time_base=tb, window_s=(float(t[0]), float(t[-1])), tap_s=tap,
                          segments=seg_info, backbone=tuple(backbone), rejected=tuple(rejected),
                          stabilisation=stab, clipped=clipped)


def _leave_out_clipped(t, y, lo, hi, fs, clip_range, label):
    """The clipped span of the decay ``y[lo:hi]`` (:func:`find_clipping`) and where the analysis resumes.

    A free decay is largest at its start, so clipping is there: the analysis
    resumes 1 ms (at least two samples) after the last clipped sample. Clipped
    samples beyond the first half of the window leave nothing clean to
    identify: refused, naming the record.
    """
    clip = find_clipping(y[lo:hi], clip_range)
    if clip is None:
        return None
    last = lo + clip["last"]
    rails = f"({clip['low']:.6g}, {clip['high']:.6g})"
    if clip["last"] >= 0.5 * (hi - lo):
        raise ParameterError(label, f"{clip['count']} samples clipped on the rails {rails} up to "
                                    f"t = {t[last]:.6g} s, past the first half of the decay: nothing unclipped to "
                                    "identify (record with a smaller excitation or a larger range, or set t_start)")
    resume = min(last + 1 + max(2, int(round(1e-3 * fs))), hi - 16)
    return {"count": clip["count"], "first_s": float(t[lo + clip["first"]]), "last_s": float(t[last]),
            "low": clip["low"], "high": clip["high"], "left_out_s": [float(t[lo]), float(t[resume])],
            "note": f"{clip['count']} samples on the rails {rails} from {t[lo + clip['first']]:.6g} to "
                    f"{t[last]:.6g} s left out", "resume": int(resume)}


def _identify_taps(t, y, windows, tb, *, label, **options):
    """A record of repeated taps: each decay identified apart (:func:`identify`), the modes combined."""
    from dataclasses import replace

    parts, starts, skipped = [], [], []
    for a, b in windows:
        try:
            parts.append(identify(t[a:b], y[a:b], label=f"{label} (tap at {t[a]:.6g} s)", find_start=False,
                                  taps=False, **options))
            starts.append(float(t[a]))
        except ParameterError as err:   # a decay too short or clipped throughout: said, not fatal
            skipped.append({"start_s": float(t[a]), "reason": str(err)})
    if not parts:
        raise ParameterError(label, f"none of its {len(windows)} taps could be identified: {skipped[0]['reason']}")
    modes, info = _combine_taps(parts, starts)
    info["skipped"] = skipped
    modes = _flag_interference(modes)
    length = min(p.segments["length_s"] if p.segments else p.window_s[1] - p.window_s[0] for p in parts)
    modes = _flag_close_pairs(modes, 1.0 / max(length, 1e-300))
    clips = [p.clipped for p in parts if p.clipped]
    clipped = None
    if clips:
        clipped = {"count": sum(c["count"] for c in clips), "first_s": clips[0]["first_s"],
                   "last_s": clips[-1]["last_s"], "low": min(c["low"] for c in clips),
                   "high": max(c["high"] for c in clips), "left_out_s": [c["left_out_s"] for c in clips],
                   "note": "; ".join(c["note"] for c in clips)}
    return replace(parts[0], modes=_flag_harmonics(modes), time_base=tb, window_s=(float(t[0]), float(t[-1])),
                   tap_s=starts[0], rejected=tuple(r for p in parts for r in p.rejected),
                   backbone=tuple({**b, "tap": i, "mode": None} for i, p in enumerate(parts) for b in p.backbone), clipped=clipped, taps=info)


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
