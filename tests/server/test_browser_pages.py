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

from cablelink.solver.calibration import calibrate_manifest
from phone_ruler import EI, FORM_PARAMS, L, PHONE_KG, RHO, SCENARIO, phyphox_csv, tap_acceleration, tip_mass_frequencies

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
    record.write_text(phyphox_csv(t, a))
    pg = Page(browser, servers["http"] + "/calibrate.html")
    page = pg.page
    page.set_input_files("#record-file", str(record))
    page.wait_for_selector("body[data-preview='1']", timeout=10000)
    # the preview shows the file's first lines; the columns and units guessed from its header
    assert page.inner_text("#preview").splitlines()[0] == record.read_text().splitlines()[0]
    assert page.eval_on_selector("#time-column", "s => s.value") == "Time (s)"
    assert page.eval_on_selector("#time-unit", "s => s.value") == "s"
    assert page.eval_on_selector("#quantity", "s => s.value") == "acceleration"
    page.select_option("#signal-column", "Acceleration y (m/s^2)")       # across the ruler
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


def test_the_quick_start_shows_the_running_servers_ports(servers, browser):
    """The servers run on free ports (never 8000/8080): the index page's quick start says which."""
    http, viser = servers["http"], servers["viser"]
    assert not http.endswith((":8000", ":8080")) and not viser.endswith((":8000", ":8080"))
    pg = Page(browser, http + "/")
    pg.page.wait_for_function("() => document.getElementById('viser-base').textContent.startsWith('http')",
                              timeout=20000)
    quick = pg.page.inner_text("#quick-start")
    assert f"curl -s {http}/api/frequencies" in quick and f"'{http}/api/frequencies?scenario=tang2021-steel" in quick
    assert pg.page.inner_text("#viser-base") == viser + "/"
    assert "8000" not in pg.page.inner_text("body") and "8080" not in pg.page.inner_text("body")
    assert pg.errors == [], pg.errors


def test_the_class_walkthrough_opens_as_a_page(servers, browser):
    pg = Page(browser, servers["http"] + "/")
    pg.page.click("text=A 10-minute class with it")
    pg.page.wait_for_load_state("load")
    assert pg.page.url.endswith("/doc/classroom.html")
    assert pg.page.inner_text("h1") == "A 10-minute class with the 3D explorer"
    assert pg.page.locator("h2").count() >= 2 and pg.page.locator("ol li").count() >= 3
    body = pg.page.inner_text("body")
    assert "## " not in body and "**" not in body                 # no Markdown left raw
    # a hint's link lands on its section of the conventions
    pg.page.goto(servers["http"] + "/doc/conventions.html#hints-and-refusals")
    assert pg.page.locator("#hints-and-refusals").inner_text() == "Hints and refusals"
    assert pg.errors == [], pg.errors


def test_the_experiments_charts_label_every_candidate_and_mark_no_minimum_on_a_flat_profile(servers, browser):
    """The paper's experiment (scenarios/tang2021-experiment.toml): the BIC chart names every candidate, the
    lowest BIC marked; the point mass's chi2 profile varies by less than the noise (the data do not locate a
    mass), so no "minimum" star is drawn on it (the scan's first station, s = 0, is only a plateau's start)."""
    import httpx

    from cablelink.solver.scenario import scenario_dir
    manifest = scenario_dir() / "tang2021-experiment.toml"
    api = httpx.post(servers["http"] + "/api/calibrate", files={"manifest": (manifest.name, manifest.read_bytes())},
                     timeout=120).json()
    pg = Page(browser, servers["http"] + "/calibrate.html")
    pg.page.set_input_files("#manifest", str(manifest))
    pg.page.click("#run")
    pg.page.wait_for_selector("body[data-ready='1']", timeout=120000, state="attached")
    scored = [c for c in api["candidates"] if c["score"] is not None]
    best = min(scored, key=lambda c: c["score"])["effect"]
    bic = pg.page.evaluate("() => { const d = document.getElementById('bic-plot'); "
                           "return {x: d.data[0].x, ticks: d.layout.xaxis.ticktext, colors: d.data[0].marker.color}; }")
    assert bic["ticks"] == bic["x"] and len(bic["x"]) == len(scored)
    assert [t.removesuffix(" (best)") for t in bic["x"]] == [c["effect"] for c in scored]
    (marked,) = [i for i, t in enumerate(bic["x"]) if t.endswith(" (best)")]
    assert bic["x"][marked] == best + " (best)" and bic["colors"][marked] != bic["colors"][marked - 1]
    # the rendered tick labels: one per candidate (plotly draws only some of a crowded category axis unless told)
    assert pg.page.locator("#bic-plot .xtick text").count() == len(scored)
    # the point mass's profile: flat within the noise, no star on it
    pm = next(c for c in api["candidates"] if c["effect"] == "point_mass")
    chi2 = [v for v in pm["profile"]["chi2"] if v is not None]
    assert max(chi2) - min(chi2) < 6.63                # below even the unscaled chi2(1) 99 % quantile
    assert pm["profile"]["flat"] is True
    traces = pg.page.evaluate("() => document.getElementById('profile-plot').data.map(t => t.name)")
    assert "point_mass" in traces and "point_mass: minima within the noise" not in traces
    assert "flat within the noise" in pg.page.evaluate(
        "() => document.getElementById('profile-plot').layout.title.text")
    order = pg.page.evaluate("() => Array.from(document.body.children).map(e => e.id)")
    assert order.index("next") == order.index("headline") + 1
    assert pg.page.locator("#measure-next tr").count() == len(api["measure_next"]) + 1
    assert pg.errors == [], pg.errors


def test_an_arduinos_log_is_previewed_with_its_columns_by_index(servers, browser, tmp_path):
    """A banner line, then millis() and counts without a header: the preview skips the banner as the reader does,
    offers the columns by their 0-based index, and takes the time for ms (millis() counts from the board's start)."""
    from phone_ruler import arduino_log
    log = tmp_path / "serial.txt"
    log.write_text(arduino_log(tip_mass_frequencies(EI, RHO, L, PHONE_KG, 2), duration=2.0))
    pg = Page(browser, servers["http"] + "/calibrate.html")
    pg.page.set_input_files("#record-file", str(log))
    pg.page.wait_for_selector("body[data-preview='1']", timeout=10000)
    options = pg.page.evaluate("() => Array.from(document.getElementById('signal-column').options).map(o => [o.value, o.text])")
    assert options == [["0", "column 0"], ["1", "column 1"]]
    assert pg.page.eval_on_selector("#time-column", "s => s.value") == "0"
    assert pg.page.eval_on_selector("#signal-column", "s => s.value") == "1"
    assert pg.page.eval_on_selector("#time-unit", "s => s.value") == "ms"
    assert pg.page.inner_text("#preview").startswith("ADXL345 ready")
    assert pg.errors == [], pg.errors
