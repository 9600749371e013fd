"""The explorer and the pages in headless Chromium (Debian's package, driven by playwright; never `playwright install`).

The REST app under uvicorn and the viser scene on free 127.0.0.1 ports, both in
this process so the tests can read the scene's per-browser state (``cablelink
serve`` runs the scene in a child process: tests/server/test_reliability.py and
tests/package/test_dockerfile.py cover that).

What is measured from the page, not from the server's own numbers (issue 15): the plots' values
(plotly's data in the DOM), the elements' boxes in the viewport, the rig's drawn extent and the
cables' colours (the rendered pixels of the canvas, the cables found by projecting their points
with the camera the browser reported), and the time from a slider's release to the websocket frame
that carries the final figure (frames decompressed as they arrive).

Screenshots are written only by ``make screenshots`` (``CABLELINK_SCREENSHOTS=1``): a test run
never rewrites tracked files.
"""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from browser_support import (BUDGET_S, ROOT, SIZES, TEACHER_CODE, Page, _thumb, in_view, modebar_titles, one_cable_stretch,
                             open_explorer, rendered_cables_held,
                             paused_cables_match_their_labels, project, saturated, shot,
                             solver_freqs, wait_framed, wait_until)

pytestmark = pytest.mark.browser

# ----------------------------------------------------------------------------- tests

