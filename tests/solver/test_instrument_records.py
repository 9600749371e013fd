"""Issue 23, item 1: records as lab and student instruments write them, through ``cablelink calibrate --json
--html``, against the FE model's frequencies that the generator (solver.synthetic.instrument_file) put in.

Also: missed samples filled without bias (against the complete record), drift and jitter apart (against the
clock the test made), the time unit refused with the rate each unit gives, the columns found by their header.
"""
from __future__ import annotations

import html
import json
import math

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.columns import read_text_table, time_header_unit
from cablelink.solver.identification import identify
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import INSTRUMENTS, drop_samples, free_decay, instrument_file, instrument_record
from cablelink.solver.timebase import fill_gaps, fit_time_base


@pytest.fixture(scope="module")
def info():
    """The FE model's first four modes of the paper's steel link without cables, at the tip."""
    return free_decay(Rig(cables=False), duration=1.0, fs=2000.0, zeta=[0.01, 0.008, 0.006, 0.005], rng=1,
                      max_modes=4)[2]


def _manifest(folder, file, keys=""):
    (folder / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
                                   f'file = "{file}"\ncables = false\n{keys}')
    return folder / "m.toml"


#: what the reading notes must say of each instrument's file
EXPECTED = {
    "pi_adxl357": {"time_column": "Time", "signal_column": "Z", "time_unit_from": "default (seconds)"},
    "arduino_adxl345": {"time_column": "micros", "signal_column": "ax", "time_unit": "us",
                        "time_unit_from": "header", "skipped_lines": 3},
    "arduino_headerless_micros": {"time_column": "column 0", "time_unit": "us", "time_unit_from": "time_unit",
                                  "skipped_lines": 3},
    "labview_strain_lvm": {"time_column": "column 0", "header_line": None},
    "labview_strain_lvm_named": {"time_column": "Time", "signal_column": "Strain", "header_line": 1},
    "adc_counts": {"time_column": "Time", "signal_column": "Quantisation level", "time_unit": "ms"},
    "bom_time_stamp": {"time_column": "Time Stamp", "delimiter": "semicolon"},
    "phyphox": {"time_column": "Time (s)", "signal_column": "Acceleration z (m/s^2)", "time_unit_from": "header"},
}


@pytest.mark.parametrize("kind", INSTRUMENTS)
def test_instrument_file_through_cablelink_calibrate(tmp_path, info, kind):
    made = instrument_file(kind, tmp_path, info, rng=5)
    m = _manifest(tmp_path, made["file"], made["keys"])
    assert main(["calibrate", str(m), "--effects", "none", "--json", str(tmp_path / "a.json"),
                 "--html", str(tmp_path / "a.html")]) == 0
    r = json.loads((tmp_path / "a.json").read_text())["records"][0]
    for key, value in EXPECTED[kind].items():
        assert r["reading"][key] == value, (key, r["reading"])
    ident = r["identification"]
    assert ident["quantity"] == made["quantity"]
    # every FE mode identified once, within 4 standard errors (a mode may be flagged as a harmonic of the first
    # when it lies near 3 f1, as mode 2 of this rig does: identification's rule, not the reading's)
    for ft in made["truth_hz"]:
        near = [x for x in ident["modes"] if abs(x["frequency_hz"] / ft - 1) < 0.01]
        assert len(near) == 1 and abs(near[0]["frequency_hz"] - ft) < 4 * near[0]["frequency_se_hz"], (ft, near)
    if kind == "pi_adxl357":
        gaps = r["reading"]["gaps"]
        assert gaps["count"] == made["gaps"] and gaps["longest_missing"] == 1
        assert abs(gaps["share_pct"] - 100 / 80) < 1e-9
        assert "signal_choice" in r["reading"]
    if kind == "phyphox":
        assert "Absolute acceleration (m/s^2) left out" in r["reading"]["signal_choice"]
    page = (tmp_path / "a.html").read_text()
    assert "What the records held" in page and f"signal column '{html.escape(r['reading']['signal_column'])}'" in page


