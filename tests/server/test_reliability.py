"""Issue 6: named bad input over the API, malformed files over the API, faults that must lose nothing."""
from __future__ import annotations

import glob
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from cablelink.server.app import create_app
from malformed_inputs import MALFORMED, broken_input
from waiting import BUDGET_S, wait_until

JSON = {"content-type": "application/json"}


def _fields(response):
    return [item.get("field") for item in response.json()["detail"]]


# ------------------------------------------------------------------ named bad input

NAMED = [
    # (label, method path, body (bytes = raw), expected status, field at fault or None)
    ("malformed JSON", "/api/frequencies", b'{"modes": 5,', 422, None),
    ("NaN token", "/api/frequencies", b'{"params": {"EI": NaN}}', 422, "EI"),
    ("Infinity token", "/api/frequencies", b'{"params": {"k": Infinity}}', 422, "k"),
    ("1e400", "/api/frequencies", b'{"params": {"rho": 1e400}}', 422, "rho"),
    ("negative", "/api/frequencies", {"params": {"EI": -1}}, 422, "EI"),
    ("zero length", "/api/frequencies", {"params": {"L": 0}}, 422, "L"),
    ("zero hub stiffness", "/api/frequencies", {"params": {"k_hub": 0}}, 422, "k_hub"),
    ("wrong type", "/api/frequencies", {"params": {"k": "abc"}}, 422, "k"),
    ("boolean as number", "/api/frequencies", {"params": {"cables": 1}}, 422, "cables"),
    ("unknown field", "/api/frequencies", {"params": {"kk": 1}}, 422, "kk"),
    ("unknown top-level field", "/api/frequencies", {"mode": 5}, 422, "mode"),
    ("scenario path", "/api/frequencies", {"scenario": "../../etc/passwd"}, 422, "scenario"),
    ("unknown scenario", "/api/frequencies", {"scenario": "nope"}, 422, "scenario"),
    ("huge modes", "/api/frequencies", {"modes": 10**9}, 422, "modes"),
    ("zero modes", "/api/frequencies", {"modes": 0}, 422, "modes"),
    ("past buckling", "/api/frequencies", {"params": {"T0": 6.0}}, 422, "T0"),
    ("huge num", "/api/sweep", {"param": "k", "start": 0, "stop": 1, "num": 10**9}, 422, "num"),
    ("sweep NaN value", "/api/sweep", b'{"param": "k", "values": [1, NaN]}', 422, "values"),
    ("unknown sweep parameter", "/api/sweep", {"param": "zz", "start": 0, "stop": 1}, 422, "param"),
    ("negative duration", "/api/simulate", {"duration": -1}, 422, "duration"),
    ("huge duration", "/api/simulate", {"duration": 1e9}, 422, "duration"),
    ("unknown profile", "/api/simulate", {"duration": 1, "options": {"profile": "sine"}}, 422, "profile"),
    ("array body", "/api/frequencies", [1, 2], 422, None),
    ("text body", "/api/frequencies", b"hello", 422, None),
]


@pytest.mark.parametrize("label, path, body, status, field", NAMED, ids=[n[0] for n in NAMED])
def test_named_bad_input(client, label, path, body, status, field):
    if isinstance(body, bytes):
        r = client.post(path, content=body, headers=JSON)
    else:
        r = client.post(path, json=body)
    assert r.status_code == status, r.text
    detail = r.json()["detail"]
    assert all(item["reason"] for item in detail)
    if field is not None:
        assert field in _fields(r), r.text


def test_upload_over_the_limit_is_413(client):
    r = client.post("/api/calibrate", files={"manifest": ("m.toml", b"#" * 21_000_000)})
    assert r.status_code == 413


def test_record_file_leaving_the_upload_folder(client):
    manifest = b'scenario = "tang2021-steel"\n[[record]]\nname = "a"\nfile = "../../etc/passwd"\ncables = false\n'
    r = client.post("/api/calibrate", files={"manifest": ("m.toml", manifest)})
    assert r.status_code == 422 and "leaves the manifest's folder" in r.text
    r = client.post("/api/calibrate", files=[("manifest", ("m.toml", manifest)),
                                             ("records", ("../x.csv", b"time_s,tip_m\n0,0\n"))])
    assert r.status_code == 422 and "not a plain name" in r.text


# ------------------------------------------------------------------ malformed files over the API


@pytest.mark.parametrize("case, message", MALFORMED, ids=[c for c, _ in MALFORMED])
def test_malformed_files_over_the_api(client, tmp_path, case, message):
    manifest, extra = broken_input(tmp_path, case)
    effects = extra[1] if extra else "auto"
    records = [("records", (p.name, p.read_bytes())) for p in sorted(manifest.parent.iterdir())
               if p.is_file() and p != manifest]
    r = client.post("/api/calibrate", files=[("manifest", (manifest.name, manifest.read_bytes())), *records],
                    data={"effects": effects})
    assert r.status_code == 422, r.text
    assert message.replace("--effects", "effects") in json.dumps(r.json()["detail"]), r.text


# ------------------------------------------------------------------ faults


def _upload_dirs():
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "cablelink-upload-*")))


