"""The Dockerfile's install steps, performed for real in a fresh virtual environment (no Docker engine here).

The Dockerfile is parsed; its COPY lines copy from the repository into a
temporary /app, its RUN lines that install (pip, python) run there with the
fresh venv first on PATH, and the installed ``cablelink`` must then compute
Table 2, build the app and answer its HEALTHCHECK. So the image cannot drift from the project.

Offline: the replay installs with no package index at all (``PIP_NO_INDEX``, the machine's pip configuration
ignored), from a local folder holding exactly the files of requirements.lock, each checked against the lock's
hash. So the lock alone builds the image: nothing is resolved, nothing else downloaded. The folder is made once
per lock by ``pip download`` of the lock (the one step that needs PyPI, or pip's cache) and kept in the venv
(``<venv>/cablelink-wheelhouse/<lock digest>``).
"""
from __future__ import annotations

import hashlib
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from waiting import BUDGET_S



def instructions(text: str):
    """(KEYWORD, argument) pairs, continuation lines joined, comments dropped."""
    out, buf = [], ""
    for line in text.splitlines():
        s = line.strip()
        if not buf and (not s or s.startswith("#")):
            continue
        if s.endswith("\\"):
            buf += s[:-1] + " "
            continue
        buf += s
        key, _, arg = buf.partition(" ")
        out.append((key.upper(), arg.strip()))
        buf = ""
    return out


def parse_env(arg: str) -> dict:
    parts = shlex.split(arg)
    if parts and "=" not in parts[0]:
        return {parts[0]: " ".join(parts[1:])}
    return dict(p.split("=", 1) for p in parts)


def test_dockerfile_shape(root):
    dockerfile = root / "Dockerfile"
    ins = instructions(dockerfile.read_text())
    keys = [k for k, _ in ins]
    assert ins[0][0] == "FROM" and "slim" in ins[0][1] and "python:3.11" in ins[0][1]
    # dependencies installed before any code is copied (layer cache)
    first_pip = next(i for i, (k, a) in enumerate(ins) if k == "RUN" and "pip install" in a)
    first_code = next(i for i, (k, a) in enumerate(ins) if k == "COPY" and ("solver" in a or "server" in a))
    assert first_pip < first_code
    # ... from the lock alone, every file's hash checked, nothing resolved
    assert [a for k, a in ins[:first_pip] if k == "COPY"] == ["requirements.lock ./"]
    assert ins[first_pip][1] == "pip install --require-hashes --no-deps -r requirements.lock"
    assert all("--no-deps" in a for k, a in ins if k == "RUN" and "pip install" in a)
    assert all("--no-build-isolation" in a for k, a in ins if k == "RUN" and "pip wheel" in a)
    health = [a for k, a in ins if k == "HEALTHCHECK"]
    assert len(health) == 1 and "http://127.0.0.1:8000/api/health" in health[0] and "urllib" in health[0]
    user = [a for k, a in ins if k == "USER"]
    assert user and user[-1] not in ("root", "0")
    assert keys.index("USER") > max(i for i, (k, _) in enumerate(ins) if k == "RUN")
    expose = " ".join(a for k, a in ins if k == "EXPOSE").split()
    assert {"8000", "8080"} <= set(expose)
    cmd = json.loads(next(a for k, a in ins if k == "CMD"))
    assert cmd[:2] == ["cablelink", "serve"] and "--host" in cmd and cmd[cmd.index("--host") + 1] == "0.0.0.0"
    assert "http" not in dockerfile.read_text().split("FROM", 1)[1].replace("http://127.0.0.1", "")   # no downloads


def wheelhouse(root: Path) -> Path:
    """A folder of exactly the files requirements.lock pins (hash-checked), made once per lock (module docstring)."""
    lock = root / "requirements.lock"
    house = Path(sys.prefix) / "cablelink-wheelhouse" / hashlib.sha256(lock.read_bytes()).hexdigest()[:16]
    if not (house / ".complete").exists():
        part = house.with_name(house.name + ".part")
        shutil.rmtree(part, ignore_errors=True)
        r = subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--require-hashes", "--no-deps", "-r",
                            str(lock), "-d", str(part)], capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, f"pip download of the lock:\n{r.stderr[-2000:]}"
        (part / ".complete").touch()
        shutil.rmtree(house, ignore_errors=True)
        part.rename(house)
    return house