def test_micros_read_as_seconds_is_refused_naming_time_unit(tmp_path, capsys, info):
    made = instrument_file("arduino_headerless_micros", tmp_path, info, rng=5)
    m = _manifest(tmp_path, made["file"], made["keys"].replace('time_unit = "us"\n', ""))
    assert main(["calibrate", str(m)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "m.toml:record[1].time_unit: arduino.csv: column 'column 0' read in s gives" in err[0]
    # the rate each unit gives (about 800 Hz in us, 0.0008 Hz in s; ns gives 0.8 MHz, under the 1 MHz bound too)
    assert "s gives 0.000799 Hz, ms gives 0.799 Hz, us gives 799 Hz, ns gives 7.99e+05 Hz" in err[0]
    assert err[0].endswith("(us or ns gives a plausible rate)")


def test_missed_samples_filled_leave_the_frequencies_of_the_complete_record(info):
    """One sample in 80 missed (the Pi's loop clock): the same modes as the complete record within their errors."""
    t, y, _ = instrument_record(info, duration=8.0, fs=1000.0, rng=7, quantity="acceleration")
    tg, yg, gone = drop_samples(t, y, len(t) // 80, rng=8)
    tf, yf, gaps, problem = fill_gaps(tg, yg)
    assert problem is None and gaps["count"] == len(gone) and gaps["longest_missing"] == 1
    assert np.allclose(tf, t, atol=1e-9 * t[-1])                       # the stamps restored exactly
    full, filled = identify(t, y, quantity="acceleration"), identify(tf, yf, quantity="acceleration")
    a, b = ([m.frequency_hz for m in x.structural] for x in (full, filled))
    se = [m.frequency_se_hz for m in full.structural]
    assert len(a) == len(b) == 4
    for fa, fb, s in zip(a, b, se):
        assert abs(fa - fb) < 2 * s, (fa, fb, s)


def test_a_long_gap_is_refused_with_its_line(tmp_path, info):
    t, y, _ = instrument_record(info, duration=4.0, fs=500.0, rng=7)
    keep = np.ones(t.size, bool)
    keep[700:705] = False
    lines = ["time_s,tip_m"] + [f"{a:.6f},{b:.6e}" for a, b in zip(t[keep], y[keep])]
    (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(ParameterError) as err:
        load_manifest(_manifest(tmp_path, "r.csv"))
    assert err.value.name == "r.csv:702" and "gap of 5 missed samples" in err.value.reason


def test_drift_and_jitter_reported_apart():
    """A clock whose step grows by 200 ppm over the record, its stamps with 0.7 % rms white jitter: drift
    200 ppm, step-to-step jitter 0.7 sqrt(2) = 0.99 %; the old single "jitter" mixed the two."""
    rng = np.random.default_rng(3)
    n, dt, ppm = 40000, 1e-3, 200.0
    i = np.arange(n)
    steps = dt * (1 + 1e-6 * ppm * i[1:] / (n - 1))
    t = np.concatenate([[0.0], np.cumsum(steps)]) + rng.normal(0, 0.007 * dt, n)
    tb = fit_time_base(t)
    # the x^2 coefficient on x = i/(n-1) has se r sqrt(180/n) for white jitter r; drift = 2e6 c2 / ((n-1) dt)
    se = 2e6 * 0.007 * dt * math.sqrt(180 / n) / ((n - 1) * dt)
    assert abs(tb.drift_ppm - ppm) < 4 * se, (tb.drift_ppm, se)
    assert abs(tb.step_rms_pct / (0.7 * math.sqrt(2)) - 1) < 0.02
    assert tb.jitter_max_s > 3 * 0.007 * dt                 # the distance to the grid holds the drift too


@pytest.mark.parametrize("name, expected", [("Time (s)", (True, "s")), ("t [ms]", (True, "ms")),
                                            ("time_us", (True, "us")), ("micros", (True, "us")),
                                            ("millis", (True, "ms")), ("Time Stamp", (True, None)),
                                            ("timestamp", (True, None)), ("t", (True, None)),
                                            ("Acceleration x (m/s^2)", (False, None)), ("tip_m", (False, None)),
                                            ("Quantisation level", (False, None))])
def test_time_headers(name, expected):
    assert time_header_unit(name) == expected


def test_delimiters_decimal_comma_and_serial_junk():
    text = "Initializing...\n# a comment\nzeit;signal\n" + "\n".join(f"{0.001 * k:.3f};{k % 7},5".replace(".", ",")
                                                                   for k in range(20))
    table = read_text_table(text, "x.txt")
    assert table.delimiter == ";" and table.decimal_comma and table.header == ["zeit", "signal"]
    assert table.skipped == [1] and table.column(1, "signal")[0][2] == 2.5
    tab = read_text_table("\ufeff1\t2\n2\t4\n3\t6\n", "y.txt")
    assert tab.delimiter == "\t" and tab.header is None and list(tab.column(1, "b")[0]) == [2, 4, 6]
    ws = read_text_table("a b\n1 2\n2 3\n3 4\n", "z.txt")
    assert ws.delimiter is None and ws.header == ["a", "b"]
