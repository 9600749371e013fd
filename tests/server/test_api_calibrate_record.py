"""Issue 25: POST /api/calibrate/record, a record file alone with the rig and its columns from a form.

The record is a phone's on a ruler (tests/server/phone_ruler.py: the classical clamped-free beam with a tip
mass, solved there); the answer's model frequencies, its identified fundamental and its verdict are compared
with that beam, and the manifest it answers with is calibrated again by the command line.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import pytest

from cablelink.server.api.calibrate_record import record_keys, record_manifest, safe_record_name
from cablelink.solver.parameters import Rig
from phone_ruler import (ADXL345_SCALE, EI, FORM_PARAMS, L, PHONE_KG, RHO, SCENARIO, arduino_log, phyphox_csv,
                         tap_acceleration, tip_mass_frequencies)


@pytest.fixture(scope="module")
def phone():
    truth = tip_mass_frequencies(EI, RHO, L, PHONE_KG, 4)
    t, a = tap_acceleration(truth)
    columns = {"time_column": "Time (s)", "signal_column": "Acceleration y (m/s^2)"}
    return truth, phyphox_csv(t, a).encode(), columns


@pytest.fixture(scope="module")
def experiment(client):
    """The paper's experiment calibrated through POST /api/calibrate, once for the tests that read its answer."""
    from cablelink.solver.scenario import scenario_dir
    manifest = scenario_dir() / "tang2021-experiment.toml"
    r = client.post("/api/calibrate", files={"manifest": (manifest.name, manifest.read_bytes())})
    assert r.status_code == 200, r.text
    return r.json()


def _post(client, data: bytes, name="Raw Data.csv", **form):
    fields = {"scenario": SCENARIO, "params": json.dumps(FORM_PARAMS), "quantity": "acceleration", **form}
    return client.post("/api/calibrate/record", files={"record": (name, data)}, data=fields)


