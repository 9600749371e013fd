"""Issue 16: the classroom server's fault table (docs/faults.md), each fault tried for real.

Every test names the fault, causes it (a signal, a full disk, a flood, a cut connection) and checks
what must hold: nothing lost, nothing left behind (no temporary folder or file, no zombie process),
every other client served.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from cablelink.server.app import create_app
from waiting import BUDGET_S, await_until, load_factor, wait_until

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _state(pid: int) -> str | None:
    """The process's state letter (R, S, Z, ...), None when it no longer exists."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return None


def _wait_health(c, what: str, predicate):
    """/api/health's answer once ``predicate`` holds for it (``what`` says which state)."""
    return wait_until(f"/api/health to say {what}", lambda: c.get("/api/health").json(), predicate)


# --------------------------------------------------------------------------- the scene killed


def test_scene_killed_is_restarted_and_health_says_degraded_meanwhile():
    import httpx

    vport = _free_port()
    app = create_app(viser_host="127.0.0.1", viser_port=vport)
    with TestClient(app) as c:
        scene = app.state.explorer.scene
        first = scene.pid
        h = c.get("/api/health").json()
        assert (h["status"], h["viser_port"], h["scene_restarts"], h["reason"]) == ("ok", vport, 0, None)
        killed_at = time.time()
        os.kill(first, signal.SIGKILL)
        # (at first only "not running"; a moment later the supervisor knows the cause)
        down = _wait_health(c, "the scene ended", lambda h: h["status"] == "degraded" and "ended" in h["reason"])
        assert down["status"] == "degraded" and down["viser_port"] is None
        assert "SIGKILL" in down["reason"] and str(first) in down["reason"], down["reason"]
        # the REST API keeps serving while the scene is down
        assert c.post("/api/frequencies", json={"scenario": "tang2021-steel"}).status_code == 200
        up = _wait_health(c, "ok again", lambda h: h["status"] == "ok")
        restarted_after = time.time() - killed_at
        assert up["viser_port"] == vport and up["scene_restarts"] == 1 and up["reason"] is None
        # the goal is 5 s on a machine with its cores free: a process started under load takes load-times longer
        goal = 5.0 * load_factor()
        assert restarted_after < goal, f"restarted after {restarted_after:.1f} s (goal: within {goal:.1f} s)"
        assert scene.pid != first and _state(first) is None      # reaped, not a zombie
        assert b"<html" in httpx.get(f"http://127.0.0.1:{vport}/", timeout=10).content.lower()
        # dying young again: the next restart waits longer (backoff), and says so
        os.kill(scene.pid, signal.SIGKILL)
        down = _wait_health(c, "the scene ended again", lambda h: h["status"] == "degraded" and "ended" in h["reason"])
        assert "restarting in 1.0 s" in down["reason"], down["reason"]
        up = _wait_health(c, "ok again", lambda h: h["status"] == "ok")
        assert up["scene_restarts"] == 2 and up["viser_port"] == vport
        last = scene.pid
    assert _state(last) is None, "the scene's process outlived the server's shutdown"


