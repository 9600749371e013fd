"""Measurement manifests and record files (CONVENTIONS.md, "Measurement manifest").

A manifest is TOML: an optional ``scenario``, an optional ``[params]`` table
and ``[[record]]`` tables, each with a ``name``, ``cables`` and either a
``file`` (CSV with ``time_s`` and ``tip_m`` columns, Universal File
Format dataset 58, ``.uff``/``.unv``, or LabVIEW text ``.lvm``) or
``frequencies_hz``. A parameter's
value comes from ``[record.params]``, then ``[params]``, then the scenario;
without a scenario a parameter given nowhere is an error.

Extensions (optional, per record): ``frequencies_se_hz`` (standard errors of
``frequencies_hz``; default :data:`DEFAULT_LIST_SE_PCT` % of each value, the
accuracy of an FFT peak pick), ``damping_ratio`` (a list beside
``frequencies_hz``), ``material`` (steel, copper, aluminium: used only by the
``material_density`` effect; otherwise inferred from the paper's EI scaling).
A file record may also give ``quantity`` (``displacement`` [m], ``velocity``
[m/s] or ``acceleration`` [m/s^2] at the tip; default displacement),
``t_start`` / ``t_end`` [s] (the analysis window, inside the record; without
``t_start`` a quiet stretch before the tap is skipped by the identification),
``fmin`` / ``fmax`` [Hz] (the band searched, fmax at most Nyquist) and
``max_modes`` (1 to 40); :attr:`Record.identify_options` hands them to
:func:`solver.identification.identify`.

A time column need not be exactly uniform: the step is fitted by least
squares (:mod:`solver.timebase`; a column rounded to 1 us or a
microcontroller's jittered stamps are accepted and their jitter reported in
:attr:`Record.time_base`); a reversal, a repeated stamp, a gap or a stamp
more than a quarter step off the fitted grid is refused with its line.

Every problem is a :class:`ParameterError` whose ``name`` is the file, the
file and line (``steel.csv:17``) or the manifest key
(``manifest.toml:record[2].params.Ei``), and whose reason says what is wrong.

``load_manifest(path, confine=True)`` refuses record (and scenario) paths that
leave the manifest's folder: absolute paths, ``..`` and symbolic links out.
The REST API must call it that way on an upload unpacked into a temporary
folder.

Modules, one step of the reading each:

=============  ==========================================================================
``manifest``   :func:`load_manifest`, :func:`parse_manifest` and its steps, one per key group
``keys``       a record's parameters, reading keys, window, band, rails, frequency list
``record``     :class:`Record`, :class:`Manifest`, the quantities a record may measure
``reading``    :func:`read_record`: the format by suffix, the time axis, what was done
``clock``      the time unit, the sampling rate, gaps filled, the uniform step checked
``files``      opening a file, the limits, the suffixes, a cell as a number
``text``       delimited text by the rules of :mod:`solver.columns`
``lvm``        LabVIEW ``.lvm`` in steps: file header, segment header, names, samples, time
``uff``        Universal File dataset 58
=============  ==========================================================================
"""
from __future__ import annotations

from ..identification import QUANTITIES
from .clock import RATE_RANGE_HZ, check_rate
from .files import MAX_FILE_BYTES, MAX_SAMPLES, RECORD_COLUMNS, RECORD_SUFFIXES, TEXT_SUFFIXES, cell_number
from .lvm import LVM_END_OF_HEADER
from .manifest import load_manifest, parse_manifest
from .reading import read_csv_record, read_lvm_record, read_record, read_record_file, read_uff_record
from .record import DEFAULT_LIST_SE_PCT, MAX_MODES_LIMIT, RECORD_QUANTITIES, Manifest, Record, infer_material

__all__ = [
    "Record", "Manifest", "load_manifest", "parse_manifest", "read_csv_record", "read_uff_record",
    "read_record_file", "read_lvm_record", "QUANTITIES", "DEFAULT_LIST_SE_PCT", "MAX_SAMPLES", "RECORD_SUFFIXES",
    "read_record", "check_rate", "RECORD_QUANTITIES", "RATE_RANGE_HZ",
    # used by the calibration, the synthetic records and the API, and named by the docs
    "RECORD_COLUMNS", "TEXT_SUFFIXES", "MAX_FILE_BYTES", "MAX_MODES_LIMIT", "LVM_END_OF_HEADER", "cell_number",
    "infer_material",
]
