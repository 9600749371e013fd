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

import io
import json
import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "docs" / "screenshots"
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run"]
TEACHER_CODE = "314159"
SIZES = [(1280, 720), (1024, 768)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def shot(page, name: str, **kwargs):
    """A screenshot for the README, only under `make screenshots`."""
    if os.environ.get("CABLELINK_SCREENSHOTS") == "1":
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.mouse.move(2, 2)                  # no hover hint over the controls
        # viser's notice about software WebGL (a GPU-less Chromium) is not what a classroom sees
        page.evaluate("() => document.querySelectorAll('.mantine-Notification-root').forEach(n => "
                      "{ if (n.textContent.includes('WebGL')) n.remove(); })")
        page.wait_for_timeout(500)
        page.screenshot(path=str(SHOTS / name), **kwargs)


@pytest.fixture(scope="module")
def servers():
    import uvicorn

    from cablelink.server.app import create_app

    if not Path(CHROMIUM).exists():
        pytest.skip("no Debian chromium")
    from cablelink.server.scene import ExplorerServer

    port, vport = free_port(), free_port()
    app = create_app(viser_port=None)
    scene = ExplorerServer(host="127.0.0.1", port=vport, teacher_code=TEACHER_CODE)
    app.state.explorer.scene = scene                 # /api/health reports it, as under `cablelink serve`
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    for _ in range(200):
        if server.started:
            break
        time.sleep(0.05)
    assert server.started
    yield {"http": f"http://127.0.0.1:{port}", "viser": f"http://127.0.0.1:{vport}", "app": app, "vport": vport,
           "scene": scene}
    server.should_exit = True
    thread.join(timeout=10)
    scene.stop()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def plain(raw: bytes) -> bytes:
    """viser 1.1 sends message batches zstd-compressed after a small header."""
    import zstandard
    start = raw.find(b"\x28\xb5\x2f\xfd")
    if start < 0:
        return raw
    return zstandard.ZstdDecompressor().decompressobj().decompress(raw[start:])


class Page:
    """A page with its console errors, its requests leaving the machine and its websocket frames recorded."""

    def __init__(self, browser, url, size=(1400, 900)):
        self.page = browser.new_page(viewport={"width": size[0], "height": size[1]})
        self.size = size
        self.errors = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.outside = []          # every request that would leave this machine (offline classroom)
        self.page.on("request", lambda r: self.outside.append(r.url)
                     if not r.url.startswith(("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:")) else None)
        self.frames = []           # (arrival time, bytes on the wire, decompressed payload)
        self.page.on("websocket", lambda ws: ws.on("framereceived", self._frame))
        self.page.goto(url)

    def _frame(self, payload):
        raw = payload if isinstance(payload, bytes) else payload.encode()
        self.frames.append((time.perf_counter(), len(raw), plain(raw)))

    def plots(self):
        return self.page.evaluate(
            "() => Array.from(document.querySelectorAll('.js-plotly-plot')).map(d => (d.data || []).map(t => t.y))")

    def freq_plot(self):
        """[without cables, with cables] of the frequency figure as plotly has them in the page."""
        p = self.plots()
        return p[0][:2] if p and len(p[0]) >= 2 else None

    def wait_plots(self, timeout=60):
        end = time.time() + timeout
        while time.time() < end:
            p = self.freq_plot()
            if p and p[1]:
                return p
            time.sleep(0.1)
        raise AssertionError("the frequency plot never appeared")

    def text(self):
        return self.page.inner_text("body")

    def wait_text(self, pattern, timeout=10):
        end = time.time() + timeout
        while time.time() < end:
            if re.search(pattern, self.text()):
                return
            time.sleep(0.05)
        raise AssertionError(f"{pattern!r} never shown")

    def close_notifications(self, wait=3.0):
        """Close viser's notices (the software-WebGL warning of a GPU-less Chromium covers the scene)."""
        end = time.time() + wait
        while time.time() < end:
            buttons = self.page.locator(".mantine-Notification-closeButton").all()
            for b in buttons:
                try:
                    b.click(timeout=1000)
                except Exception:
                    pass
            if buttons:
                time.sleep(0.5)
                if not self.page.locator(".mantine-Notification-closeButton").count():
                    return
            time.sleep(0.2)

    def tab(self, name):
        self.page.get_by_role("tab", name=name).click()
        time.sleep(0.3)

    def button(self, name):
        self.page.get_by_role("button", name=name, exact=True).first.click()

    def canvas_image(self) -> np.ndarray:
        from PIL import Image
        box = self.page.evaluate("() => { const r = document.querySelector('canvas').getBoundingClientRect();"
                                 " return [r.x, r.y, r.width, r.height]; }")
        png = self.page.screenshot(clip=dict(x=box[0], y=box[1], width=box[2], height=box[3]))
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def explorers(servers):
    return list(servers["scene"].clients.values())


def explorer_of(servers, before):
    """The explorer of the browser that connected after ``before`` (a set of explorers)."""
    end = time.time() + 60
    while time.time() < end:
        new = [e for e in explorers(servers) if e not in before]
        if new and new[0].shapes is not None:
            return new[0]
        time.sleep(0.1)
    raise AssertionError("no explorer for the new page")


def open_explorer(servers, browser, size=(1280, 720)):
    before = set(explorers(servers))
    pg = Page(browser, servers["viser"], size)
    pg.wait_plots()
    e = explorer_of(servers, before)
    return pg, e


def solver_freqs(scenario="tang2021-steel", **changes):
    from cablelink.solver.frequencies import analyse
    from cablelink.solver.scenario import load_scenario
    a = analyse(load_scenario(scenario).rig.replace(**changes), 5).to_json()
    return [[round(v, 6) for v in a["without_cables_hz"]], [round(v, 6) for v in a["with_cables_hz"]]]


def _thumb(page, value):
    return page.locator(f'.mantine-Slider-thumb[role=slider][aria-valuenow="{value:g}"]').first


def modebar_titles(page) -> list:
    """The buttons of plotly's mode bars in the page (rendered on the first hover, so hover each plot)."""
    for plot in page.locator(".js-plotly-plot").all():
        plot.hover()
    page.wait_for_timeout(300)
    return page.evaluate("() => Array.from(document.querySelectorAll('.modebar [data-title]'))"
                         ".map(n => n.getAttribute('data-title'))")


def in_view(page, locator) -> bool:
    box = locator.bounding_box()
    vw, vh = page.viewport_size["width"], page.viewport_size["height"]
    return box is not None and box["x"] >= 0 and box["y"] >= 0 and box["x"] + box["width"] <= vw \
        and box["y"] + box["height"] <= vh and locator.is_visible()


# ----------------------------------------------------------------------------- the rendered rig

def saturated(img: np.ndarray) -> np.ndarray:
    """Pixels of a colour (the link, payload, taut cables), not the white ground, grey grid or black text."""
    return (img.max(axis=2) - img.min(axis=2)) > 60


def project(camera, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates of world points, by the camera the browser reported (viser: OpenCV axes, x right,
    y down, z forward; vertical field of view ``fov``), written out here rather than asked of the page."""
    from viser import transforms as tf
    R = tf.SO3(np.asarray(camera.wxyz, float)).as_matrix()
    p = (np.asarray(points, float) - np.asarray(camera.position, float)) @ R
    f = 0.5 * height / math.tan(0.5 * float(camera.fov))
    return np.column_stack([0.5 * width + f * p[:, 0] / p[:, 2], 0.5 * height + f * p[:, 1] / p[:, 2]])


def rig_to_world(e, pts: np.ndarray) -> np.ndarray:
    """The rig frame's points in the world (the hub's rotation about z, as the scene has it)."""
    w, x, y, z = (float(c) for c in e.frame.wxyz)
    theta = 2 * math.atan2(z, w)
    c, s = math.cos(theta), math.sin(theta)
    out = np.array(pts, float)
    out[:, 0], out[:, 1] = c * pts[:, 0] - s * pts[:, 1], s * pts[:, 0] + c * pts[:, 1]
    return out


def looks_along(img: np.ndarray, uv: np.ndarray) -> str:
    """'taut' if a saturated pixel (red above blue: not the blue link) lies on the pixel path uv, 'slack' if
    a mid grey does (darker than the grid's lines, lighter than text and the hub), else 'unseen'."""
    h, w = img.shape[:2]
    px = [img[int(round(v)), int(round(u))] for u, v in uv if 0 <= round(u) < w and 0 <= round(v) < h]
    if not px:
        return "unseen"
    px = np.array(px)
    spread = px.max(axis=1) - px.min(axis=1)
    if np.any((spread > 60) & (px[:, 0] > px[:, 2] + 40)):
        return "taut"
    value = px.mean(axis=1)
    if np.any((spread < 25) & (value > 60) & (value < 190)):
        return "slack"
    return "unseen"


def cable_look(img: np.ndarray, e, index: int) -> str:
    """How cable ``index`` (0: +D, 1: -D) looks in the image: a coloured line ('taut') or a grey one ('slack').

    Looked for across the cable, 30 % of the way from its anchor to the tip, over +-6 cm in the plane:
    wide enough for the cable wherever the animation has moved it since (the tip swings by some
    centimetres as drawn, a slack cable sags), narrow enough to meet neither the other cable nor the
    link's axis, and away from the cable's label (at its middle).
    """
    rig = e.rig
    anchor = np.array([0.0, rig.D if index == 0 else -rig.D, 0.0])
    tip = np.array([rig.L, 0.0, 0.0])
    along = anchor + 0.3 * (tip - anchor)
    d = (tip - anchor) / np.linalg.norm(tip - anchor)
    normal = np.array([-d[1], d[0], 0.0])
    pts = along + np.linspace(-0.06, 0.06, 121)[:, None] * normal
    h, w = img.shape[:2]
    return looks_along(img, project(e.client.camera, rig_to_world(e, pts), w, h))


def status_states(text: str) -> tuple[str, str]:
    m = re.search(r"cable 1 \(\+D\): (taut|slack|off)[^·]*· cable 2 \(-D\): (taut|slack|off)", text)
    assert m, text
    return m.group(1), m.group(2)


def wait_framed(pg: Page, e, seconds: float = 20.0) -> None:
    """Until the browser's camera is the explorer's framing for the canvas's real aspect: the pixel tests
    project with the camera the browser reports, and a reframe in the middle of them moves every cable."""
    end = time.time() + seconds
    while time.time() < end:
        w, h = pg.page.evaluate("() => { const c = document.querySelector('canvas'); return [c.clientWidth, c.clientHeight]; }")
        cam, framed = e.client.camera, e._framed
        if h and framed is not None and abs(float(cam.aspect) / (w / h) - 1) < 0.03 \
                and abs(framed[0] / float(cam.aspect) - 1) < 0.03 \
                and np.allclose(np.asarray(cam.position, float), framed[1], atol=1e-3):
            return
        time.sleep(0.1)
    raise AssertionError("the browser's camera never settled on the explorer's framing")


def rendered_cables(pg: Page, e):
    """(states from the page's status line, looks from the rendered pixels, image) at one moment, or None
    when the status changed while the screenshot was taken."""
    before = status_states(pg.text())
    img = pg.canvas_image()
    after = status_states(pg.text())
    if before != after:
        return None
    return before, (cable_look(img, e, 0), cable_look(img, e, 1)), img


def paused_cables_match_their_labels(pg: Page, e) -> None:
    """Paused at a frame of the run with cable 1 taut and cable 2 slack, then at one the other way round
    (reached by the page's step button): each time the rendered looks are the page's status."""
    run = e.run
    taut1 = np.flatnonzero((run.frame_T1 > 0.3) & (run.frame_T2 == 0))
    taut2 = np.flatnonzero((run.frame_T2 > 0.3) & (run.frame_T1 == 0))
    assert taut1.size and taut2.size
    for i in (taut1[taut1.size // 2], taut2[taut2.size // 2]):
        with e.lock:
            e.t = float(run.frame_t[i]) - 1.0 / 30.0 + 1e-6
        pg.button("step")                     # the page's step: one frame on, to frame i
        time.sleep(1.2)
        states, looks, _ = rendered_cables(pg, e)     # paused: nothing changes during the screenshot
        assert "paused" in pg.text()
        assert states == looks and looks[0] != looks[1], (states, looks, e.t)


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
        end = time.time() + 5
        while time.time() < end and e.playing:
            time.sleep(0.05)
        assert not e.playing
        with e.lock:
            e.t = 0.0
        e.draw(0.0, force_status=True)
        time.sleep(1.0)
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
        # playing, slowed (speed 1 -> 0.2: x20 slow motion) so that a swap of the cables (5 a second in real
        # time) does not fall within a software-rendered screenshot (~0.7 s). Set on the explorer's own
        # control: finding the page's box by its value "1" typed 0.2 into another box whenever a previous
        # test had left the layout otherwise (the colours then never matched the projection)
        e.w_speed.value = 0.2
        assert abs(float(e.w_speed.value) - 0.2) < 1e-9
        # playing: the page's status and the rendered cables at the same moment. A pass with no moment that
        # agrees (under heavy load, at times no screenshot without a swap in 12 s) is sampled again, once, the
        # camera settled first; the agreement asked of the pass that counts is unchanged. (The full runs' 0 of
        # ~60 was the cables drawn white-grey: see test_cable_colours_show_when_the_scene_was_drawn_before...)
        for attempt in range(2):
            differ = agree = samples = 0
            end = time.time() + 12
            while time.time() < end and (differ < 2 or samples < 8):
                seen = rendered_cables(pg, e)
                if seen is None:                      # a swap during the screenshot: no single moment
                    continue
                states, looks, _ = seen
                samples += 1
                agree += states == looks
                differ += states == looks and looks[0] != looks[1]
            print(f"{size} playing: {agree}/{samples} moments agree, {differ} with one cable taut and one slack")
            if agree or attempt:
                break
            pg.close_notifications()
            wait_framed(pg, e)
        assert differ >= 1 and agree >= 0.7 * samples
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
        time.sleep(1.0)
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
        time.sleep(0.5)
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
        time.sleep(1.0)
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
        arrived = None
        end = time.time() + 10
        while time.time() < end and arrived is None:
            for t, _, payload in list(pg.frames):
                if needle in payload:
                    arrived = t
                    break
            pg.page.wait_for_timeout(5)
        assert arrived is not None, "the final figure never reached the websocket"
        latency = max(0.0, arrived - released)
        # the page shows it too
        end = time.time() + 10
        while time.time() < end and pg.freq_plot() != target:
            pg.page.wait_for_timeout(5)
        on_screen = time.perf_counter() - released
        assert pg.freq_plot() == target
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
        end = time.time() + 15
        while time.time() < end and pg.freq_plot() != target:
            time.sleep(0.05)
        assert pg.freq_plot() == target
        assert pg.page.input_value(f'[id="{e.w_material._impl.uuid}"]') == "copper"
        # choosing copper again changes nothing (the paper's scaling applied once)
        pg.page.click(f'[id="{e.w_material._impl.uuid}"]')
        pg.page.get_by_role("option", name="copper", exact=True).click()
        time.sleep(1.5)
        assert pg.freq_plot() == target and e.rig.EI == pytest.approx(cli["params"]["EI"], rel=1e-12)
        # cables off changes the plot (the configuration drawn solid) and the cables' state
        pg.tab("Lesson")
        before = pg.page.evaluate("() => document.querySelector('.js-plotly-plot').data.map(t => t.line ? t.line.width : t.marker.color)")
        pg.page.click(f'[id="{e.w_cables._impl.uuid}"]')
        end = time.time() + 10
        while time.time() < end and "cable 1 (+D): off" not in pg.text():
            time.sleep(0.05)
        after = pg.page.evaluate("() => document.querySelector('.js-plotly-plot').data.map(t => t.line ? t.line.width : t.marker.color)")
        assert after != before and "cable 1 (+D): off" in pg.text()
        assert "small-deflection" in pg.text()          # copper without cables: 0.45 m of tip deflection
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_located_effects_sliders_exact_frequencies_and_the_simulators_message(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.tab("Located")
        pg.page.click(f'[id="{e.w_point._impl.uuid}"]')
        target = solver_freqs(m_s=1e-3 * float(e.w_ms.value), s_m=float(e.w_sm.value))
        end = time.time() + 15
        while time.time() < end and pg.freq_plot() != target:
            time.sleep(0.05)
        assert pg.freq_plot() == target                           # the exact segmented solver
        pg.wait_text("does not model located effects yet")        # the simulator's own refusal, shown
        assert e.shapes_from_fe and e.mass.visible and not e.hinge.visible
        pg.page.click(f'[id="{e.w_hinge._impl.uuid}"]')
        target = solver_freqs(m_s=1e-3 * float(e.w_ms.value), s_m=float(e.w_sm.value),
                              k_s=10.0 ** float(e.w_ks.value), s_k=float(e.w_sk.value))
        end = time.time() + 15
        while time.time() < end and pg.freq_plot() != target:
            time.sleep(0.05)
        assert pg.freq_plot() == target and e.hinge.visible
        # the mode shape animates (from the FE model) and the markers sit on the drawn link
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
        pg.wait_text(r"Residual tip vibration", timeout=60)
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
        end = time.time() + 60
        sens = []
        while time.time() < end and not sens:
            sens = [p for p in pg.plots() if p and p[0] and len(p[0]) == 61]
            time.sleep(0.1)
        assert sens, "the sensitivity figure never appeared"
        y = np.asarray(sens[0][0], float)
        assert y[30] < 0.3 * min(y[0], y[-1])
        # the second link, rendered: paused where the two hub angles differ most (during the move)
        pg.button("pause")
        end = time.time() + 5
        while time.time() < end and e.playing:
            time.sleep(0.05)
        sh, un = e.shaped.shaped, e.shaped.unshaped
        i = int(np.argmax(np.abs(un.frame_theta - sh.frame_theta)))
        assert abs(un.frame_theta[i] - sh.frame_theta[i]) > 0.2          # apart by more than 11 degrees
        with e.lock:
            e.t = float(sh.frame_t[i])
        e.draw(e.t, force_status=True)
        wait_framed(pg, e)                           # the pixels are found with the camera the browser reports
        time.sleep(1.2)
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
        time.sleep(0.3)
        b_pg.button("lead the class")
        b_pg.wait_text("Wrong teacher code")
        assert hub.teacher is None and hub.refused_codes >= 1
        # the teacher leads with the code printed at start
        a_pg.tab("Class")
        a_pg.page.locator(".mantine-TextInput-input:visible").first.fill(TEACHER_CODE)
        a_pg.page.keyboard.press("Enter")
        time.sleep(0.3)
        a_pg.button("lead the class")
        end = time.time() + 10
        while time.time() < end and hub.teacher is not a:
            time.sleep(0.05)
        assert hub.teacher is a
        a_pg.wait_text("You lead the class")
        # the student follows: a visible badge, the teacher's rig
        b_pg.page.click(f'[id="{b.w_follow._impl.uuid}"]')
        b_pg.wait_text("following the teacher")
        a.w_k.value = 5500.0                       # as if dragged in the teacher's page
        end = time.time() + 10
        while time.time() < end and b_pg.freq_plot() != solver_freqs(k=5500.0):
            time.sleep(0.05)
        assert b_pg.freq_plot() == solver_freqs(k=5500.0)
        # play and pause, and the time
        a_pg.tab("Lesson")
        a_pg.button("pause")
        end = time.time() + 5
        while time.time() < end and b.playing:
            time.sleep(0.05)
        assert not a.playing and not b.playing
        b_pg.wait_text("paused")
        assert b.t == a.t
        a_pg.button("step")
        a_pg.button("step")
        end = time.time() + 5
        while time.time() < end and b.t != a.t:
            time.sleep(0.05)
        assert b.t == a.t
        b_pg.wait_text(rf"t = {a.t:.2f} s")      # the follower's page shows the teacher's time
        a_pg.button("play")
        end = time.time() + 5
        while time.time() < end and not b.playing:
            time.sleep(0.05)
        time.sleep(0.5)
        assert b.playing and abs(b.t - a.t) < 0.2
        # a take-over is never silent
        b_pg.page.click(f'[id="{b.w_follow._impl.uuid}"]')      # unfollow, then lead with the code
        b_pg.page.locator(".mantine-TextInput-input:visible").first.fill(TEACHER_CODE)
        b_pg.page.keyboard.press("Enter")
        time.sleep(0.3)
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
    end = time.time() + 10
    while time.time() < end and pg_a.freq_plot() != solver_freqs(k=5000.0):
        time.sleep(0.05)
    b_pg, b = open_explorer(servers, browser)
    try:
        assert b_pg.freq_plot() == solver_freqs()               # B starts at Table 1
        a_k = a.rig.k
        thumb = _thumb(b_pg.page, 3700)
        thumb.focus()
        b_pg.page.keyboard.press("ArrowLeft")
        end = time.time() + 10
        target = solver_freqs(k=3600.0)
        while time.time() < end and b_pg.freq_plot() != target:
            time.sleep(0.02)
        assert b_pg.freq_plot() == target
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
    assert pg.page.url.endswith("/doc/conventions.md")
    assert pg.page.inner_text("body").strip() == (ROOT / "docs" / "conventions.md").read_text().strip()
    pg.page.goto(servers["http"] + "/")
    shot(pg.page, "index.png", full_page=True)
    assert pg.errors == [], pg.errors


def test_sweep_page_fig12(servers, browser):
    pg = Page(browser, servers["http"] + "/sweep.html")
    pg.page.wait_for_selector("body[data-ready='1']", timeout=20000)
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
    pg.page.wait_for_selector("body[data-ready='1']", timeout=20000)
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
    pg.page.wait_for_selector("body[data-ready='1']", timeout=60000)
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
        time.sleep(1.0)
        assert pg.outside == [], (url, pg.outside)
        pg.page.close()