@pytest.mark.browser
def test_browser_comes_back_by_itself_after_the_scene_is_killed():
    """Watched from a real browser: the page reconnects to the restarted scene and shows a working explorer."""
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.skip("no Debian chromium")
    vport = _free_port()
    app = create_app(viser_host="127.0.0.1", viser_port=vport)
    with TestClient(app) as c, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            page.set_default_timeout(1000 * BUDGET_S)
            sockets = []
            page.on("websocket", lambda ws: sockets.append(ws))
            page.goto(f"http://127.0.0.1:{vport}/")
            page.wait_for_selector("text=hover a control for its meaning", timeout=1000 * BUDGET_S)   # the header
            page.wait_for_selector(".js-plotly-plot", timeout=1000 * BUDGET_S)
            assert len(sockets) == 1
            os.kill(app.state.explorer.scene.pid, signal.SIGKILL)
            _wait_health(c, "the scene down", lambda h: h["status"] == "degraded")
            _wait_health(c, "the scene up again", lambda h: h["status"] == "ok")

            def reconnections():
                page.wait_for_timeout(200)            # playwright delivers the page's events while it waits
                return len(sockets)

            wait_until("the page to open a second websocket (reconnect)", reconnections, lambda n: n >= 2, every=0.0)
            # a working explorer again: the new scene's controls and its frequency plot (Table 2's 2.724 Hz)
            page.wait_for_selector("text=hover a control for its meaning", timeout=1000 * BUDGET_S)   # the header
            wait_until("Table 2's 2.724224 Hz in the new scene's plots",
                       lambda: page.evaluate("() => Array.from(document.querySelectorAll('.js-plotly-plot'))"
                                             ".flatMap(d => (d.data || []).flatMap(t => t.y || []))"),
                       lambda values: any(abs(v - 2.724224) < 1e-5 for v in values), every=0.2)
        finally:
            browser.close()


# --------------------------------------------------------------------------- a job worker killed


def test_job_worker_killed_answers_503_then_serves_again(tmp_path):
    from cablelink.server.api import deps
    from cablelink.solver.synthetic import generate_set

    synthetic = generate_set(tmp_path / "set", "payload_offset", seed=3)     # a calibration of some seconds
    files = [("manifest", ("manifest.toml", synthetic.manifest.read_bytes(), "application/toml"))]
    files += [("records", (p.name, p.read_bytes(), "text/csv")) for p in sorted((tmp_path / "set").glob("*.csv"))]
    app = create_app(viser_port=None)
    with TestClient(app) as c:
        assert c.post("/api/simulate", json={"scenario": "tang2021-steel", "duration": 1}).status_code == 200
        pool = deps._process_pool()
        result = {}
        worker = threading.Thread(target=lambda: result.update(r=c.post("/api/calibrate", files=files)))
        worker.start()
        wait_until("the calibration handed to a worker", lambda: len(pool._pending_work_items), every=0.01)
        assert worker.is_alive(), "the job ended before the fault could be tried"
        victims = list(pool._processes)
        for pid in victims:
            os.kill(pid, signal.SIGKILL)
        worker.join(60)
        r = result["r"]
        assert r.status_code == 503 and "retry" in r.json()["detail"], r.text
        assert r.headers.get("retry-after") == "1"
        again = c.post("/api/simulate", json={"scenario": "tang2021-steel", "duration": 1})
        assert again.status_code == 200 and again.json()["time_s"]
    for pid in victims:
        assert _state(pid) is None, f"killed worker {pid} left as a zombie"


# --------------------------------------------------------------------------- SIGTERM


