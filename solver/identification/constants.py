"""The identification's thresholds and sizes, each defined once (the steps import them from here)."""
from __future__ import annotations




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
#: Levenberg-Marquardt stops when a step would move the estimate by less than this fraction of its standard
#: error: its relative cost reduction k^2/N (k standard errors, N samples) is below ftol = STEP_SE_FRACTION^2/N
STEP_SE_FRACTION = 1e-3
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
#: a component whose decay time 1/sigma is below this fraction of the fitted window is short-lived: gone (below
#: 1e-4 of its start, 9 decay times) within the window's first tenth, where a hit's contact and the sensor's
#: transient are; the segments cannot test it (it is gone before the second): it is refitted one decay time
#: later (:mod:`.transients`). Longer-lived components are tested by the segments and the stabilisation.
SHORT_LIVED_FRACTION = 0.011
#: ... and ringing fewer than this many periods in one decay time (zeta above 1/(2 pi x 5) = 3.2 %): a hit's
#: transient fitted as a damped sinusoid is broad (the shared real record's: 1.4-2.7 periods, zeta 6-12 %); a
#: lightly damped mode rings many periods whatever the record's length (a 60 Hz mode with zeta 1.5 % in a 30 s
#: record: 10.6 periods, 177 ms, below the fraction above) and is left to the segments and the stabilisation
SHORT_LIVED_PERIODS = 5.0
#: ... and kept as a mode when the later fit agrees with its decay within this many combined standard errors
TRANSIENT_T = 3.0
#: bands fitted apart: the low band's components keep at least this gain through its decimation filter, the
#: high band's at most BAND_STOP_GAIN (so they leave the low band's record below 1e-3 of their amplitude)
BAND_PASS_GAIN = 0.5
BAND_STOP_GAIN = 1e-3
