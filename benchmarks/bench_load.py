"""Load benchmark of the explorer (issue 5).

1. The machine's own floor: how late a bare 1 ms asyncio sleep wakes up.
2. ``/api/frequencies``, closed loop (8 clients): the most it serves.
3. ``/api/frequencies`` open loop at a fixed rate (220 req/s; latency from each request's scheduled
   start, no coordinated omission), goal >= 200 req/s with p99 <= 50 ms: every request a new rig,
   and 80 rigs repeated (a class on the same presets); beside them, in interleaved slices, the PEER:
   a bare HTTP server answering fixed bytes of the same size with no framework (what this machine
   and this load client allow any server). The ratio of the p99s and the CPU per request of each
   are printed.
4. 20 simultaneous raw viser websocket clients, each animating the manoeuvre at 30 fps (the server
   animates every connected browser): the server's CPU (goal: under one core), the frames and bytes
   each client receives.
5. Phase 3 again while the 20 viser clients animate (from a load process of their own).

The server is ``cablelink serve`` in a subprocess on free 127.0.0.1 ports; its CPU (the REST
process, the explorer's scene process and the job workers) is read from /proc. Usage:
``python benchmarks/bench_load.py [--clients 20] [--seconds 10] [--slice 2] [--rate 220]``.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

import httpx
import msgspec
import numpy as np
import websockets

ROOT = Path(__file__).resolve().parent.parent
TICK = os.sysconf("SC_CLK_TCK")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def process_tree(pid: int) -> list[int]:
    """The process and all its descendants (the explorer's scene process, the heavy-job workers)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                ppid = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue                        # ended while we read
            children.setdefault(ppid, []).append(int(entry))
    tree, todo = [], [pid]
    while todo:
        p = todo.pop()
        tree.append(p)
        todo.extend(children.get(p, []))
    return tree


def cpu_seconds(pid: int, *, tree: bool = True) -> float:
    """User + system CPU of the server: the process, its threads and (``tree``) its child processes [s]."""
    total = 0.0
    for p in (process_tree(pid) if tree else [pid]):
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / TICK
    return total


def start_server(port: int, vport: int, env: dict | None = None) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "cablelink.server.cli", "serve", "--port", str(port), "--viser-port", str(vport),
                             "--log-level", "warning"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env)
    end = time.time() + 30
    while time.time() < end:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("server did not start")


