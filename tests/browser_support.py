"""What the browser tests share: the servers and the browser (fixtures), a recorded page, the rendered rig.

The REST app under uvicorn and the viser scene on free 127.0.0.1 ports, both in the test's process so the
tests can read the scene's per-browser state; Debian's Chromium (its binary found on the PATH) driven by
playwright's ``executable_path`` (never ``playwright install``). The fixtures ``servers`` and ``browser``
reach every browser test through tests/server/conftest.py; the rest is imported by name.
"""
from __future__ import annotations

import io
import math
import os
import re
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from waiting import BUDGET_S, wait_until

ROOT = Path(__file__).resolve().parents[1]
SHOTS = ROOT / "docs" / "screenshots"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"      # Debian's package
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
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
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
    wait_until("the REST app's server to start", lambda: server.started)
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
        self.page.set_default_timeout(1000 * BUDGET_S)      # playwright's own waits (click, hover: 30 s) too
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

    def wait_plots(self, timeout=BUDGET_S):
        return wait_until("the frequency plot (with cables) in the page", self.freq_plot, lambda p: p and p[1],
                          timeout, every=0.1)

    def wait_plot(self, target, timeout=BUDGET_S):
        """Until the frequency plot in the page is ``target`` ([without cables, with cables], solver_freqs)."""
        return wait_until(f"the frequency plot to show {target}", self.freq_plot, lambda p: p == target, timeout)

    def text(self):
        return self.page.inner_text("body")

    def wait_text(self, pattern, timeout=BUDGET_S):
        wait_until(f"{pattern!r} in the page", self.text, lambda text: re.search(pattern, text), timeout)

    def painted(self):
        """Two animation frames of the page: what it has received is on the canvas (the second frame starts
        after the first has been painted)."""
        self.page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")

    def wait_drawn(self, e, timeout=BUDGET_S):
        """Until the page shows the frame the explorer drew last, painted: the status line goes in the same
        batch as the scene's objects, after them, so once the page shows it the objects have arrived."""
        line = e.status.content.split("\n")[0]
        wait_until(f"the page's status line {line!r}", self.text, lambda text: line in text, timeout)
        self.painted()

    def close_notifications(self, wait=3.0):
        """Close viser's notices (the software-WebGL warning of a GPU-less Chromium covers the scene)."""
        end = time.time() + wait
        while True:                 # at least once: with wait=0, the notices shown now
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
            if time.time() >= end:
                return
            time.sleep(0.2)

    def tab(self, name):
        tab = self.page.get_by_role("tab", name=name)
        tab.click()
        wait_until(f"the tab {name!r} selected", lambda: tab.get_attribute("aria-selected"), lambda v: v == "true")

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
    def new():
        return [e for e in explorers(servers) if e not in before]
    return wait_until("the new page's explorer with its mode shapes", new,
                      lambda found: found and found[0].shapes is not None, every=0.1)[0]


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
    plots = page.locator(".js-plotly-plot").all()
    for plot in plots:
        plot.hover()
    wait_until(f"a mode bar in each of the {len(plots)} plots",
               lambda: page.evaluate("() => document.querySelectorAll('.js-plotly-plot .modebar').length"),
               lambda n: n >= len(plots))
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


def framing_state(pg: Page, e) -> dict:
    """The canvas's aspect in the page, the camera the browser reported and the explorer's last framing."""
    w, h = pg.page.evaluate("() => { const c = document.querySelector('canvas'); return [c.clientWidth, c.clientHeight]; }")
    cam, framed = e.client.camera, e.objects.framed
    return {"canvas_aspect": w / h if h else None, "camera_aspect": float(cam.aspect),
            "camera_position": [round(float(x), 4) for x in cam.position],
            "framed_aspect": None if framed is None else framed[0],
            "framed_position": None if framed is None else [round(float(x), 4) for x in framed[1]]}