@pytest.mark.slow          # 30 s of CPU: the install steps replayed in a venv
def test_dockerfile_install_steps_in_a_fresh_venv(tmp_path, root, free_port):
    image = tmp_path / "image"        # the image's file system: the Dockerfile's absolute paths live under it
    image.mkdir()
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHONPATH", "CABLELINK_", "PIP_"))}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(venv)
    # offline: no index, no configuration of this machine, only the lock's files
    env.update(PIP_NO_INDEX="1", PIP_FIND_LINKS=str(wheelhouse(root)), PIP_CONFIG_FILE=os.devnull)
    workdir = image
    ran = []
    for key, arg in instructions((root / "Dockerfile").read_text()):
        if key == "ENV":
            env.update(parse_env(arg))
        elif key == "WORKDIR":
            workdir = image / arg.lstrip("/")
            workdir.mkdir(parents=True, exist_ok=True)
        elif key == "COPY":
            *srcs, dst = shlex.split(arg)
            for src in srcs:
                source = root / src
                target = workdir / dst if not dst.startswith("/") else image / dst.lstrip("/")
                if source.is_dir():
                    shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
                                    dirs_exist_ok=True)
                else:
                    target = target / source.name if dst.endswith("/") or target.is_dir() else target
                    target.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(source, target)
        elif key == "RUN" and ("pip " in arg or arg.startswith("python")):
            r = subprocess.run(["bash", "-c", arg], cwd=workdir, env=env, capture_output=True, text=True, timeout=240)
            assert r.returncode == 0, f"RUN {arg}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
            ran.append(arg)
    assert len(ran) >= 2
    # the wheel was installed, not the sources: the package lives in site-packages and the build folder is gone
    probe = subprocess.run([str(venv / "bin" / "python"), "-c", "import cablelink.solver, cablelink.server.app as a; "
                            "print(cablelink.solver.__file__); print(a.STATIC_DIR)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0, probe.stderr
    solver_file, static_dir = probe.stdout.split()
    assert "site-packages" in solver_file and Path(static_dir, "index.html").is_file()
    assert not (image / "build").exists()
    # the installed command, run from elsewhere, as the image's user would
    cablelink = venv / "bin" / "cablelink"
    r = subprocess.run([str(cablelink), "freq", "--scenario", "tang2021-steel", "--json", "-"], cwd=tmp_path,
                       env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    a = json.loads(r.stdout)
    assert f"{a['with_cables_hz'][0]:.3f}" == "2.724" and f"{a['without_cables_hz'][0]:.3f}" == "1.045"
    r = subprocess.run([str(cablelink), "serve", "--help"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0 and "--viser-port" in r.stdout
    # `cablelink serve` of the image: pages, plotly, API and the 3D scene answer; Ctrl-C stops both
    port, vport = free_port(), free_port()
    proc = subprocess.Popen([str(cablelink), "serve", "--port", str(port), "--viser-port", str(vport)], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        health = _wait_json(f"http://127.0.0.1:{port}/api/health")
        assert health["viser_port"] == vport
        assert b"cablelink" in _get(f"http://127.0.0.1:{port}/")
        assert len(_get(f"http://127.0.0.1:{port}/vendor/plotly.min.js")) > 1_000_000
        assert b"names, units and public contracts" in _get(f"http://127.0.0.1:{port}/doc/conventions.md")
        assert b"<html" in _get(f"http://127.0.0.1:{vport}/").lower()
        req = urllib.request.Request(f"http://127.0.0.1:{port}/api/frequencies", method="POST",
                                     data=b'{"scenario": "tang2021-copper"}', headers={"content-type": "application/json"})
        ans = json.loads(urllib.request.urlopen(req, timeout=10).read())
        assert ans["with_cables_hz"][0] == pytest.approx(2.003453, rel=1e-5)
        # the image's HEALTHCHECK, run as Docker runs it (a shell command in the container), on this port
        check = next(a for k, a in instructions((root / "Dockerfile").read_text()) if k == "HEALTHCHECK")
        command = check.split(" CMD ", 1)[1].replace("127.0.0.1:8000", f"127.0.0.1:{port}")
        r = subprocess.run(["sh", "-c", command], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            pytest.fail("serve did not stop on Ctrl-C:\n" + out[-2000:])
    assert proc.returncode == 0, out[-2000:]
    for p in (port, vport):
        with socket.socket() as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # TIME_WAIT is fine, a listener is not
            s.bind(("127.0.0.1", p))         # both ports are free again


def _get(url: str) -> bytes:
    return urllib.request.urlopen(url, timeout=10).read()


def _wait_json(url: str, timeout: float = BUDGET_S):
    end = time.monotonic() + timeout
    while True:
        try:
            return json.loads(_get(url))
        except OSError as err:
            if time.monotonic() > end:
                raise AssertionError(f"waited {timeout:g} s for {url} to answer; last seen: {err!r}") from err
            time.sleep(0.2)