def test_a_phones_record_on_a_ruler_is_explained_by_the_classical_beam(client, phone, tmp_path):
    truth, data, columns = phone
    r = _post(client, data, **columns)
    assert r.status_code == 200, r.text
    a = r.json()
    assert a["model_frequencies_hz"][:4] == pytest.approx(truth, rel=1e-6)
    assert a["explained"] is True and a["headline"].startswith("explained"), a["headline"]
    rec = a["records"][0]
    for f, se, true in zip(rec["measured_hz"], rec["frequency_se_hz"], truth):
        assert abs(f - true) < 3 * se + 1e-4 * true, (f, se, true)
    # the manifest it used: the scenario, what the form changed, the record with its keys
    m = tomllib.loads(a["manifest_toml"])
    assert m["scenario"] == SCENARIO and m["params"] == {"L": L, "mp": PHONE_KG, "Jp": 0.0}
    (entry,) = m["record"]
    assert entry == {"name": "Raw_Data", "file": "Raw_Data.csv", "cables": False, "quantity": "acceleration", **columns}
    assert a["record_file"] == "Raw_Data.csv"
    # beside the record, the command line's calibration of it answers the same
    (tmp_path / "manifest.toml").write_text(a["manifest_toml"])
    (tmp_path / a["record_file"]).write_bytes(data)
    done = subprocess.run([sys.executable, "-m", "cablelink.server.cli", "calibrate", str(tmp_path / "manifest.toml"),
                           "--json", "-"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)
    assert cli["headline"] == a["headline"] and cli["records"][0]["measured_hz"] == rec["measured_hz"]


def test_an_arduinos_serial_log_as_it_is(client):
    """A banner line, then millis() and an ADXL345's counts, tab-separated, no header: the columns by index, the
    time in ms, the counts scaled to m/s^2 on the form; the same classical beam explains it."""
    truth = tip_mass_frequencies(EI, RHO, L, PHONE_KG, 2)
    r = _post(client, arduino_log(truth).encode(), name="serial.txt", time_column="0", signal_column="1",
              time_unit="ms", signal_scale=repr(ADXL345_SCALE))
    assert r.status_code == 200, r.text
    a = r.json()
    assert a["explained"] is True, a["headline"]
    rec = a["records"][0]
    for f, se, true in zip(rec["measured_hz"], rec["frequency_se_hz"], truth):
        assert abs(f - true) < 3 * se + 1e-4 * true, (f, se, true)
    entry = tomllib.loads(a["manifest_toml"])["record"][0]
    assert (entry["time_column"], entry["signal_column"], entry["time_unit"]) == (0, 1, "ms")
    assert entry["signal_scale"] == ADXL345_SCALE and entry["file"] == "serial.txt"


def test_the_manifest_holds_only_the_keys_that_are_not_the_readers_defaults():
    assert record_keys() == {}
    assert record_keys("time_s", "tip_m", "s", "1", "displacement") == {}
    keys = record_keys("0", "Acceleration y (m/s^2)", "ms", "9.80665", "strain")
    assert keys == {"time_column": 0, "signal_column": "Acceleration y (m/s^2)", "time_unit": "ms",
                    "signal_scale": 9.80665, "quantity": "strain"}
    text = record_manifest("tang2021-steel", Rig(cables=False), {"L": 0.3}, "log.csv", keys)
    entry = tomllib.loads(text)["record"][0]
    assert {k: entry[k] for k in keys} == keys and entry["cables"] is False
    assert tomllib.loads(record_manifest(None, Rig(), {}, "a.csv", {}))["record"][0] == {
        "name": "a", "file": "a.csv", "cables": True}
    assert safe_record_name("Raw Data.csv") == "Raw_Data.csv"
    assert safe_record_name("../../etc/passwd") == "passwd" and safe_record_name("..") == "record"
    assert safe_record_name("manifest.toml") != "manifest.toml"


@pytest.mark.parametrize("form, field", [
    ({"params": '{"k": -1}'}, "k"),
    ({"params": '{"L": 0.3, "wood": 1}'}, "wood"),
    ({"params": "not json"}, "params"),
    ({"scenario": "../etc"}, "scenario"),
    ({"scenario": "nope"}, "scenario"),
    ({"signal_scale": "abc"}, "signal_scale"),
    ({"signal_scale": "0"}, "signal_scale"),
    ({"quantity": "wood"}, "quantity"),
    ({"time_unit": "fortnight"}, "time_unit"),
    ({"effects": "nonsense!"}, "effects"),
])
def test_a_bad_form_value_is_a_422_naming_its_field(client, phone, form, field):
    _, data, columns = phone
    r = _post(client, data, **{**columns, **form})
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["field"] == field, r.json()


def test_an_empty_or_unreadable_record_is_a_422(client):
    assert _post(client, b"  \n").json()["detail"][0]["field"] == "record"
    r = _post(client, b"time_s,tip_m\n0,1\n", name="x.csv")        # two samples: nothing to identify
    assert r.status_code == 422 and r.json()["detail"][0]["field"], r.text


def _emoji(text: str) -> list[str]:
    """Characters a page cannot show without an emoji font: symbols and pictographs (U+2300-U+2BFF,
    U+1F000 and up) and the emoji presentation selector U+FE0F."""
    return sorted({c for c in text if 0x2300 <= ord(c) <= 0x2BFF or ord(c) >= 0x1F000 or ord(c) == 0xFE0F})


def test_the_reports_put_what_to_measure_next_right_after_the_verdict_and_need_no_emoji_font(client, experiment):
    """The paper's experiment (not explained; six measurements that would tell the candidates apart): in the
    CLI's text and the HTML report, "what to measure next" follows the headline, before the records' table."""
    from cablelink.server.commands.calibrate import format_answer
    from cablelink.server.reports.calibration import calibration_html
    answer = experiment
    assert answer["measure_next"]
    text = format_answer(answer).splitlines()
    head = text.index(answer["headline"])
    assert text[head + 1] == "" and text[head + 2].startswith("what to measure next")
    assert text[head + 3].strip().startswith(answer["measure_next"][0]["what"])
    table_header = next(i for i, line in enumerate(text) if line.lstrip().startswith("record "))
    assert head < table_header and all(head < i < table_header for i in range(head + 2, head + 3 + len(answer["measure_next"])))
    page = calibration_html(answer)
    assert page.index('id="headline"') < page.index("What to measure next") < page.index("<table id='records'")
    assert _emoji(page) == []
    for name in ("/", "/calibrate.html", "/sweep.html", "/doc/classroom.html", "/doc/conventions.html"):
        assert _emoji(client.get(name).text) == [], name


def test_a_profile_flat_within_the_noise_is_marked_flat(experiment):
    """The experiment's point mass: chi2 over the stations varies by 2.5 (chi2 about 5236 for 6 components),
    far below what tells two stations apart (s^2 chi2_1(0.99), s^2 = chi2/dof): flat, no minimum."""
    from cablelink.solver.calibration.located import profile_is_flat, station_noise
    pm = next(c for c in experiment["candidates"] if c["effect"] == "point_mass")
    assert pm["profile"]["flat"] is True
    # the rule itself: a dip deeper than the noise is a minimum, a shallower one is not
    assert station_noise(1.0) == pytest.approx(6.634897, rel=1e-6)          # chi2(1) at 99 %
    assert profile_is_flat([10.0, 9.0, 10.0, 12.0], 1.0) and not profile_is_flat([20.0, 9.0, 20.0], 1.0)
    assert profile_is_flat([20.0, 9.0, 20.0], 2.0) and profile_is_flat([None, 5.0, float("inf")], 1.0)