def test_client_leaving_mid_upload_leaves_nothing(free_port):
    """A multipart upload cut off half-way: no temp dir, no thread left, the server still answers."""
    import uvicorn

    port = free_port()
    server = uvicorn.Server(uvicorn.Config(create_app(viser_port=None), host="127.0.0.1", port=port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    wait_until("the REST app's server to start", lambda: server.started)
    try:
        import httpx
        # warm up first: the thread pool keeps an idle worker, which is not a leak
        assert httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=10).status_code == 200
        before_dirs, before_threads = _upload_dirs(), threading.active_count()
        for _ in range(5):
            with socket.create_connection(("127.0.0.1", port)) as sock:
                body_len = 5_000_000
                sock.sendall((f"POST /api/calibrate HTTP/1.1\r\nHost: x\r\nContent-Length: {body_len}\r\n"
                              "Content-Type: multipart/form-data; boundary=XX\r\n\r\n"
                              "--XX\r\nContent-Disposition: form-data; name=\"manifest\"; filename=\"m.toml\"\r\n\r\n"
                              ).encode() + b"#" * 200_000)
            # closed with 4.8 MB of the body missing
        assert httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=10).status_code == 200
        # the cut requests' handlers end once their connection is seen closed: until then, dirs and threads
        wait_until("the cut uploads' folders and threads gone", lambda: (sorted(_upload_dirs() - before_dirs),
                                                                         threading.active_count() - before_threads),
                   lambda left: not left[0] and left[1] <= 0)
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def _catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``signum`` (the SigCgt mask of /proc/PID/status)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    except OSError:
        pass
    return False


def test_sigterm_during_calibration_leaves_no_partial_output(tmp_path, root):
    """SIGTERM while `cablelink calibrate` works: exit 143 with its line, and either nothing or a whole answer.

    Each signal is sent only once the CLI's handler is installed (so it falls into main(), not into the
    interpreter's start), at three delays after that; at least one run must have been cut off before it
    wrote its answer, or the fault was never tried (a calibration of this set takes several seconds)."""
    from cablelink.solver.synthetic import generate_set

    synthetic = generate_set(tmp_path / "set", "payload_offset", seed=3)
    out = tmp_path / "answer.json"
    interrupted_mid_work = 0
    for delay in (0.0, 0.5, 1.5):
        proc = subprocess.Popen([sys.executable, "-m", "cablelink.server.cli", "calibrate", str(synthetic.manifest),
                                 "--json", str(out), "--html", str(tmp_path / "report.html")],
                                cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wait_until("the CLI's SIGTERM handler installed (or the process ended)",
                   lambda: (_catches(proc.pid, signal.SIGTERM), proc.poll()), lambda s: s[0] or s[1] is not None,
                   every=0.01)
        assert proc.poll() is None, "the calibration ended before its SIGTERM handler was seen"
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        # the signal arrived while main() ran: its exit status and its one line, no traceback
        assert proc.returncode == 143, (delay, proc.returncode, err[-2000:])
        assert any(line.startswith("cablelink: terminated (SIGTERM)") for line in err.splitlines()), err
        assert "Traceback" not in err, err
        # either nothing, or a whole answer; never a partial file or a temp file beside it
        if out.exists():
            json.loads(out.read_text())
            out.unlink()
        else:
            interrupted_mid_work += 1
        leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]
        assert not leftovers, leftovers
    assert interrupted_mid_work >= 1, "every run had written its answer: no signal fell into the work"


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_gone(pid: int, seconds: float = BUDGET_S) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end and _alive(pid):
        time.sleep(0.1)
    return not _alive(pid)


def test_explorer_process_reports_its_port_and_its_death(free_port):
    """The scene's child process: its real port in /api/health while it runs, null once it died; gone at shutdown."""
    import httpx

    vport = free_port()
    app = create_app(viser_host="127.0.0.1", viser_port=vport)
    with TestClient(app) as c:
        scene = app.state.explorer.scene
        assert c.get("/api/health").json()["viser_port"] == vport
        assert b"<html" in httpx.get(f"http://127.0.0.1:{vport}/", timeout=10).content.lower()
        os.kill(scene.pid, signal.SIGKILL)          # a crash of the scene: the API keeps serving and says so
        # (SIGKILL of a process with threads takes a moment to complete)
        wait_until("/api/health to report no explorer port", lambda: c.get("/api/health").json(),
                   lambda h: h["viser_port"] is None, every=0.1)
        h = c.get("/api/health")
        assert h.status_code == 200 and h.json()["viser_port"] is None
        assert c.post("/api/frequencies", json={"scenario": "tang2021-steel"}).status_code == 200
    # a normal start and stop leaves no process and frees the port
    app = create_app(viser_host="127.0.0.1", viser_port=vport)
    with TestClient(app) as c:
        pid = app.state.explorer.scene.pid
        assert c.get("/api/health").json()["viser_port"] == vport
    assert _wait_gone(pid), f"the scene process {pid} outlived its server"
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", vport))


def test_explorer_process_taken_port_fails_loudly():
    from cablelink.server.scene_process import SceneProcess, SceneStartError

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(SceneStartError, match=f"viser port {port} is taken"):
            SceneProcess(host="127.0.0.1", port=port)


def test_explorer_process_ends_with_its_parent(free_port, root):
    """SIGKILL of `cablelink serve` (no shutdown at all): the scene's process sees its pipe close and ends."""
    import httpx

    port, vport = free_port(), free_port()
    proc = subprocess.Popen([sys.executable, "-m", "cablelink.server.cli", "serve", "--port", str(port), "--viser-port", str(vport),
                             "--log-level", "warning"], cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        def health():
            try:
                return httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).json()
            except httpx.HTTPError as err:
                return f"{type(err).__name__}: {err}"
        wait_until(f"`cablelink serve` to report its explorer on port {vport}", health,
                   lambda h: isinstance(h, dict) and h["viser_port"] == vport, every=0.2)
        children = [int(p) for p in os.listdir("/proc") if p.isdigit() and _parent(int(p)) == proc.pid]
        assert children
    finally:
        proc.kill()
        proc.wait(timeout=10)
    for pid in children:
        assert _wait_gone(pid), f"child {pid} of the killed server is still running"


def _parent(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None
