"""Records as instruments write them, through `cablelink calibrate`, `POST /api/calibrate` and the HTML
report: broken clocks and bad keys refused in one line (exit 2, 422), each condition of the issue end to end.

Moved from tests/solver/test_records.py (they test the command line, the API and the report); the modal
truth ``info``, ``record`` and ``_manifest`` are that file's, copied while both files are being edited.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from logger_records import FS, modal_truth, record

from cablelink.server.cli import main
from cablelink.solver.calibration import measured_records
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import nonlinear_decay, write_csv, write_lvm


@pytest.fixture(scope="module")
def info():
    """Modal truth of the steel link without cables (tests/logger_records.py)."""
    return modal_truth()


def _manifest(folder, file, extra=""):
    (folder / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
                                   f'file = "{file}"\ncables = false\n{extra}')
    return folder / "m.toml"


def _broken_csv(tmp_path, info, how):
    t, y, _ = record(info, duration=6.0)
    write_csv(tmp_path / "r.csv", t, y)
    lines = (tmp_path / "r.csv").read_text().splitlines()
    if how == "gap":
        del lines[300:305]                                 # five lost samples: file line 301 now follows 299
    elif how == "reversal":
        lines[300], lines[301] = lines[301], lines[300]
    elif how == "repeat":
        lines[301] = lines[300].split(",")[0] + "," + lines[301].split(",", 1)[1]
    (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
    return _manifest(tmp_path, "r.csv")


@pytest.mark.parametrize("how, message", [("gap", "r.csv:301: time_s has a gap of 5 missed samples"),
                                          ("reversal", "r.csv:302: time_s is not increasing"),
                                          ("repeat", "r.csv:302: time_s is not increasing")])
def test_real_gaps_and_reversals_are_refused(tmp_path, capsys, info, how, message):
    m = _broken_csv(tmp_path, info, how)
    assert main(["calibrate", str(m)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_calibrate_an_accelerometer_lvm_with_hum(tmp_path, capsys, info):
    t, y, truth = record(info, quantity="acceleration", hum=[(50.0, 2e-3, 0.3)])
    write_lvm(tmp_path / "r.lvm", t, y)
    m = _manifest(tmp_path, "r.lvm", 'quantity = "acceleration"\nfmax = 60.0\n')
    assert main(["calibrate", str(m), "--effects", "none", "--json", "-"]) == 0
    answer = json.loads(capsys.readouterr().out)
    r = answer["records"][0]
    ident = r["identification"]
    assert ident["quantity"] == "acceleration" and ident["band_hz"] == [0.0, 60.0]
    assert [round(f) for f in ident["interference_hz"]] == [50]
    assert all(abs(f - 50) > 1 for f in r["measured_hz"])
    assert len(r["measured_hz"]) == 4
    for f, ft in zip(sorted(r["measured_hz"]), truth["frequencies_hz"]):
        assert abs(f / ft - 1) < 1e-3


# ------------------------------------------------------------------ bad input: one line, exit 2 / 422


BAD = [
    ("time unit", "m.toml:record[1].time_unit: must be one of s, ms, us, ns, got 'sec'"),
    ("no such column", "m.toml:record[1].signal_column: r.csv has no column 'accel' (columns 0: time_s, 1: tip_m, "
                       "2: laser_status); set signal_column to one of them or a 0-based index"),
    ("time not numbers", "m.toml:record[1].time_column: column 'laser_status' of r.csv is not numbers"),
    ("quantity", "m.toml:record[1].quantity: must be one of displacement, velocity, acceleration, strain, got "
                 "'accel'"),
    ("window outside", "m.toml:record[1].t_end: 30 s is outside the record"),
    ("start outside", "m.toml:record[1].t_start: -1 s is outside the record"),
    ("fmax above nyquist", "m.toml:record[1].fmax: must be above 0 and at most the Nyquist frequency"),
    ("max_modes", "m.toml:record[1].max_modes: must be an integer from 1 to 40, got 0"),
    ("key on a list record", "m.toml:record[1].quantity: applies to a record file only"),
]


def _bad(tmp_path, info, case):
    t, y, _ = record(info, duration=6.0)
    write_csv(tmp_path / "r.csv", t, y)
    extra = {"time unit": 'time_unit = "sec"\n', "no such column": 'signal_column = "accel"\n',
             "time not numbers": 'time_column = "laser_status"\n', "quantity": 'quantity = "accel"\n', "window outside": "t_end = 30.0\n", "start outside": "t_start = -1.0\n",
             "fmax above nyquist": "fmax = 1000.0\n", "max_modes": "max_modes = 0\n"}.get(case)
    if extra is not None:
        return _manifest(tmp_path, "r.csv", extra)
    (tmp_path / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
                                     'frequencies_hz = [1.0, 3.1]\nquantity = "velocity"\ncables = false\n')
    return tmp_path / "m.toml"


@pytest.mark.parametrize("case, message", BAD, ids=[c for c, _ in BAD])
def test_bad_records_exit_2_with_one_line(tmp_path, capsys, info, case, message):
    m = _bad(tmp_path, info, case)
    assert main(["calibrate", str(m)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0], err


@pytest.mark.parametrize("case, message", BAD[:5], ids=[c for c, _ in BAD[:5]])
def test_bad_records_over_the_api_are_422(tmp_path, info, case, message):
    from fastapi.testclient import TestClient

    from cablelink.server.app import create_app

    m = _bad(tmp_path, info, case)
    files = [("manifest", (m.name, m.read_bytes()))]
    files += [("records", (p.name, p.read_bytes())) for p in sorted(tmp_path.iterdir()) if p.is_file() and p != m]
    with TestClient(create_app(viser_port=None)) as client:
        r = client.post("/api/calibrate", files=files, data={"effects": "none"})
    assert r.status_code == 422, r.text
    assert message in json.dumps(r.json()["detail"]), r.text


def test_report_has_each_records_stabilisation_diagram(tmp_path, info):
    from cablelink.server.reports.calibration import calibration_html
    from cablelink.solver.calibration import calibrate

    t, y, _ = record(info, hum=[(50.0, 2e-5, 0.3)])
    write_csv(tmp_path / "r.csv", t, y)
    recs = measured_records(load_manifest(_manifest(tmp_path, "r.csv")))
    answer = calibrate(recs, "none")
    page = calibration_html(answer, recs)
    assert page.count("stabilisation diagram (matrix pencil)") == 1
    assert "stabilisation diagram" not in calibration_html(answer)      # no records, no diagram


CONDITIONS = {
    "time rounded to 1 us": {"time_resolution_s": 1e-6},
    "jittered stamps": {"jitter_pct": 2.0, "time_resolution_s": 1e-6},
    "acceleration": {"quantity": "acceleration"},
    "mains hum 50 and 60 Hz": {"hum": [(50.0, 2e-5, 0.3), (60.0, 2e-5, 1.0)]},
    "starts before the tap": {"pre_tap_s": 2.0, "duration": 14.0},
    "torsion mode at 192 Hz": {"extra_modes": [(192.0, 0.003, 1e-4)]},
}


def _json_structural(ident):
    return [m for m in ident["modes"] if m["interference"] is None and m["harmonic_of"] is None]


@pytest.mark.parametrize("name", CONDITIONS)
def test_condition_through_cablelink_calibrate(tmp_path, capsys, info, name):
    kw = CONDITIONS[name]
    t, y, truth = record(info, **kw)
    write_csv(tmp_path / "r.csv", t, y)
    write_csv(tmp_path / "clean.csv", *record(info)[:2])
    q = f'quantity = "{kw["quantity"]}"\n' if "quantity" in kw else ""
    (tmp_path / "m.toml").write_text(
        'scenario = "tang2021-steel"\n'
        f'[[record]]\nname = "r"\nfile = "r.csv"\ncables = false\n{q}'
        '[[record]]\nname = "clean"\nfile = "clean.csv"\ncables = false\n')
    assert main(["calibrate", str(tmp_path / "m.toml"), "--effects", "none", "--json", "-"]) == 0
    answer = json.loads(capsys.readouterr().out)
    r, clean = (next(x["identification"] for x in answer["records"] if x["name"] == n) for n in ("r", "clean"))
    found, found0 = _json_structural(r), _json_structural(clean)
    # the right modes: every FE mode once, within 4 standard errors
    for ft in truth["frequencies_hz"][:4]:
        near = [m for m in found if abs(m["frequency_hz"] / ft - 1) < 0.01]
        assert len(near) == 1 and abs(near[0]["frequency_hz"] - ft) < 4 * near[0]["frequency_se_hz"], (ft, near)
        # unchanged against the clean record within the uncertainties
        m0 = next(m for m in found0 if abs(m["frequency_hz"] / ft - 1) < 0.01)
        assert abs(near[0]["frequency_hz"] - m0["frequency_hz"]) < 4 * math.hypot(near[0]["frequency_se_hz"],
                                                                                  m0["frequency_se_hz"])
    assert sorted(round(f) for f in r["interference_hz"]) == [round(h[0]) for h in kw.get("hum", [])]
    assert len(found) == 4 + len(kw.get("extra_modes", []))
    for fe, _, _ in kw.get("extra_modes", []):
        assert any(abs(m["frequency_hz"] - fe) < 0.05 for m in found)
    if "pre_tap_s" in kw:
        assert 2.0 <= r["tap_s"] < 2.3
    if "jitter_pct" in kw:
        assert abs(r["time_base"]["jitter_rms_pct"] / kw["jitter_pct"] - 1) < 0.1


def test_softening_rig_through_cablelink_calibrate(tmp_path, capsys):
    """An accelerometer on a rig whose fundamental softens by 0.4 %, 25 s at 1651.6 Hz, printed to 1 us,
    with 50 and 150 Hz hum and a 192 Hz mode: the issue's record, made with a known truth."""
    t, y, truth = nonlinear_decay(6.62, 0.004, shift_pct=-0.4, duration=25.0, fs=FS, quantity="acceleration",
                                  higher_modes=((41.3, 0.006, 1e-4), (115.7, 0.004, 3e-5), (192.0, 0.003, 2e-5)),
                                  rng=3, snr_db=35.0)
    y = y + 0.02 * np.cos(2 * math.pi * 50 * t + 0.3) + 0.01 * np.cos(2 * math.pi * 150 * t)
    write_csv(tmp_path / "r.csv", t, y)
    _manifest(tmp_path, "r.csv", 'quantity = "acceleration"\n')
    assert main(["calibrate", str(tmp_path / "m.toml"), "--effects", "none", "--json", "-"]) == 0
    ident = json.loads(capsys.readouterr().out)["records"][0]["identification"]
    found = _json_structural(ident)
    assert [round(m["frequency_hz"], 1) for m in found] == [6.6, 41.3, 115.7, 192.0]
    f1 = found[0]
    assert f1["amplitude_dependent"] and abs(f1["frequency_hz"] - truth["f0_hz"]) < 2 * f1["frequency_se_hz"]
    assert f1["frequency_se_hz"] > 1e-3                      # not the constant-frequency fit's 1e-5 Hz
    for m, ft in zip(found[1:], (41.3, 115.7, 192.0)):
        assert abs(m["frequency_hz"] - ft) < 4 * m["frequency_se_hz"]
    assert sorted(round(f) for f in ident["interference_hz"]) == [50, 150]
