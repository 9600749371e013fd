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
   edge with a damping ratio above :data:`EDGE_MAX_ZETA` are rejected. A
   *short-lived* component (decay time below :data:`SHORT_LIVED_FRACTION` of
   the window: a hit's transient fitted as a broad damped sinusoid looks like
   one) is refitted one decay time later, the others held; it is rejected
   unless it is found again there with its frequency, damping and ``1/e`` of
   its amplitude (:mod:`.transients`). Every drop is listed in ``rejected``.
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

Where each part lives: :mod:`.pipeline` (:func:`identify` and its steps, in
the order above), :mod:`.artefacts` (0: the tap, clipping, repeated taps),
:mod:`.spectrum` (0: the band, decimation; spectral and residual peaks),
:mod:`.pencil` (1), :mod:`.varpro` (2), :mod:`.model` (the model, 4),
:mod:`.significance` and :mod:`.transients` (3), :mod:`.segments` (5), :mod:`.flags` (6, 7 and close
pairs), :mod:`.results` (what is returned), :mod:`.references` (the FFT peak
and the Cramer-Rao bound), :mod:`.constants` (every threshold, once).
"""
from __future__ import annotations

# every name of the former single module, private ones too, stays importable from here
from .constants import (  # noqa: F401
    BACKBONE_T, BAND_PEAK_FACTOR, CLIP_PEAKS, CLIP_RUN, CLOSE_BANDWIDTHS, DECIMATE_FS_OVER_FMAX,
    EDGE_FRACTION, EDGE_MAX_ZETA, HANKEL_COLUMNS, LOW_ORDER, MAINS_TOL_HZ, MAINS_ZETA, MAX_FIT_SAMPLES,
    MAX_IDENT_SAMPLES, MAX_NFEV, MAX_SEGMENTS, MAX_ZETA, MIN_AMPLITUDE_SNR, ORDER_FACTOR, PEAK_FALSE_ALARM,
    QUANTITIES, SEGMENT_CYCLES, SEGMENT_SAMPLES, SHORT_LIVED_FRACTION, STABLE_RUN, STEP_SE_FRACTION,
    TAP_BLOCK_PERIODS, TAP_MIN_LEVEL,
    TAP_QUIET, TAP_QUIET_BLOCKS, TAP_RISE, TRANSIENT_T, UNDAMPED_ZETA,
)
from .results import (  # noqa: F401
    Identification, Mode,
)
from .model import (  # noqa: F401
    damped_sinusoids, _jacobian, _linear_amplitudes, _modes_from, _to_displacement, _unpack,
)
from .varpro import (  # noqa: F401
    fit_damped_sinusoids, _SeparableModel, _orthonormal_columns, _pole_powers, _upper_solve,
)
from .pencil import (  # noqa: F401
    matrix_pencil, _hankel_gram, _hankel_svd, _low_order_poles, _poles_of,
)
from .spectrum import (  # noqa: F401
    band_of_interest, spectral_peaks, _decimate, _dominant_frequency, _missed_peaks, _near_components, _residual_peaks,
    _spectrum, _uncovered,
)
from .significance import (  # noqa: F401
    _fit_with_drops, _reject_band_edge,
)
from .segments import (  # noqa: F401
    _backbone, _damping_moves_with_amplitude, _fit_segment, _groups, _kept_modes, _merged_mode,
    _modes_from_segments, _record_segment, _segment_analysis,
)
from .transients import (  # noqa: F401
    _disagreement, _later_fit, _reject_transients,
)
from .flags import (  # noqa: F401
    _flag_close_pairs, _flag_harmonics, _flag_interference, _mains,
)
from .artefacts import (  # noqa: F401
    find_clipping, find_tap, find_taps, _combine_taps, _leave_out_clipped,
)
from .references import (  # noqa: F401
    crb_damped_sinusoids, fft_peak,
)
from .pipeline import (  # noqa: F401
    identify, _identify_taps,
)

__all__ = ["Mode", "Identification", "identify", "matrix_pencil", "fit_damped_sinusoids", "crb_damped_sinusoids",
           "fft_peak", "damped_sinusoids", "find_tap", "band_of_interest", "QUANTITIES", "find_taps",
           "find_clipping"]