@pytest.mark.slow          # 6.0 s (5.9 s of CPU) on 2 quiet cores, 2026-12-24
def test_sigterm_during_a_simulation_csv_write_leaves_the_whole_file_or_none(tmp_path):
    out = tmp_path / "run.csv"
    rows = 60 * 5000 + 1
    outcomes = set()
    for delay in (0.8, 1.4, 2.0, 2.6):
        proc = subprocess.Popen([sys.executable, "-m", "cablelink.server.cli", "simulate", "--scenario", "tang2021-steel",
                                 "--duration", "60", "--fs", "5000", "--csv", str(out)],
                                cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        end = time.time() + delay
        while time.time() < end and proc.poll() is None:
            time.sleep(0.01)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        outcomes.add(proc.returncode)
        if proc.returncode == 143:
            assert "terminated" in err and "Traceback" not in err, err
        if out.exists():                  # the whole file: every row of the 60 s at 5 kHz
            with out.open() as fh:
                assert sum(1 for _ in fh) == rows + 1
            out.unlink()
        leftovers = [p.name for p in tmp_path.iterdir()]
        assert not leftovers, f"left behind after SIGTERM at {delay} s: {leftovers}"
    assert 143 in outcomes, "no run was interrupted: the fault was not tried"


def _upload_server(tmp: Path):
    port = _free_port()
    env = dict(os.environ, TMPDIR=str(tmp))
    code = ("import uvicorn; from cablelink.server.app import create_app; "
            f"uvicorn.run(create_app(viser_port=None), host='127.0.0.1', port={port}, log_level='warning', "
            "timeout_graceful_shutdown=5)")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    import httpx

    def health():
        try:
            return httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code
        except httpx.HTTPError as err:
            return f"{type(err).__name__}: {err}"
    try:
        wait_until(f"the upload server on port {port} to answer /api/health", health, lambda s: s == 200, every=0.1)
    except AssertionError:
        proc.kill()
        raise
    return proc, port


@pytest.mark.slow          # it waits out the server's 5 s graceful time by design: 8-12 s
def test_sigterm_during_an_upload_stops_the_server_and_leaves_nothing(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc, port = _upload_server(tmp)
    try:
        manifest = (ROOT / "scenarios" / "tang2021-experiment.toml").read_bytes()
        boundary = "cablelinkfault"
        part = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"manifest\"; filename=\"m.toml\"\r\n"
                f"Content-Type: application/toml\r\n\r\n").encode() + manifest + b"\r\n"
        padding = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"records\"; filename=\"big.csv\"\r\n"
                   f"Content-Type: text/csv\r\n\r\n").encode() + b"time_s,tip_m\n" + b"0,0\n" * 1_000_000
        body = part + padding + f"\r\n--{boundary}--\r\n".encode()
        with socket.create_connection(("127.0.0.1", port)) as s:
            s.sendall((f"POST /api/calibrate HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                       f"boundary={boundary}\r\nContent-Length: {len(body)}\r\n\r\n").encode())
            s.sendall(body[: len(body) // 2])       # half of a 4 MB upload, then the server is told to stop
            time.sleep(0.5)
            proc.send_signal(signal.SIGTERM)
            signalled = time.time()
            proc.wait(timeout=30)                   # a graceful stop that does not wait for the rest forever
            stopped_after = time.time() - signalled
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    # the request in flight is given the graceful time (5 s here), then cancelled (uvicorn logs it)
    assert stopped_after < 15, f"stopped {stopped_after:.1f} s after SIGTERM"
    assert "graceful shutdown exceeded" in proc.stderr.read()
    assert list(tmp.iterdir()) == [], "the upload left files behind"


# --------------------------------------------------------------------------- a full disk


@pytest.fixture
def small_disk(tmp_path):
    """A 64 kB tmpfs: a real 'No space left on device' (needs root, as CI and the dev machines have)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                                           capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (not root)")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_output_disk_full_is_one_line_and_no_partial_file(small_disk):
    out = small_disk / "run.csv"
    r = subprocess.run([sys.executable, "-m", "cablelink.server.cli", "simulate", "--scenario", "tang2021-steel",
                        "--duration", "2", "--csv", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and "No space left on device" in lines[0], r.stderr
    assert list(small_disk.iterdir()) == [], "a partial or temporary file was left on the full disk"


# --------------------------------------------------------------------------- visitors


def test_clients_over_the_limit_are_told_and_the_others_served():
    """max_clients: the browser over the limit sees 'full'; a websocket message over the size limit is refused."""
    import asyncio

    import websockets

    from cablelink.server import scene as scene_mod

    vport = _free_port()
    hub = scene_mod.ExplorerServer(host="127.0.0.1", port=vport, max_clients=1)
    try:
        def plain(raw: bytes) -> bytes:
            """viser 1.1 sends message batches zstd-compressed after a small header."""
            import zstandard
            start = raw.find(b"\x28\xb5\x2f\xfd")
            if start < 0:
                return raw
            return zstandard.ZstdDecompressor().decompressobj().decompress(raw[start:])

        async def drain(ws, seen: list):
            try:
                async for raw in ws:
                    seen.append(plain(raw if isinstance(raw, bytes) else raw.encode()))
            except websockets.ConnectionClosed as closed:
                seen.append(closed)

        async def visit():
            import viser
            from viser._messages import ViewerCameraMessage
            import msgspec

            camera = msgspec.msgpack.encode(ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.3, -0.9, 0.9), fov=1.0, near=0.01, far=100.0, image_height=720,
                image_width=1280, look_at=(0.3, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0)).as_serializable_dict([]))
            proto = f"viser-v{viser.__version__}"
            async with websockets.connect(f"ws://127.0.0.1:{vport}", subprotocols=[proto], max_size=None) as first:
                got_first: list = []
                task_first = asyncio.create_task(drain(first, got_first))
                await first.send(camera)
                await await_until("the first visitor's explorer", lambda: len(hub.clients), every=0.1)
                assert len(hub.clients) == 1
                async with websockets.connect(f"ws://127.0.0.1:{vport}", subprotocols=[proto], max_size=None) as second:
                    got_second: list = []
                    task_second = asyncio.create_task(drain(second, got_second))
                    await second.send(camera)
                    await await_until("'classroom explorer is full' sent to the second visitor",
                                      lambda: [m[:80] for m in got_second if isinstance(m, bytes)],
                                      lambda ms: any(b"classroom explorer is full" in m for m in got_second
                                                     if isinstance(m, bytes)), every=0.1)
                    assert len(hub.clients) == 1 and hub.refused == 1
                    task_second.cancel()
                # a message over the size limit closes only that connection, with "message too big"
                await first.send(b"\0" * (scene_mod.MAX_MESSAGE_BYTES + 1))
                await asyncio.wait_for(task_first, BUDGET_S)
                closed = got_first[-1]
                assert isinstance(closed, websockets.ConnectionClosed), closed
                assert closed.rcvd is not None and closed.rcvd.code == 1009, closed

        asyncio.run(visit())
    finally:
        hub.stop()


def test_bad_max_viewers_is_a_usage_error(capsys):
    from cablelink.server.cli import main

    assert main(["serve", "--max-viewers", "0"]) == 2
    assert "--max-viewers: must be a whole number >= 1, got 0" in capsys.readouterr().err


# --------------------------------------------------------------------------- browsers: a flood, a close mid-animation


@pytest.fixture
def scene_and_browser():
    """The explorer in this process (its per-browser state readable) and Debian's Chromium."""
    from playwright.sync_api import sync_playwright

    from cablelink.server.scene import ExplorerServer

    if not Path(CHROMIUM).exists():
        pytest.skip("no Debian chromium")
    vport = _free_port()
    hub = ExplorerServer(host="127.0.0.1", port=vport)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            try:
                yield hub, browser, f"http://127.0.0.1:{vport}/"
            finally:
                browser.close()
    finally:
        hub.stop()


def _open(browser, url, hub, count, sent=None):
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    page.set_default_timeout(1000 * BUDGET_S)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    if sent is not None:            # every websocket message this browser sends
        page.on("websocket", lambda ws: ws.on("framesent", lambda f: sent.append(f)))
    page.goto(url)
    wait_until(f"{count} explorers in the hub", lambda: len(hub.clients), lambda n: n >= count, every=0.1)
    page.wait_for_selector('.mantine-Slider-thumb[role=slider][aria-valuenow="3700"]', timeout=1000 * BUDGET_S)
    return page, errors


def test_a_flood_of_500_slider_events_is_coalesced_and_costs_the_others_nothing():
    """One browser sends 500 slider updates in one second (a stuck key, a script): its updates are
    coalesced (a few computations, the last value the one computed) and another browser is served."""
    import asyncio

    import msgspec
    import viser
    import websockets
    from viser._messages import GuiUpdateMessage, ViewerCameraMessage

    from cablelink.server.scene import ExplorerServer

    vport = _free_port()
    hub = ExplorerServer(host="127.0.0.1", port=vport)
    camera = msgspec.msgpack.encode(ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.3, -0.9, 0.9), fov=1.0, near=0.01, far=100.0, image_height=720,
        image_width=1280, look_at=(0.3, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0)).as_serializable_dict([]))

    def update(handle, value) -> bytes:
        return msgspec.msgpack.encode(GuiUpdateMessage(uuid=handle._impl.uuid, updates={"value": value})
                                      .as_serializable_dict([]))

    async def drain(ws):
        try:
            async for _ in ws:
                pass
        except websockets.ConnectionClosed:
            pass

    async def visit():
        proto = f"viser-v{viser.__version__}"
        async with websockets.connect(f"ws://127.0.0.1:{vport}", subprotocols=[proto], max_size=None) as a, \
                websockets.connect(f"ws://127.0.0.1:{vport}", subprotocols=[proto], max_size=None) as b:
            drains = [asyncio.create_task(drain(ws)) for ws in (a, b)]
            for ws in (a, b):
                await ws.send(camera)
            await await_until("two explorers in the hub", lambda: len(hub.clients), lambda n: n >= 2, every=0.1)
            flooder, calm = (hub.clients[i] for i in sorted(hub.clients))
            await await_until("both explorers computed, the flooder idle",
                              lambda: (flooder.rig is not None, calm.rig is not None, flooder._recomputing),
                              lambda s: s[0] and s[1] and not s[2], every=0.1)
            before = flooder.recomputes
            values = [1000.0 + 10.0 * i for i in range(500)]
            t0 = time.time()
            for i, v in enumerate(values):
                await a.send(update(flooder.w_k, v))
                if i % 50 == 49:
                    await asyncio.sleep(0.1)            # 500 messages in about one second
            flood_s = time.time() - t0
            # meanwhile the other browser moves its own slider: served promptly
            t_calm = time.time()
            await b.send(update(calm.w_k, 4200.0))
            await await_until("the other browser's k = 4200 computed", lambda: calm.rig.k, lambda k: k == 4200.0,
                              every=0.01)
            calm_s = time.time() - t_calm
            await await_until(f"the flood's last k = {values[-1]:g} computed",
                              lambda: (flooder.rig.k, flooder._recomputing),
                              lambda s: s[0] == values[-1] and not s[1])
            for d in drains:
                d.cancel()
            return flooder.rig.k, flooder.recomputes - before, flood_s, calm.rig.k, calm_s

    try:
        k_last, runs, flood_s, k_calm, calm_s = asyncio.run(visit())
    finally:
        hub.stop()
    print(f"flood: 500 updates in {flood_s:.2f} s -> {runs} computations; the other browser's update "
          f"computed in {1e3 * calm_s:.0f} ms")
    assert k_last == 1000.0 + 10.0 * 499, "the flood's last value is not the one computed"
    goal = 5.0 * load_factor()              # 5 s with the cores free: load-times longer on a loaded machine
    assert k_calm == 4200.0 and calm_s < goal, f"the other browser's update took {calm_s:.1f} s (goal {goal:.1f} s)"
    assert runs < 100, f"{runs} computations for 500 updates: not coalesced"


@pytest.mark.browser
def test_a_browser_closing_mid_animation_leaves_the_others_animating(scene_and_browser):
    hub, browser, url = scene_and_browser
    leaver, _ = _open(browser, url, hub, 1)
    stayer, stayer_errors = _open(browser, url, hub, 2)
    staying = next(e for e in hub.clients.values() if e.client.client_id == max(hub.clients))
    times = {e: e.t for e in hub.clients.values()}
    wait_until("both explorers animating the manoeuvre", lambda: [e.t for e in times],
               lambda now: all(t != times[e] for e, t in zip(times, now)))
    leaver.close()                           # in the middle of a frame, as a student closing the tab
    wait_until("one explorer left in the hub", lambda: len(hub.clients), lambda n: n == 1)
    assert list(hub.clients.values()) == [staying]
    t_before = staying.t
    wait_until("the remaining browser still animating", lambda: staying.t, lambda t: t != t_before)
    assert hub._thread.is_alive()
    assert not stayer_errors
