"""Issue 25, the pages in headless Chromium: a class's own measurement on the calibration page without a manifest,
the quick start with the running server's ports, the class walkthrough rendered, the charts labelled.

The measurement is made here (tests/server/phone_ruler.py): a ruler with a 20 g phone on its tip, the phone's
acceleration as phyphox exports it, at the classical clamped-free-with-tip-mass frequencies; the page is
given the record alone, the rig picked from its form, and what it shows is compared with those frequencies.
"""
from __future__ import annotations

import re

import pytest
from browser_support import Page

from cablelink.solver import records
from cablelink.solver.calibration import calibrate_manifest
from phone_ruler import (EI, FORM_PARAMS, L, PHONE_KG, RHO, SCENARIO, canonical_csv, phyphox_csv, tap_acceleration,
                         tip_mass_frequencies)

#: until the reader takes a record's columns (time_column, signal_column: the engineer "records"), the phone's
#: record is written in the project's own columns (time_s, tip_m) and only the quantity is picked on the page
READER_TAKES_COLUMNS = "time_column" in getattr(records, "_RECORD_KEYS", ())

pytestmark = pytest.mark.browser


def _fill_rig(page):
    page.wait_for_selector("body[data-scenarios='1']", timeout=20000)
    page.select_option("#rig-scenario", SCENARIO)
    page.select_option("#rig-material", "steel")
    page.fill("#rig-L", str(FORM_PARAMS["L"]))
    page.fill("#rig-mp", str(FORM_PARAMS["mp"]))
    page.fill("#rig-Jp", str(FORM_PARAMS["Jp"]))
    page.select_option("#rig-cables", "false")


def test_a_phones_record_alone_is_calibrated_with_the_rig_from_the_form(servers, browser, tmp_path):
    truth = tip_mass_frequencies(EI, RHO, L, PHONE_KG, 3)
    t, a = tap_acceleration(truth)
    record = tmp_path / "Raw Data.csv"                   # as phyphox names its export
    record.write_text(phyphox_csv(t, a) if READER_TAKES_COLUMNS else canonical_csv(t, a))
    time_name, signal_name = ("Time (s)", "Acceleration y (m/s^2)") if READER_TAKES_COLUMNS else ("time_s", "tip_m")
    pg = Page(browser, servers["http"] + "/calibrate.html")
    page = pg.page
    page.set_input_files("#record-file", str(record))
    page.wait_for_selector("body[data-preview='1']", timeout=10000)
    # the preview shows the file's first lines; the columns and units guessed from its header
    assert page.inner_text("#preview").splitlines()[0] == record.read_text().splitlines()[0]
    assert page.eval_on_selector("#time-column", "s => s.value") == time_name
    assert page.eval_on_selector("#time-unit", "s => s.value") == "s"
    if READER_TAKES_COLUMNS:
        assert page.eval_on_selector("#quantity", "s => s.value") == "acceleration"
    page.select_option("#quantity", "acceleration")
    page.select_option("#signal-column", signal_name)       # across the ruler
    _fill_rig(page)
    page.click("#run-record")
    page.wait_for_selector("body[data-ready='1'], body[data-ready='error']", timeout=120000, state="attached")
    assert page.inner_text("#message") == "", page.inner_text("#message")

    # the verdict: the declared rig (the classical beam) explains the record
    headline = page.inner_text("#headline")
    assert headline.startswith("explained") and page.get_attribute("#headline", "data-explained") == "1", headline
    # the identified fundamental, at the classical frequency within its standard error
    f1 = float(page.inner_text("#fundamental-hz"))
    se = float(re.search(r"\u00b1 ([0-9.eE+-]+) Hz", page.inner_text("#fundamental")).group(1))
    assert abs(f1 - truth[0]) < 3 * se + 1e-4 * truth[0], (f1, truth[0], se)
    # the modes drawn over the model's frequencies: the model's are the classical ones
    traces = page.evaluate("() => document.getElementById('modes-plot').data.map(t => [t.name, t.x])")
    model_x = [x for x in traces[0][1] if x is not None][::2]
    assert model_x[:2] == pytest.approx(truth[:2], rel=1e-6)
    assert f"{traces[1][1][0]:.4f}" == page.inner_text("#fundamental-hz")        # the same mode, as printed
    # "what to measure next" comes right after the verdict
    order = page.evaluate("() => Array.from(document.body.children).map(e => e.id)")
    assert order.index("next") == order.index("headline") + 1

    # the manifest it used, offered for download: the CLI's calibration of it beside the record says the same
    manifest = page.evaluate("async () => await (await fetch(document.getElementById('manifest-download').href)).text()")
    assert page.get_attribute("#manifest-download", "download") == "manifest.toml"
    assert 'quantity = "acceleration"' in manifest and 'file = "Raw_Data.csv"' in manifest
    (tmp_path / "manifest.toml").write_text(manifest)
    (tmp_path / "Raw_Data.csv").write_bytes(record.read_bytes())
    assert calibrate_manifest(str(tmp_path / "manifest.toml"))["headline"] == headline
    assert pg.errors == [], pg.errors