def is_framed(s: dict) -> bool:
    return s["canvas_aspect"] is not None and s["framed_aspect"] is not None \
        and abs(s["camera_aspect"] / s["canvas_aspect"] - 1) < 0.03 \
        and abs(s["framed_aspect"] / s["camera_aspect"] - 1) < 0.03 \
        and np.allclose(s["camera_position"], s["framed_position"], atol=1e-3)


def wait_framed(pg: Page, e, seconds: float = BUDGET_S) -> None:
    """Until the browser's camera is the explorer's framing for the canvas's real aspect: the pixel tests
    project with the camera the browser reports, and a reframe in the middle of them moves every cable."""
    wait_until("the browser's camera on the explorer's framing for the canvas's aspect",
               lambda: framing_state(pg, e), is_framed, seconds, every=0.1)


def rendered_cables(pg: Page, e):
    """(states from the page's status line, looks from the rendered pixels, image) at one moment, or None
    when the status changed while the screenshot was taken."""
    pg.close_notifications(wait=0)   # a notice shown since (viser's, on a GPU-less Chromium) covers the cables
    before = status_states(pg.text())
    pg.painted()                # the canvas painted since the status was read: it shows that state or a later one
    img = pg.canvas_image()
    after = status_states(pg.text())
    if before != after:
        return None
    return before, (cable_look(img, e, 0), cable_look(img, e, 1)), img


def rendered_cables_held(pg: Page, e, timeout: float = BUDGET_S):
    """(states, looks, image) of a moment within one state of the cables while playing, or None when the
    explorer drew a swap meanwhile.

    Waits on the explorer's own state, not on a clock: its swap count (:attr:`SceneObjects.swaps`) and the
    states it drew are read, the page's status line is waited for until it shows those states, the canvas
    painted and taken, and the swap count read again. Unchanged, every frame the page got from before its
    status showed the states until after the screenshot is of that one state, however long a software
    rendering takes under load (a status read before and after could not tell a swap and a swap back).
    """
    pg.close_notifications(wait=0)   # a notice shown since (viser's, on a GPU-less Chromium) covers the cables
    swaps, states = e.objects.swaps, tuple(e.cable_states)
    try:
        wait_until(f"the page's status showing the cables {states} the explorer drew",
                   lambda: (status_states(pg.text()), e.objects.swaps),
                   lambda seen: seen[0] == states or seen[1] != swaps, timeout, every=0.05)
    except AssertionError:
        return None
    pg.painted()
    img = pg.canvas_image()
    after = status_states(pg.text())
    if e.objects.swaps != swaps or after != states:
        return None
    return states, (cable_look(img, e, 0), cable_look(img, e, 1)), img


def one_cable_stretch(run, taut: int) -> int:
    """The frame in the middle of the run's longest stretch of frames with cable ``taut`` (1 or 2) taut and the
    other slack: where a slowly playing clock stays longest in one state with the cables apart."""
    T_taut, T_slack = (run.frame_T1, run.frame_T2) if taut == 1 else (run.frame_T2, run.frame_T1)
    apart = np.concatenate([[0], ((T_taut > 0.3) & (T_slack == 0)).astype(int), [0]])
    starts, ends = np.flatnonzero(np.diff(apart) == 1), np.flatnonzero(np.diff(apart) == -1)
    assert starts.size, f"no frame of the run with cable {taut} taut and the other slack"
    longest = int(np.argmax(ends - starts))
    return int((starts[longest] + ends[longest]) // 2)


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
        wait_until(f"the explorer at frame {i} (t = {run.frame_t[i]:.4f} s) after the page's step",
                   lambda: e.t, lambda t: abs(t - float(run.frame_t[i])) < 1e-3)
        pg.wait_drawn(e)
        states, looks, _ = rendered_cables(pg, e)     # paused: nothing changes during the screenshot
        assert "paused" in pg.text()
        assert states == looks and looks[0] != looks[1], (states, looks, e.t)