def test_explorer_loads_with_link_payload_two_cables(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    assert servers["scene"].port == servers["vport"]
    assert pg.freq_plot() == solver_freqs()                   # Fig. 4: the solver's Table 2
    assert e.link.vertices.shape == ((30 + 1) * 4, 3) and e.link.visible
    assert e.payload.visible and all(d > 0 for d in e.payload.dimensions)
    assert e.cable1.visible and e.cable2.visible
    names = {h.name for h in (e.link, e.payload, e.cable1, e.cable2, e.bar)}
    assert names == {"/rig/link", "/rig/payload", "/rig/cable1", "/rig/cable2", "/rig/bar"}
    pg.wait_text(r"cable 1 \(\+D\).*cable 2 \(-D\)")
    # plotly's mode bar is there, without its cloud upload ("Share chart") and logo
    titles = modebar_titles(pg.page)
    assert "Download plot as a PNG" in titles and not any("Share" in t or "Plotly" in t for t in titles), titles
    assert pg.page.locator("a.modebar-btn[href*='plotly']").count() == 0
    assert pg.errors == [], pg.errors
    assert servers["scene"].server.request_share_url() is None      # the share tunnel refused
    pg.page.close()


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_one_screen_slider_and_plot_and_a_rig_that_fills_the_view(servers, browser, size):
    pg, e = open_explorer(servers, browser, size)
    try:
        pg.close_notifications()
        # a slider and the frequency plot (Fig. 4 and chi) in view together, without scrolling
        assert in_view(pg.page, _thumb(pg.page, 3700)), "the k slider is not in view"
        assert in_view(pg.page, pg.page.locator(".js-plotly-plot").first), "the frequency plot is not in view"
        assert pg.page.evaluate("() => document.scrollingElement.scrollTop") == 0
        # the rig at rest (manoeuvre paused at t = 0): its drawn extent from the rendered pixels
        pg.button("pause")
        wait_until("the explorer paused by the page's button", lambda: e.playing, lambda playing: not playing)
        wait_framed(pg, e)                          # the outline below is projected with the browser's camera
        with e.lock:
            e.t = 0.0
        e.draw(0.0, force_status=True)
        pg.wait_drawn(e)
        img = pg.canvas_image()
        h, w = img.shape[:2]
        mask = saturated(img)
        mask[h - 90:, :90] = False                  # viser's axes gizmo in the corner
        cols = np.flatnonzero(mask.any(axis=0))
        extent = (cols.max() - cols.min()) / w
        print(f"{size}: the rig spans {100 * extent:.0f} % of the scene's width ({w} px)")
        assert extent >= 1 / 3
        # the framed view keeps the whole manoeuvre in view: the rig's swept quarter, projected
        from cablelink.server.scene_geometry import rig_outline
        outline = rig_outline(e.rig, math.pi / 2)
        uv = project(e.client.camera, np.column_stack([outline, np.zeros(len(outline))]), w, h)
        assert uv[:, 0].min() >= 0 and uv[:, 0].max() <= w and uv[:, 1].min() >= 0 and uv[:, 1].max() <= h
        assert "deflection drawn x" in e.mag_label.text
        shot(pg.page, "explorer.png" if size == (1280, 720) else f"explorer-{size[0]}x{size[1]}.png")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_cables_rendered_colours_match_their_labels_playing_and_paused(servers, browser, size):
    pg, e = open_explorer(servers, browser, size)
    try:
        pg.close_notifications()
        wait_framed(pg, e)
        assert e.w_show.value == "manoeuvre" and e.run is not None
        # playing, at the slowest speed (0.01: a simulated second in 400 real ones), from the middle of the run's
        # longest stretch with cable 1 taut and cable 2 slack, then the other way round: a stretch lasts seconds
        # of real time, longer than a software-rendered screenshot at a load of several times the cores. Each
        # moment counted is one state of the cables throughout (rendered_cables_held: the explorer's swap count
        # unchanged from before the page showed the state to after the screenshot); every one must agree.
        # Set on the explorer's own control (the page's box found by its value typed into another box).
        run = e.run
        e.w_speed.value = 0.01
        assert abs(float(e.w_speed.value) - 0.01) < 1e-9 and e.playing
        for taut in (1, 2):
            i = one_cable_stretch(run, taut)
            with e.lock:
                e.t = float(run.frame_t[i])
            held, end = [], time.monotonic() + BUDGET_S
            while time.monotonic() < end and len(held) < 2:
                seen = rendered_cables_held(pg, e)
                if seen is not None:
                    held.append(seen[:2])
            print(f"{size} playing from frame {i} (cable {taut} taut): {held}")
            assert held, f"no moment within one state of the cables in {BUDGET_S} s (swaps: {e.objects.swaps})"
            for states, looks in held:
                assert states == looks and looks[0] != looks[1], (states, looks, e.t)
        assert "paused" not in pg.text()
        # paused (the page's button), at moments of the run where one cable is taut and the other slack
        pg.button("pause")
        paused_cables_match_their_labels(pg, e)
        shot(pg.page, "manoeuvre.png" if size == (1280, 720) else f"manoeuvre-{size[0]}x{size[1]}.png")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_cable_colours_show_when_the_scene_was_drawn_before_the_first_frame(servers, browser, monkeypatch):
    """A page that draws the scene before the explorer's first frame (a page loaded fast, from the browser's
    cache): the cables' colours of the later frames still show. The cause of the flaky colour test above in
    full runs: viser 1.1's client keeps the shader a line was first drawn with, so cables created with a
    uniform grey and drawn once ignored the per-vertex colours of every later frame (both drawn white-grey)."""
    from cablelink.server.scene import ClientExplorer
    draw, first_frame = ClientExplorer.draw, threading.Event()

    def held(self, t, force_status=False):          # no frame until the page has drawn the scene as created
        if first_frame.is_set():
            return draw(self, t, force_status)

    monkeypatch.setattr(ClientExplorer, "draw", held)
    pg, e = open_explorer(servers, browser, (1024, 768))
    try:
        pg.close_notifications()
        wait_framed(pg, e)
        pg.painted()                                # the scene as created, drawn by the page
        first_frame.set()
        pg.button("pause")
        paused_cables_match_their_labels(pg, e)
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_a_figure_purged_during_its_draw_is_no_page_error(servers, browser):
    """viser's plot component purges a figure when it unmounts, without waiting for its draw: plotly.js's draw
    then ends on a purged figure ("Cannot read properties of undefined (reading '_redrawFromAutoMarginCount')",
    1 in 3 full runs). The explorer's page draws each figure one call at a time (static/plotly-serial.js):
    here the explorer's own figure is drawn into a new div with the page's Plotly, as viser calls it, and
    purged in the same task (without the script: that page error, every time), then drawn and updated twice
    at once (only the last update drawn, and drawn)."""
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        drawn = pg.page.evaluate("""async () => {
            const src = document.querySelector('.js-plotly-plot');
            const div = document.createElement('div');
            document.body.appendChild(div);
            Plotly.react(div, src.data, {...src.layout, width: 365, height: 200});
            Plotly.purge(div);                            // viser's unmount, during the draw
            div.remove();
            await new Promise(r => setTimeout(r, 500));
            const two = document.createElement('div');
            document.body.appendChild(two);
            const y = (k) => src.data.map(t => ({...t, y: t.y.map(v => v * k)}));
            Plotly.react(two, y(1), {...src.layout, width: 365, height: 200});
            Plotly.react(two, y(2), {...src.layout, width: 365, height: 200});
            await Plotly.react(two, y(3), {...src.layout, width: 365, height: 200});
            const out = [two.data[0].y[0], src.data[0].y[0]];
            Plotly.purge(two);
            two.remove();
            return out;
        }""")
        pg.painted()                                # a page error of the purged draw would be thrown by now
        assert drawn[0] == pytest.approx(3 * drawn[1], rel=1e-12)     # the last update is the one drawn
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_slider_drag_final_value_within_300_ms_at_the_websocket(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        thumb = _thumb(pg.page, 3700)
        box = thumb.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        wait_until("the explorer idle (no computation running) before the drag", lambda: e._recomputing,
                   lambda busy: not busy)
        pg.frames.clear()
        pg.page.mouse.move(x, y)
        drag_start = time.perf_counter()
        pg.page.mouse.down()
        for i in range(1, 21):                    # a drag of about 0.6 s
            pg.page.mouse.move(x + 2 * i, y)
            last_move = time.perf_counter()
            pg.page.wait_for_timeout(30)
        pg.page.mouse.up()
        released = time.perf_counter()
        k_final = float(pg.page.locator(".mantine-Slider-thumb[role=slider]").first.get_attribute("aria-valuenow"))
        assert k_final > 3700
        target = solver_freqs(k=k_final)
        needle = json.dumps(target[1]).encode()        # as viser writes the figure's JSON

        def arrival():
            pg.page.wait_for_timeout(5)               # playwright delivers the frames while it waits
            return next((t for t, _, payload in list(pg.frames) if needle in payload), None)

        arrived = wait_until(f"the final figure (k = {k_final:g}) at the websocket", arrival,
                             lambda t: t is not None, every=0.0)
        latency = max(0.0, arrived - released)
        # the page shows it too

        def plot_now():
            pg.page.wait_for_timeout(5)
            return pg.freq_plot()

        wait_until(f"the frequency plot to show {target}", plot_now, lambda p: p == target, every=0.0)
        on_screen = time.perf_counter() - released
        during = [(n, len(p)) for t, n, p in pg.frames if t >= drag_start]
        figure_frames = [(n, len(p)) for t, n, p in pg.frames if t >= drag_start and b'"type": "bar"' in p]
        largest_wire = max(n for n, _ in during)
        largest_plain = max(m for _, m in figure_frames)
        print(f"drag to k = {k_final:g} in {1e3 * (released - drag_start):.0f} ms: final figure at the websocket "
              f"{1e3 * latency:.0f} ms after release ({1e3 * (arrived - last_move):.0f} ms after the last move), "
              f"in the page's plot {1e3 * on_screen:.0f} ms; {len(figure_frames)} figure updates, largest frame "
              f"{largest_wire / 1e3:.1f} kB on the wire, figure updates at most {largest_plain / 1e3:.1f} kB "
              f"decompressed; {e.recomputes} computations")
        assert latency <= 0.300
        assert largest_wire <= 50_000 and largest_plain <= 50_000
        assert e.rig.k == k_final
    finally:
        pg.page.close()


def test_copper_scenario_shows_copper_and_the_clis_frequencies(servers, browser, tmp_path):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.tab("Rig")
        pg.page.click(f'[id="{e.w_scenario._impl.uuid}"]')
        pg.page.get_by_role("option", name="tang2021-copper").click()
        out = tmp_path / "copper.json"
        subprocess.run([str(Path(sys.executable).parent / "cablelink"), "freq", "--scenario", "tang2021-copper", "--json", str(out)],
                       check=True, cwd=ROOT, capture_output=True)
        cli = json.loads(out.read_text())
        target = [[round(v, 6) for v in cli["without_cables_hz"]], [round(v, 6) for v in cli["with_cables_hz"]]]
        pg.wait_plot(target)
        assert pg.page.input_value(f'[id="{e.w_material._impl.uuid}"]') == "copper"
        # choosing copper again changes nothing (the paper's scaling applied once)
        pg.page.click(f'[id="{e.w_material._impl.uuid}"]')
        pg.page.get_by_role("option", name="copper", exact=True).click()
        time.sleep(1.5)                 # a change that must not come has no state to wait for: the time it had
        assert pg.freq_plot() == target and e.rig.EI == pytest.approx(cli["params"]["EI"], rel=1e-12)
        # cables off changes the plot (the configuration drawn solid) and the cables' state
        pg.tab("Lesson")
        before = pg.page.evaluate("() => document.querySelector('.js-plotly-plot').data.map(t => t.line ? t.line.width : t.marker.color)")
        pg.page.click(f'[id="{e.w_cables._impl.uuid}"]')
        pg.wait_text(r"cable 1 \(\+D\): off")
        after = pg.page.evaluate("() => document.querySelector('.js-plotly-plot').data.map(t => t.line ? t.line.width : t.marker.color)")
        assert after != before and "cable 1 (+D): off" in pg.text()
        pg.wait_text("small-deflection")     # copper without cables: 0.45 m of tip deflection, said once the run is made
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_located_effects_sliders_exact_frequencies_and_the_located_note(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.tab("Located")
        pg.page.click(f'[id="{e.w_point._impl.uuid}"]')
        target = solver_freqs(m_s=1e-3 * float(e.w_ms.value), s_m=float(e.w_sm.value))
        pg.wait_plot(target)                                      # the exact segmented solver
        pg.wait_text("simulated on the same modes")               # the simulator takes the point mass
        assert not e.shapes_from_fe and e.mass.visible and not e.hinge.visible
        pg.page.click(f'[id="{e.w_hinge._impl.uuid}"]')
        target = solver_freqs(m_s=1e-3 * float(e.w_ms.value), s_m=float(e.w_sm.value),
                              k_s=10.0 ** float(e.w_ks.value), s_k=float(e.w_sk.value))
        pg.wait_plot(target)
        assert e.hinge.visible
        # the link animates (the segmented link's modes) and the markers sit on the drawn link
        tips = []
        for _ in range(30):
            tips.append(float(np.asarray(e.link.vertices).reshape(-1, 4, 3)[-1, :, 1].mean()))
            time.sleep(0.05)
        assert max(tips) > 0 > min(tips)
        centre = np.asarray(e.link.vertices).reshape(-1, 4, 3).mean(axis=1)
        assert float(e.mass.position[1]) == pytest.approx(np.interp(e.mass.position[0], centre[:, 0], centre[:, 1]), abs=5e-3)
        shot(pg.page, "located.png")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()



def _rotate_z(points: np.ndarray, wxyz) -> np.ndarray:
    """Points of a frame rotated about z by the frame's quaternion (as the scene sends it)."""
    w, _, _, z = (float(c) for c in wxyz)
    c, s = math.cos(2 * math.atan2(z, w)), math.sin(2 * math.atan2(z, w))
    out = np.array(points, float)
    out[:, 0], out[:, 1] = c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]
    return out


def test_shaper_picker_draws_the_unshaped_link_the_residual_and_the_sensitivity(servers, browser):
    """Issue 12: ZVD picked in the page's "input shaping" folder: a second, translucent link (the unshaped run) is rendered
    apart from the shaped one during the move, the residual's numbers are in the page, and the sensitivity
    figure (61 design errors) is in the panel."""
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        wait_framed(pg, e)
        pg.page.get_by_text("input shaping", exact=True).click()        # the Lesson tab's folder, closed at first
        pg.page.click(f'[id="{e.w_shaper._impl.uuid}"]')
        pg.page.get_by_role("option", name="ZVD", exact=True).click()
        pg.wait_text(r"Residual tip vibration")
        assert e.shaped is not None and e.shaped.shaper["kind"] == "zvd" and e.ghost_frame.visible
        # the residual text: the pair's numbers (shaped, unshaped, ratio) as the page shows them
        res = e.shaped.residual
        for name, key in (("peak", "tip_peak"), ("rms", "tip_rms")):
            m = re.search(rf"{name}\s+([0-9.e+-]+) mm\s+([0-9.e+-]+) mm\s+([0-9.e+-]+) %", pg.text())
            assert m, pg.text()
            assert float(m.group(1)) == pytest.approx(1e3 * res["shaped"][f"{key}_m"], rel=5e-4)
            assert float(m.group(2)) == pytest.approx(1e3 * res["unshaped"][f"{key}_m"], rel=5e-4)
            assert float(m.group(3)) == pytest.approx(100 * res["ratio"][key], rel=5e-4)
        # the sensitivity figure in the page: plotly's data of 61 points, low at delta = 0
        sens = wait_until("the sensitivity figure (61 points) in the page",
                          lambda: [p for p in pg.plots() if p and p[0] and len(p[0]) == 61], every=0.1)
        y = np.asarray(sens[0][0], float)
        assert y[30] < 0.3 * min(y[0], y[-1])
        # the second link, rendered: paused where the two hub angles differ most (during the move)
        pg.button("pause")
        wait_until("the explorer paused by the page's button", lambda: e.playing, lambda playing: not playing)
        sh, un = e.shaped.shaped, e.shaped.unshaped
        i = int(np.argmax(np.abs(un.frame_theta - sh.frame_theta)))
        assert abs(un.frame_theta[i] - sh.frame_theta[i]) > 0.2          # apart by more than 11 degrees
        with e.lock:
            e.t = float(sh.frame_t[i])
        e.draw(e.t, force_status=True)
        wait_framed(pg, e)                           # the pixels are found with the camera the browser reports
        pg.wait_drawn(e)
        img = pg.canvas_image()
        h, w = img.shape[:2]
        stations = slice(10, 31)                     # the outer two thirds: away from the hub, where both meet

        def looks(handle, frame):
            c = np.asarray(handle.vertices, float).reshape(-1, 4, 3).mean(axis=1)[stations]
            uv = project(e.client.camera, _rotate_z(c, frame.wxyz), w, h)
            return np.array([img[int(round(v)), int(round(u))] for u, v in uv if 0 <= u < w and 0 <= v < h])

        ghost, link = looks(e.ghost_link, e.ghost_frame), looks(e.link, e.frame)
        print(f"ghost pixels {ghost.mean(axis=0).round()} (spread {np.ptp(ghost, axis=1).mean():.0f}), "
              f"link {link.mean(axis=0).round()}")
        assert ghost.shape[0] >= 15 and link.shape[0] >= 15
        # drawn: tinted (not the white ground, the grey grid or black text), paler than the solid link
        assert np.mean(np.ptp(ghost, axis=1) > 25) > 0.8
        assert ghost.mean() > link.mean() + 30
        shot(pg.page, "shaping.png")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()

def test_teacher_code_follower_follows_play_and_time_wrong_code_refused(servers, browser):
    hub = servers["scene"]
    a_pg, a = open_explorer(servers, browser, (1024, 768))
    b_pg, b = open_explorer(servers, browser, (1024, 768))
    try:
        # a wrong code is refused, visibly
        b_pg.tab("Class")
        b_pg.page.locator(".mantine-TextInput-input:visible").first.fill("000000")
        b_pg.page.keyboard.press("Enter")
        wait_until("the code typed in page B at its explorer", lambda: b.w_code.value, lambda v: v == "000000")
        b_pg.button("lead the class")
        b_pg.wait_text("Wrong teacher code")
        assert hub.teacher is None and hub.refused_codes >= 1
        # the teacher leads with the code printed at start
        a_pg.tab("Class")
        a_pg.page.locator(".mantine-TextInput-input:visible").first.fill(TEACHER_CODE)
        a_pg.page.keyboard.press("Enter")
        wait_until("the code typed in page A at its explorer", lambda: a.w_code.value, lambda v: v == TEACHER_CODE)
        a_pg.button("lead the class")
        wait_until("page A's explorer the teacher", lambda: hub.teacher, lambda teacher: teacher is a)
        a_pg.wait_text("You lead the class")
        # the student follows: a visible badge, the teacher's rig
        b_pg.page.click(f'[id="{b.w_follow._impl.uuid}"]')
        b_pg.wait_text("following the teacher")
        a.w_k.value = 5500.0                       # as if dragged in the teacher's page
        b_pg.wait_plot(solver_freqs(k=5500.0))
        # play and pause, and the time
        a_pg.tab("Lesson")
        a_pg.button("pause")
        wait_until("both explorers paused by the teacher's button", lambda: (a.playing, b.playing),
                   lambda playing: not any(playing))
        b_pg.wait_text("paused")
        assert b.t == a.t
        t_paused = a.t
        a_pg.button("step")
        a_pg.button("step")
        wait_until("the follower at the teacher's time two steps on", lambda: (a.t, b.t),
                   lambda ts: ts[0] == ts[1] != t_paused)
        b_pg.wait_text(rf"t = {a.t:.2f} s")      # the follower's page shows the teacher's time
        a_pg.button("play")
        wait_until("the follower playing", lambda: b.playing)
        t_played = b.t
        wait_until("the follower's clock running", lambda: b.t, lambda t: t != t_played)
        assert b.playing and abs(b.t - a.t) < 0.2
        # a take-over is never silent
        b_pg.page.click(f'[id="{b.w_follow._impl.uuid}"]')      # unfollow, then lead with the code
        b_pg.page.locator(".mantine-TextInput-input:visible").first.fill(TEACHER_CODE)
        b_pg.page.keyboard.press("Enter")
        wait_until("the code typed in page B at its explorer", lambda: b.w_code.value, lambda v: v == TEACHER_CODE)
        b_pg.button("lead the class")
        a_pg.wait_text("Another browser took over")
        assert hub.teacher is b
        shot(a_pg.page, "teacher.png")
        assert a_pg.errors == [] and b_pg.errors == [], (a_pg.errors, b_pg.errors)
    finally:
        hub.release_teacher(hub.teacher) if hub.teacher is not None else None
        a_pg.page.close()
        b_pg.page.close()


def test_two_pages_keep_separate_settings(servers, browser):
    pg_a, a = open_explorer(servers, browser)
    a.w_k.value = 5000.0
    pg_a.wait_plot(solver_freqs(k=5000.0))
    b_pg, b = open_explorer(servers, browser)
    try:
        assert b_pg.freq_plot() == solver_freqs()               # B starts at Table 1
        a_k = a.rig.k
        thumb = _thumb(b_pg.page, 3700)
        thumb.focus()
        b_pg.page.keyboard.press("ArrowLeft")
        b_pg.wait_plot(solver_freqs(k=3600.0))
        assert pg_a.freq_plot() == solver_freqs(k=a_k)             # A unchanged by B
        assert b.rig.k == 3600.0 and a.rig.k == a_k
        assert b_pg.errors == [], b_pg.errors
    finally:
        b_pg.page.close()
        pg_a.page.close()


def test_index_page_is_current_and_links_the_projects_conventions(servers, browser):
    pg = Page(browser, servers["http"] + "/")
    pg.page.wait_for_function("document.getElementById('explorer-port').textContent.includes('http')")
    href = pg.page.get_attribute("#explorer-link", "href")
    assert href.endswith(f":{servers['vport']}/")
    pg.page.wait_for_function("!document.getElementById('health').textContent.includes('checking')")
    assert "not yet available" not in pg.text()
    assert "simulation and calibration available" in pg.text()
    pg.page.click("nav >> text=conventions")
    pg.page.wait_for_load_state()
    assert pg.page.url.endswith("/doc/conventions.html")          # rendered (issue 25); the text beside it
    source = (ROOT / "docs" / "conventions.md").read_text()
    assert pg.page.inner_text("h1") == source.split("\n# ", 1)[1].split("\n", 1)[0]
    pg.page.goto(servers["http"] + "/")
    pg.page.click("text=as text")
    pg.page.wait_for_load_state()
    assert pg.page.url.endswith("/doc/conventions.md")
    assert pg.page.inner_text("body").strip() == source.strip()
    pg.page.goto(servers["http"] + "/")
    shot(pg.page, "index.png", full_page=True)
    assert pg.errors == [], pg.errors


def test_sweep_page_fig12(servers, browser):
    pg = Page(browser, servers["http"] + "/sweep.html")
    pg.page.wait_for_selector("body[data-ready='1']", timeout=1000 * BUDGET_S)
    data = pg.page.evaluate("() => document.getElementById('plot').data.map(t => [t.name, t.x.length, t.y[0]])")
    assert len(data) == 6 and all(n == 51 for _, n, _ in data)
    from cablelink.solver.frequencies import natural_frequencies
    from cablelink.solver.scenario import load_scenario
    rig = load_scenario("tang2021-steel").rig
    f0 = natural_frequencies(rig.replace(Jp=0.0), 3, cables=True)   # Gamma_p = 0 at the sweep's start
    assert data[0][2] == pytest.approx(f0[0], rel=1e-9)
    # another parameter: K
    pg.page.select_option("#param", "K")
    pg.page.evaluate("document.body.dataset.ready = ''")
    pg.page.click("#run")
    pg.page.wait_for_selector("body[data-ready='1']", timeout=1000 * BUDGET_S)
    assert "against K" in pg.page.evaluate("() => document.getElementById('plot').layout.title.text")
    titles = modebar_titles(pg.page)
    assert "Download plot as a PNG" in titles and not any("Share" in x or "Plotly" in x for x in titles), titles
    shot(pg.page, "sweep.png", full_page=True)
    assert pg.errors == [], pg.errors


def test_calibration_page(servers, browser):
    import httpx
    from cablelink.solver.scenario import scenario_dir
    pg = Page(browser, servers["http"] + "/calibrate.html")
    manifest = scenario_dir() / "tang2021-experiment.toml"
    pg.page.set_input_files("#manifest", str(manifest))
    pg.page.click("#run")
    pg.page.wait_for_selector("body[data-ready='1']", timeout=1000 * BUDGET_S)
    before = pg.page.inner_text("#before")
    after = pg.page.inner_text("#after")
    api = httpx.post(servers["http"] + "/api/calibrate", files={"manifest": (manifest.name, manifest.read_bytes())},
                     timeout=60).json()
    assert before == f"{api['error_before']['rms_pct']:.2f} %"
    assert after == f"{api['error_after']['rms_pct']:.2f} %"
    assert pg.page.inner_text("#effect") == api["effect"]
    assert "steel-cable" in pg.page.inner_text("#records-table")
    # the verdict, the candidates with their error after and significance, where along the link, what next
    assert pg.page.inner_text("#headline") == api["headline"] and api["headline"].startswith("not explained")
    assert pg.page.get_attribute("#headline", "data-explained") == "0"
    assert pg.page.locator("#candidates-table tr").count() == len(api["candidates"]) + 1
    assert pg.page.is_visible("#profile-plot")
    traces = pg.page.evaluate("() => document.getElementById('profile-plot').data.map(t => t.name)")
    assert {c["effect"] for c in api["candidates"] if c.get("profile")} <= set(traces)
    assert pg.page.locator("#measure-next tr").count() == len(api["measure_next"]) + 1
    titles = modebar_titles(pg.page)
    assert "Download plot as a PNG" in titles and not any("Share" in x or "Plotly" in x for x in titles), titles
    shot(pg.page, "calibration.png", full_page=True)
    assert pg.errors == [], pg.errors


def test_every_page_works_offline(servers, browser):
    """Nothing is fetched from outside: the pages, /docs and the 3D explorer load only from 127.0.0.1."""
    for url in (servers["http"] + "/", servers["http"] + "/sweep.html", servers["http"] + "/calibrate.html",
                servers["http"] + "/docs", servers["http"] + "/doc/conventions.md", servers["viser"] + "/"):
        pg = Page(browser, url)
        pg.page.wait_for_load_state("networkidle")
        time.sleep(1.0)                 # a request that must not come has no state to wait for: the time it had
        assert pg.outside == [], (url, pg.outside)
        pg.page.close()
