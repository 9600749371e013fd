"""Load benchmark of the explorer (issue 5).

1. ``/api/frequencies``: closed-loop clients for a fixed time; requests/s and
   latency percentiles (goal: >= 200 req/s with p99 <= 50 ms).
2. 20 simultaneous raw viser websocket clients, each animating the manoeuvre
   at 30 fps (the server animates every connected browser): the server's CPU
   (goal: under one core), the frames and bytes each client receives.

The server is ``cablelink serve`` in a subprocess on free 127.0.0.1 ports; its
CPU (the REST process, the explorer's scene process and the job workers) is read from /proc. Usage: ``python benchmarks/bench_load.py [--clients 20] [--seconds 10]``.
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


def cpu_seconds(pid: int) -> float:
    """User + system CPU of the server: the process, its threads and its child processes [s]."""
    total = 0.0
    for p in process_tree(pid):
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / TICK
    return total


def start_server(port: int, vport: int) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "--port", str(port), "--viser-port", str(vport),
                             "--log-level", "warning"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
        length = 0
        for line in head.split(b"\r\n"):
            if line.lower().startswith(b"content-length:"):
                length = int(line.split(b":", 1)[1])
        return status, await self.reader.readexactly(length)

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
    a = np.array(lat) * 1e3
    return {"rate": rate, "unique": unique, "requests": n, "errors": errors, "req_per_s": n / wall,
            "p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}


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


async def viser_load(vport: int, pid: int, clients: int, seconds: float, settle: float) -> dict:
    stop, setup_done = asyncio.Event(), asyncio.Event()
    stats = [{"frames": 0, "bytes": 0, "setup_bytes": 0} for _ in range(clients)]
    tasks = [asyncio.create_task(ws_client(vport, s, stop, setup_done)) for s in stats]
    await asyncio.sleep(settle)                       # every client built (GUI, scene, plotly.js) and animating
    setup_done.set()
    c0, t0 = cpu_seconds(pid), time.perf_counter()
    await asyncio.sleep(seconds)
    c1, t1 = cpu_seconds(pid), time.perf_counter()
    stop.set()
    await asyncio.gather(*tasks, return_exceptions=True)
    wall = t1 - t0
    fps = [s["frames"] / wall for s in stats]
    return {"clients": clients, "server_cpu_cores": (c1 - c0) / wall, "messages_per_s_per_client_median": statistics.median(fps),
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


def open_loop_phases(port: int, pid: int, args) -> list[dict]:
    """The open-loop REST load with new rigs, then with repeated ones, each with the server's CPU."""
    phases = []
    for unique in (True, False):
        c0, w0 = cpu_seconds(pid), time.perf_counter()
        r = asyncio.run(rest_open_loop(port, args.seconds, args.rate, unique))
        r["server_cpu_cores"] = (cpu_seconds(pid) - c0) / (time.perf_counter() - w0)
        phases.append(r)
    return phases


def viser_clients_process(vport: int, clients: int, seconds: float) -> subprocess.Popen:
    """The viser clients in a load process of their own, so that their websocket traffic does not slow
    the REST load generator (which then would measure itself)."""
    return subprocess.Popen([sys.executable, __file__, "--clients-only", str(vport), "--clients", str(clients),
                             "--seconds", str(seconds)], cwd=ROOT, stdout=subprocess.PIPE, text=True)


def clients_only(vport: int, clients: int, seconds: float) -> int:
    async def run():
        stop, setup_done = asyncio.Event(), asyncio.Event()
        stats = [{"frames": 0, "bytes": 0, "setup_bytes": 0} for _ in range(clients)]
        tasks = [asyncio.create_task(ws_client(vport, st, stop, setup_done)) for st in stats]
        setup_done.set()
        await asyncio.sleep(seconds)
        stop.set()
        await asyncio.gather(*tasks, return_exceptions=True)
        return statistics.median(st["frames"] for st in stats) / seconds
    print(json.dumps({"messages_per_s_per_client_median": asyncio.run(run())}))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients-only", type=int, metavar="VPORT", help=argparse.SUPPRESS)
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--concurrency", type=int, default=8)
    ap.add_argument("--rate", type=float, default=220.0, help="open-loop request rate [req/s]")
    ap.add_argument("--settle", type=float, default=12.0)
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)
    if args.clients_only:
        return clients_only(args.clients_only, args.clients, args.seconds)
    floor = asyncio.run(machine_stalls(5.0))
    port, vport = free_port(), free_port()
    proc = start_server(port, vport)
    try:
        idle0, t0 = cpu_seconds(proc.pid), time.perf_counter()
        time.sleep(2)
        idle = (cpu_seconds(proc.pid) - idle0) / (time.perf_counter() - t0)
        c0, w0 = cpu_seconds(proc.pid), time.perf_counter()
        rest = asyncio.run(rest_load(port, args.seconds, args.concurrency))
        rest["server_cpu_cores"] = (cpu_seconds(proc.pid) - c0) / (time.perf_counter() - w0)
        open_loop = open_loop_phases(port, proc.pid, args)
        ws = asyncio.run(viser_load(vport, proc.pid, args.clients, args.seconds, args.settle))
        ws["idle_server_cpu_cores"] = idle
        # both at once: the REST load while the viser clients animate (from a load process of their own)
        viewers = viser_clients_process(vport, args.clients, 2 * args.seconds + args.settle + 4)
        time.sleep(args.settle)
        together = open_loop_phases(port, proc.pid, args)
        viewer_fps = json.loads(viewers.communicate(timeout=60)[0])["messages_per_s_per_client_median"]
    finally:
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
    for r in open_loop:
        ok = r["req_per_s"] >= 200 and r["p99_ms"] <= 50 and r["errors"] == 0
        print(f"/api/frequencies at a fixed {r['rate']:.0f} req/s, {'every request a new rig' if r['unique'] else '80 rigs repeated'}: "
              f"{r['req_per_s']:.0f} req/s served, p50 {r['p50_ms']:.1f} ms, p99 {r['p99_ms']:.1f} ms, max {r['max_ms']:.1f} ms, "
              f"{r['errors']} errors, server CPU {r['server_cpu_cores']:.2f} cores  [goal >= 200 req/s, p99 <= 50 ms: {'PASS' if ok else 'FAIL'}]")
    print(f"viser: {ws['clients']} websocket clients animating: server CPU {ws['server_cpu_cores']:.2f} cores "
          f"(idle {ws['idle_server_cpu_cores']:.2f}), {ws['messages_per_s_per_client_median']:.1f} messages/s per client "
          f"(min {ws['messages_per_s_per_client_min']:.1f}), {ws['kB_per_s_per_client']:.1f} kB/s per client, "
          f"{ws['setup_MB_per_client']:.2f} MB to set up each client  "
          f"[goal < 1 core: {'PASS' if ws['server_cpu_cores'] < 1 else 'FAIL'}]")
    for r in together:
        ok = r["req_per_s"] >= 200 and r["p99_ms"] <= 50 and r["errors"] == 0
        print(f"/api/frequencies at {r['rate']:.0f} req/s WHILE {args.clients} viser clients animate "
              f"({viewer_fps:.1f} messages/s each), {'new rigs' if r['unique'] else 'repeated rigs'}: "
              f"p50 {r['p50_ms']:.1f} ms, p99 {r['p99_ms']:.1f} ms, max {r['max_ms']:.1f} ms, {r['errors']} errors, "
              f"server CPU {r['server_cpu_cores']:.2f} cores  [goal: {'PASS' if ok else 'FAIL'}]")
    try:
        print(f"load average: {os.getloadavg()[0]:.2f}")
    except OSError:
        pass
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
