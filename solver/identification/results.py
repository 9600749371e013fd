"""What an identification returns: :class:`Mode` (one component) and :class:`Identification` (the record's)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..timebase import TimeBase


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