async def rest_load(port: int, seconds: float, concurrency: int) -> dict:
    url = f"http://127.0.0.1:{port}/api/frequencies"
    lat: list[float] = []
    bodies = [{"scenario": "tang2021-steel", "params": {"k": float(k)}, "modes": 5} for k in range(1000, 9000, 100)]
    stop = time.perf_counter() + seconds
    errors = 0

    async def worker(i: int, client: httpx.AsyncClient):
        nonlocal errors
        n = i
        while time.perf_counter() < stop:
            t0 = time.perf_counter()
            r = await client.post(url, json=bodies[n % len(bodies)])
            lat.append(time.perf_counter() - t0)
            errors += r.status_code != 200
            n += concurrency

    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    async with httpx.AsyncClient(limits=limits, timeout=10) as client:
        await client.post(url, json=bodies[0])                     # warm up
        t0 = time.perf_counter()
        await asyncio.gather(*(worker(i, client) for i in range(concurrency)))
        wall = time.perf_counter() - t0
    a = np.array(lat) * 1e3
    return {"requests": len(lat), "errors": errors, "req_per_s": len(lat) / wall,
            "p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}


def content_length(head: bytes) -> int:
    """The Content-Length of an HTTP/1.1 head (0 if it has none)."""
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            return int(line.split(b":", 1)[1])
    return 0


class RawConnection:
    """A minimal HTTP/1.1 keep-alive client (asyncio streams): the load generator must cost far less CPU
    than the server it measures, which httpx does not on a 2-core machine."""

    def __init__(self, port: int):
        self.port = port

    async def open(self):
        self.reader, self.writer = await asyncio.open_connection("127.0.0.1", self.port)
        return self

    async def post_json(self, path: str, body: bytes) -> tuple[int, bytes]:
        self.writer.write(b"POST %s HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                          b"Content-Length: %d\r\n\r\n%s" % (path.encode(), len(body), body))
        head = await self.reader.readuntil(b"\r\n\r\n")
        status = int(head.split(b" ", 2)[1])
        return status, await self.reader.readexactly(content_length(head))

    def close(self):
        self.writer.close()


async def rest_open_loop(port: int, seconds: float, rate: float, unique: bool, connections: int = 32) -> dict:
    """Requests started at a fixed rate whatever the answers do (no coordinated omission): latency from
    each request's scheduled start, waiting for a free connection included. ``unique``: every request
    a new rig (no cache hits); otherwise 80 rigs repeated, as a class on the same presets."""
    n = int(seconds * rate)
    lat: list[float] = []
    errors = 0
    salt = time.time() % 1.0
    pool: asyncio.Queue = asyncio.Queue()
    conns = [await RawConnection(port).open() for _ in range(connections)]
    for c in conns:
        await c.post_json("/api/frequencies", b"{}")
        pool.put_nowait(c)

    async def one(i: int, when: float, body: bytes):
        nonlocal errors
        conn = await pool.get()
        try:
            status, _ = await conn.post_json("/api/frequencies", body)
        finally:
            pool.put_nowait(conn)
        lat.append(time.perf_counter() - when)
        errors += status != 200

    # Each request is started at its time by one launcher (creating all of them up front made the
    # client itself late by up to 50 ms in the first second, which the latencies then counted).
    tasks = []
    t0 = time.perf_counter() + 0.05
    for i in range(n):
        k = 1000.0 + (i + salt) * 0.37 if unique else float(1000 + 100 * (i % 80))
        body = json.dumps({"scenario": "tang2021-steel", "params": {"k": k}, "modes": 5}).encode()
        when = t0 + i / rate
        delay = when - time.perf_counter()
        if delay > 0:
            await asyncio.sleep(delay)
        tasks.append(asyncio.create_task(one(i, when, body)))
    await asyncio.gather(*tasks)
    wall = time.perf_counter() - t0
    for c in conns:
        c.close()
    return {"rate": rate, "unique": unique, "requests": n, "errors": errors, "req_per_s": n / wall, "wall_s": wall,
            **latency_summary(lat), "latencies_ms": [x * 1e3 for x in lat]}


def latency_summary(lat_s) -> dict:
    a = np.asarray(lat_s) * 1e3
    return {"p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()),
            "over_50ms_percent": float(100 * np.mean(a > 50))}


def camera_message() -> bytes:
    from viser._messages import ViewerCameraMessage
    msg = ViewerCameraMessage(wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.3, -0.9, 0.9), fov=1.0, near=0.01, far=100.0,
                              image_height=720, image_width=1280, look_at=(0.3, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0))
    return msgspec.msgpack.encode(msg.as_serializable_dict([]))


async def ws_client(vport: int, stats: dict, stop: asyncio.Event, setup_done: asyncio.Event):
    import viser
    async with websockets.connect(f"ws://127.0.0.1:{vport}", subprotocols=[f"viser-v{viser.__version__}"],
                                  max_size=None, compression=None) as ws:
        await ws.send(camera_message())
        while not stop.is_set():
            try:
                raw = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                continue
            if setup_done.is_set():
                stats["frames"] += 1
                stats["bytes"] += len(raw)
            else:
                stats["setup_bytes"] += len(raw)


async def animate_clients(vport: int, clients: int, seconds: float, settle: float, cpu=lambda: 0.0):
    """``clients`` websocket clients for ``settle`` seconds (their set-up) and then ``seconds`` more:
    each client's counts of the second part, its wall time and the ``cpu()`` spent meanwhile."""
    stop, setup_done = asyncio.Event(), asyncio.Event()
    stats = [{"frames": 0, "bytes": 0, "setup_bytes": 0} for _ in range(clients)]
    tasks = [asyncio.create_task(ws_client(vport, s, stop, setup_done)) for s in stats]
    await asyncio.sleep(settle)                       # every client built (GUI, scene, plotly.js) and animating
    setup_done.set()
    c0, t0 = cpu(), time.perf_counter()
    await asyncio.sleep(seconds)
    c1, t1 = cpu(), time.perf_counter()
    stop.set()
    await asyncio.gather(*tasks, return_exceptions=True)
    return stats, t1 - t0, c1 - c0


async def viser_load(vport: int, pid: int, clients: int, seconds: float, settle: float) -> dict:
    stats, wall, cpu = await animate_clients(vport, clients, seconds, settle, lambda: cpu_seconds(pid))
    fps = [s["frames"] / wall for s in stats]
    return {"clients": clients, "server_cpu_cores": cpu / wall, "messages_per_s_per_client_median": statistics.median(fps),
            "messages_per_s_per_client_min": min(fps), "kB_per_s_per_client": statistics.median(s["bytes"] for s in stats) / wall / 1e3,
            "setup_MB_per_client": statistics.median(s["setup_bytes"] for s in stats) / 1e6}


async def machine_stalls(seconds: float) -> dict:
    """The machine's own floor: how late a bare 1 ms asyncio sleep wakes up, nothing else running.
    On a shared virtual machine this alone has stalls of tens of ms, which any server's p99 inherits."""
    lags = []
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t = time.perf_counter()
        await asyncio.sleep(0.001)
        lags.append(time.perf_counter() - t - 0.001)
    a = np.array(lags) * 1e3
    return {"p99_ms": float(np.percentile(a, 99)), "p999_ms": float(np.percentile(a, 99.9)), "max_ms": float(a.max()),
            "stalls_over_20ms_per_s": float((a > 20).sum() / seconds)}


class BareProtocol(asyncio.Protocol):
    """The peer: an HTTP/1.1 server that answers every request with the same fixed bytes, with no
    framework, no validation and no solver. What it sees is what this machine and this load client
    allow any server; the difference to ours is our server's own doing."""

    response = b""

    def connection_made(self, transport):
        self.transport, self.buffer = transport, b""

    def data_received(self, data: bytes):
        self.buffer += data
        while (end := self.buffer.find(b"\r\n\r\n")) >= 0:
            length = content_length(self.buffer[:end])
            if len(self.buffer) < end + 4 + length:
                return
            self.buffer = self.buffer[end + 4 + length:]
            self.transport.write(self.response)


def bare_server(port: int, answer_bytes: int) -> int:
    body = b'{"answer":"' + b"0" * max(answer_bytes - 13, 0) + b'"}'
    BareProtocol.response = (b"HTTP/1.1 200 OK\r\ncontent-type: application/json\r\ncontent-length: %d\r\n\r\n%s"
                             % (len(body), body))

    async def serve():
        server = await asyncio.get_running_loop().create_server(BareProtocol, "127.0.0.1", port)
        await server.serve_forever()
    try:
        import uvloop                     # the same event loop as our server's (uvicorn picks uvloop)
        uvloop.run(serve())
    except ImportError:
        asyncio.run(serve())
    return 0


def start_bare_server(answer_bytes: int) -> tuple[subprocess.Popen, int]:
    port = free_port()
    proc = subprocess.Popen([sys.executable, __file__, "--bare-server", str(port), "--bare-bytes", str(answer_bytes)])
    end = time.time() + 10
    while time.time() < end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return proc, port
        except OSError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError("bare server did not start")


def open_loop_phases(port: int, pid: int, args, bare: tuple[subprocess.Popen, int]) -> dict:
    """The open-loop REST load in interleaved slices of ``args.slice`` seconds: the bare server, ours
    with every rig new, ours with 80 rigs repeated, in turn, until each has had ``args.seconds``. The
    machine's pauses come in episodes of seconds: interleaving gives each the same share of them."""
    variants = {"bare": (bare[1], bare[0].pid, False), "new": (port, pid, True), "repeated": (port, pid, False)}
    lat = {v: [] for v in variants}
    errors = {v: 0 for v in variants}
    cpu = {v: 0.0 for v in variants}
    wall = {v: 0.0 for v in variants}          # from each slice's first scheduled request to its last answer
    for _ in range(max(1, round(args.seconds / args.slice))):
        for name, (p, server_pid, unique) in variants.items():
            c0 = cpu_seconds(server_pid, tree=False)   # the process that answers (not the scene's)
            r = asyncio.run(rest_open_loop(p, args.slice, args.rate, unique))
            cpu[name] += cpu_seconds(server_pid, tree=False) - c0
            wall[name] += r["wall_s"]
            lat[name].extend(x / 1e3 for x in r["latencies_ms"])
            errors[name] += r["errors"]
    return {name: {"rate": args.rate, "requests": len(lat[name]), "errors": errors[name],
                   "req_per_s": len(lat[name]) / wall[name],
                   "cpu_ms_per_request": 1e3 * cpu[name] / len(lat[name]), **latency_summary(lat[name])}
            for name in variants}


def viser_clients_process(vport: int, clients: int, seconds: float) -> subprocess.Popen:
    """The viser clients in a load process of their own, so that their websocket traffic does not slow
    the REST load generator (which then would measure itself)."""
    return subprocess.Popen([sys.executable, __file__, "--clients-only", str(vport), "--clients", str(clients),
                             "--seconds", str(seconds)], cwd=ROOT, stdout=subprocess.PIPE, text=True)


def clients_only(vport: int, clients: int, seconds: float) -> int:
    stats, wall, _ = asyncio.run(animate_clients(vport, clients, seconds, settle=0.0))
    print(json.dumps({"messages_per_s_per_client_median": statistics.median(st["frames"] for st in stats) / wall}))
    return 0


LABELS = {"bare": "the bare server (fixed bytes, no framework)", "new": "ours, every request a new rig",
          "repeated": "ours, 80 rigs repeated"}


def print_open_loop(phases: dict, how: str):
    floor = phases["bare"]["p99_ms"]
    for name, r in phases.items():
        ok = r["req_per_s"] >= 200 and r["p99_ms"] <= 50 and r["errors"] == 0
        print(f"/api/frequencies {how}, {LABELS[name]}: {r['req_per_s']:.0f} req/s served, p50 {r['p50_ms']:.1f} ms, "
              f"p99 {r['p99_ms']:.1f} ms ({r['p99_ms'] / floor:.1f}x the bare server's), "
              f"{r['over_50ms_percent']:.2f} % over 50 ms, max {r['max_ms']:.1f} ms, {r['errors']} errors, "
              f"{r['cpu_ms_per_request']:.2f} ms CPU per request (its HTTP process)"
              f"  [goal >= 200 req/s, p99 <= 50 ms: {'PASS' if ok else 'FAIL'}]")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients-only", type=int, metavar="VPORT", help=argparse.SUPPRESS)
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--concurrency", type=int, default=8)
    ap.add_argument("--rate", type=float, default=220.0, help="open-loop request rate [req/s]")
    ap.add_argument("--settle", type=float, default=12.0)
    ap.add_argument("--slice", type=float, default=2.0, help="seconds of each interleaved open-loop slice")
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--bare-server", type=int, metavar="PORT", help=argparse.SUPPRESS)
    ap.add_argument("--bare-bytes", type=int, default=700, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.clients_only:
        return clients_only(args.clients_only, args.clients, args.seconds)
    if args.bare_server:
        return bare_server(args.bare_server, args.bare_bytes)
    floor = asyncio.run(machine_stalls(5.0))
    port, vport = free_port(), free_port()
    proc = start_server(port, vport)
    answer = httpx.post(f"http://127.0.0.1:{port}/api/frequencies", json={"scenario": "tang2021-steel", "modes": 5})
    bare = start_bare_server(len(answer.content))
    try:
        idle0, t0 = cpu_seconds(proc.pid), time.perf_counter()
        time.sleep(2)
        idle = (cpu_seconds(proc.pid) - idle0) / (time.perf_counter() - t0)
        c0, w0 = cpu_seconds(proc.pid), time.perf_counter()
        rest = asyncio.run(rest_load(port, args.seconds, args.concurrency))
        rest["server_cpu_cores"] = (cpu_seconds(proc.pid) - c0) / (time.perf_counter() - w0)
        open_loop = open_loop_phases(port, proc.pid, args, bare)
        ws = asyncio.run(viser_load(vport, proc.pid, args.clients, args.seconds, args.settle))
        ws["idle_server_cpu_cores"] = idle
        # both at once: the REST load while the viser clients animate (from a load process of their own)
        viewers = viser_clients_process(vport, args.clients, 3 * args.seconds + args.settle + 6)
        time.sleep(args.settle)
        together = open_loop_phases(port, proc.pid, args, bare)
        viewer_fps = json.loads(viewers.communicate(timeout=60)[0])["messages_per_s_per_client_median"]
    finally:
        bare[0].kill()
        proc.terminate()
        proc.wait(timeout=15)
    out = {"cpus": os.cpu_count(), "machine_stalls": floor, "rest": rest, "rest_open_loop": open_loop, "viser": ws,
           "rest_open_loop_with_viser": together, "viser_messages_per_s_per_client_meanwhile": viewer_fps}
    print(f"machine: {os.cpu_count()} cores (load client and server share them); its own floor, a bare 1 ms asyncio "
          f"sleep with nothing running: p99 {floor['p99_ms']:.1f} ms late, p99.9 {floor['p999_ms']:.1f} ms, "
          f"max {floor['max_ms']:.1f} ms, {floor['stalls_over_20ms_per_s']:.1f} stalls > 20 ms per second")
    print(f"/api/frequencies: {rest['req_per_s']:.0f} req/s with {args.concurrency} concurrent clients, "
          f"p50 {rest['p50_ms']:.1f} ms, p99 {rest['p99_ms']:.1f} ms, max {rest['max_ms']:.1f} ms, "
          f"{rest['errors']} errors, server CPU {rest['server_cpu_cores']:.2f} cores (closed loop: the most it serves)")
    print_open_loop(open_loop, f"at a fixed {args.rate:.0f} req/s, interleaved {args.slice:g} s slices")
    print(f"viser: {ws['clients']} websocket clients animating: server CPU {ws['server_cpu_cores']:.2f} cores "
          f"(idle {ws['idle_server_cpu_cores']:.2f}), {ws['messages_per_s_per_client_median']:.1f} messages/s per client "
          f"(min {ws['messages_per_s_per_client_min']:.1f}), {ws['kB_per_s_per_client']:.1f} kB/s per client, "
          f"{ws['setup_MB_per_client']:.2f} MB to set up each client  "
          f"[goal < 1 core: {'PASS' if ws['server_cpu_cores'] < 1 else 'FAIL'}]")
    print_open_loop(together, f"WHILE {args.clients} viser clients animate ({viewer_fps:.1f} messages/s each)")
    try:
        print(f"load average: {os.getloadavg()[0]:.2f}")
    except OSError:
        pass
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
