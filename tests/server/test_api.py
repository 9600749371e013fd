"""REST API (issue 5): Table 2 through /api/frequencies, the OpenAPI schema, 422s naming the field, limits."""
from __future__ import annotations

import json
import threading

import pytest
from fastapi.testclient import TestClient

from cablelink.server.api import limits
from cablelink.server.app import create_app

TABLE2_NOCABLE = ["1.045", "3.124", "13.11", "32.17", "60.13"]
TABLE2_CABLE = ["2.724", "6.935", "14.38", "32.54", "60.29"]


def printed(x: float, like: str) -> str:
    """x as the paper prints it in ``like``: rounded to its decimals, directly or (steel with cables,
    mode 5: 60.284988 printed 60.29) via one more digit, half up, as tests/solver/test_frequencies.py does."""
    from decimal import ROUND_HALF_UP, Decimal
    d = len(like.split(".")[1])
    direct = f"{x:.{d}f}"
    double = str(Decimal(f"{x:.{d + 1}f}").quantize(Decimal(like), rounding=ROUND_HALF_UP))
    return like if like in (direct, double) else direct


def fields(resp):
    return {d["field"] for d in resp.json()["detail"]}


def test_health(client):
    h = client.get("/api/health").json()
    assert h["status"] == "ok" and h["viser_port"] is None
    assert h["limits"]["max_modes"] == limits.MAX_MODES


def test_scenarios(client):
    names = {s["name"] for s in client.get("/api/scenarios").json()["scenarios"]}
    assert {"tang2021-steel", "tang2021-copper", "tang2021-aluminium"} <= names


@pytest.mark.parametrize("body", [{"scenario": "tang2021-steel"}, {}, {"params": {"material": "steel"}, "modes": 5}])
def test_table2_steel(client, body):
    r = client.post("/api/frequencies", json=body)
    assert r.status_code == 200, r.text
    a = r.json()
    assert [printed(x, p) for x, p in zip(a["without_cables_hz"], TABLE2_NOCABLE)] == TABLE2_NOCABLE
    assert [printed(x, p) for x, p in zip(a["with_cables_hz"], TABLE2_CABLE)] == TABLE2_CABLE
    assert a["params"]["k_hub"] is None                       # inf is serialised as null
    assert set(a) >= {"params", "without_cables_hz", "with_cables_hz", "chi", "nondimensional", "buckling_load_N"}
    assert a["chi"][0] == pytest.approx((2.724224 - 1.044648) / 1.044648, rel=1e-5)


def test_table4_copper_and_aluminium(client):
    cu = client.post("/api/frequencies", json={"scenario": "tang2021-copper"}).json()
    al = client.post("/api/frequencies", json={"params": {"material": "aluminium"}}).json()
    assert cu["with_cables_hz"][0] == pytest.approx(2.003453, rel=1e-5)
    assert al["without_cables_hz"][0] == pytest.approx(0.603128, rel=1e-5)
    assert al["with_cables_hz"][4] == pytest.approx(34.995079, rel=1e-5)


def test_same_answer_as_cli(client, tmp_path):
    from cablelink.server.cli import main
    out = tmp_path / "f.json"
    assert main(["freq", "--scenario", "tang2021-steel", "--set", "T0=1", "--json", str(out)]) == 0
    api = client.post("/api/frequencies", json={"scenario": "tang2021-steel", "params": {"T0": 1}}).json()
    cli = json.loads(out.read_text())
    assert api["with_cables_hz"] == pytest.approx(cli["with_cables_hz"], rel=1e-12)
    assert api["buckling_T0_N"] == pytest.approx(cli["buckling_T0_N"])


@pytest.mark.parametrize("body, field, words", [
    ({"params": {"k": -1}}, "k", "must be >= 0, got -1"),       # the solver's (and the CLI's) words
    ({"params": {"EI": 0}}, "EI", "must be > 0, got 0"),
    ({"params": {"T0": 6.0}}, "T0", "buckl"),
    ({"params": {"k_hub": -3}}, "k_hub", "must be > 0, got -3"),
    ({"params": {"L": 1e308, "rho": 1e-300}}, "L", "must be from 0.001 to 100 in an API request"),
    ({"params": {"material": "wood"}}, "material", "'steel', 'copper' or 'aluminium'"),
    ({"params": {"kk": 1}}, "kk", "unknown parameter 'kk' (did you mean k? known: EI,"),   # the CLI's words
    ({"params": {"k": "soft"}}, "k", "valid number"),
    ({"modes": 0}, "modes", "greater than or equal to 1"),
    ({"modes": limits.MAX_MODES + 1}, "modes", f"less than or equal to {limits.MAX_MODES}"),
    ({"scenario": "../../etc/passwd"}, "scenario", "should match pattern"),
    ({"scenario": "no-such-scenario"}, "scenario", "unknown scenario 'no-such-scenario'"),
    ({"unknown_top": 1}, "unknown_top", "not permitted"),
])
def test_422_names_the_field(client, body, field, words):
    r = client.post("/api/frequencies", json=body)
    assert r.status_code == 422, r.text
    assert field in fields(r)
    # the words in the reason given for that field, not anywhere in the answer
    reasons = [d["reason"] for d in r.json()["detail"] if d["field"] == field]
    assert words and any(words in reason for reason in reasons), reasons


def test_bad_json_is_422_not_500(client):
    r = client.post("/api/frequencies", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422


def test_modes_limit_ok(client):
    a = client.post("/api/frequencies", json={"modes": limits.MAX_MODES}).json()
    assert len(a["with_cables_hz"]) == limits.MAX_MODES


def test_sweep_fig12(client):
    r = client.post("/api/sweep", json={"param": "Gamma_p", "start": 0.0, "stop": 1.0, "num": 11, "modes": 3})
    assert r.status_code == 200, r.text
    a = r.json()
    assert len(a["values"]) == 11 and len(a["with_cables_hz"][0]) == 3
    f1 = [row[0] for row in a["with_cables_hz"]]
    assert all(x > y for x, y in zip(f1, f1[1:]))          # Fig. 12: frequencies fall as Gamma_p grows
    r = client.post("/api/sweep", json={"param": "K", "values": [1000, 4000, 10000], "modes": 2})
    f = [row[0] for row in r.json()["with_cables_hz"]]
    assert f[0] < f[1] < f[2]


@pytest.mark.parametrize("body, field", [
    ({"param": "nope", "start": 0, "stop": 1}, "param"),
    ({"param": "k"}, "values"),
    ({"param": "k", "start": 0, "stop": 1, "num": limits.MAX_SWEEP_POINTS + 1}, "num"),
    ({"param": "k", "start": 0, "stop": 1, "num": 1000, "modes": 50}, "num"),
    ({"param": "k", "values": [1.0] * (limits.MAX_SWEEP_POINTS + 1)}, "values"),
    ({"param": "EI", "start": -1, "stop": 1, "num": 3}, "EI"),
    ({"param": "T0", "start": 0, "stop": 9, "num": 5}, "T0"),
])
def test_sweep_422(client, body, field):
    r = client.post("/api/sweep", json=body)
    assert r.status_code == 422, r.text
    assert field in fields(r)


def test_body_size_413(client):
    r = client.post("/api/frequencies", content=b" " * (limits.MAX_BODY_BYTES + 10), headers={"content-type": "application/json"})
    assert r.status_code == 413


def test_busy_is_429_with_retry_after(client):
    held = [limits._heavy.acquire(blocking=False) for _ in range(limits.HEAVY_JOBS)]
    try:
        r = client.post("/api/sweep", json={"param": "k", "values": [1, 2]})
        assert r.status_code == 429 and r.headers["retry-after"] == str(limits.RETRY_AFTER_S)
    finally:
        for ok in held:
            if ok:
                limits._heavy.release()
    assert client.post("/api/sweep", json={"param": "k", "values": [1, 2]}).status_code == 200


def test_simulate_validates(client):
    r = client.post("/api/simulate", json={"duration": limits.MAX_SIM_DURATION_S + 1})
    assert r.status_code == 422
    r = client.post("/api/simulate", json={"scenario": "tang2021-steel", "duration": 2.0, "fs": 100})
    assert r.status_code == 200, r.text
    a = r.json()
    assert len(a["time_s"]) == len(a["tip_m"]) == len(a["tension1_N"]) and len(a["time_s"]) > 50
    assert client.post("/api/simulate", json={"params": {"k": -1}}).status_code == 422


@pytest.mark.slow          # the paper's experiment calibrated in a worker: 5.6 s at load 2 on 2 cores
def test_calibrate_upload(client):
    from cablelink.solver.scenario import scenario_dir
    manifest = (scenario_dir() / "tang2021-experiment.toml").read_bytes()
    r = client.post("/api/calibrate", files=[("manifest", ("tang2021-experiment.toml", manifest))])
    assert r.status_code == 200, r.text
    a = r.json()
    assert {"effect", "parameters", "uncertainty", "error_before", "error_after", "records", "candidates"} <= set(a)
    assert a["error_before"]["rms_pct"] > 0 and len(a["records"]) == 4


def test_calibrate_upload_refusals(client):
    """Names with a path are refused, a record can't point outside the upload, an upload over the limit is 413."""
    from cablelink.solver.scenario import scenario_dir
    manifest = (scenario_dir() / "tang2021-experiment.toml").read_bytes()
    r = client.post("/api/calibrate", files=[("manifest", ("../m.toml", manifest))])
    assert r.status_code == 422 and "manifest" in fields(r)
    evil = b'[[record]]\nname = "x"\nfile = "/etc/passwd"\ncables = false\n[params]\nEI = 0.1775\n'
    r = client.post("/api/calibrate", files=[("manifest", ("m.toml", evil))])
    assert r.status_code == 422
    r = client.post("/api/calibrate", files=[("manifest", ("m.toml", b"x" * (limits.MAX_UPLOAD_BYTES + 1)))])
    assert r.status_code == 413


def test_openapi_schema_valid(client):
    import schemathesis
    spec = client.get("/openapi.json").json()
    schemathesis.openapi.from_dict(spec).validate()     # the OpenAPI 3.1 meta-schema (jsonschema_rs)
    assert spec["openapi"].startswith("3.")


def test_openapi_has_examples_and_limits(client):
    spec = client.get("/openapi.json").json()
    paths = spec["paths"]
    for p in ("/api/health", "/api/scenarios", "/api/frequencies", "/api/sweep", "/api/simulate", "/api/calibrate"):
        assert p in paths
    req = spec["components"]["schemas"]["FrequenciesRequest"]
    assert req["properties"]["modes"]["maximum"] == limits.MAX_MODES
    assert req.get("examples")


def test_frequencies_off_the_event_loop(monkeypatch):
    """The solver runs off the event loop: while a frequency query is being solved, the server still answers
    another request (/api/health), and the solver's thread has no running event loop.

    The solver is held (``encode`` waits for the test's release) until /api/health has been answered: on the
    event loop it would hold the loop, /api/health would wait for the hold to time out, and the test fails."""
    import asyncio

    import cablelink.server.api.frequencies as freq_router

    real = freq_router.encode
    solving, released = threading.Event(), threading.Event()
    seen = []                       # (on the event loop?, released before its hold timed out?) per slow solve

    def held_encode(rig, modes):
        try:
            asyncio.get_running_loop()
            on_loop = True
        except RuntimeError:
            on_loop = False
        if rig.k == 1234.5:
            solving.set()
            seen.append((on_loop, released.wait(HOLD_S)))
        return real(rig, modes)

    monkeypatch.setattr(freq_router, "encode", held_encode)
    with TestClient(create_app(viser_port=None)) as c:
        slow = []
        thread = threading.Thread(target=lambda: slow.append(
            c.post("/api/frequencies", json={"params": {"k": 1234.5}}).status_code))
        thread.start()
        assert solving.wait(60), "the held frequency query never reached the solver"
        health = c.get("/api/health")         # answered while the solver is held, if the loop is free
        released.set()
        thread.join(60)
        assert health.status_code == 200
        assert slow == [200]
        assert seen == [(False, True)], (
            f"the solver ran on the event loop (its thread had a running loop: {seen[0][0]}), or /api/health "
            f"waited for the held solver ({HOLD_S} s) before it was answered (released in time: {seen[0][1]})")
        # many concurrent queries all answered
        out = []
        ts = [threading.Thread(target=lambda i=i: out.append(
            c.post("/api/frequencies", json={"params": {"k": 1000 + i}}).status_code)) for i in range(16)]
        [t.start() for t in ts]
        [t.join() for t in ts]
        assert out == [200] * 16


#: how long the held solver waits for the test's release [s]: the test fails after it if the loop is held
HOLD_S = 20.0


def test_repeated_query_answered_from_its_bytes(monkeypatch):
    """The same body twice: the same bytes and headers, the solver asked once; a different body,
    a query string, another content type or an error is never answered from the cache."""
    import cablelink.server.api.frequencies as freq_router

    calls = []
    real = freq_router.encode
    monkeypatch.setattr(freq_router, "encode", lambda rig, modes: calls.append(rig.k) or real(rig, modes))
    with TestClient(create_app(viser_port=None)) as c:
        body = json.dumps({"scenario": "tang2021-steel", "params": {"k": 4321.5}, "modes": 3})
        json_type = {"content-type": "application/json"}
        first = c.post("/api/frequencies", content=body, headers=json_type)
        again = c.post("/api/frequencies", content=body, headers=json_type)
        assert first.status_code == again.status_code == 200
        assert again.content == first.content and again.headers == first.headers
        assert calls == [4321.5]
        c.post("/api/frequencies", content=body.replace("4321.5", "4321.25"), headers=json_type)
        c.post("/api/frequencies?x=1", content=body, headers=json_type)
        assert calls == [4321.5, 4321.25, 4321.5]
        bad = json.dumps({"params": {"k": -1}})
        assert [c.post("/api/frequencies", content=bad, headers=json_type).status_code for _ in range(2)] == [422, 422]
        # FastAPI reads a body with no JSON content type as no body at all: never the cached answer
        plain = c.post("/api/frequencies", content=body, headers={"content-type": "text/plain"})
        assert plain.content != first.content


def test_response_cache_keeps_the_last_entries():
    import asyncio

    from cablelink.server.api.response_cache import ResponseCache

    async def app(scope, receive, send):
        body = (await receive())["body"]
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": body[::-1]})
    cache = ResponseCache(app, frozenset({"/q"}), entries=2)

    def ask(body: bytes) -> bytes:
        scope = {"type": "http", "method": "POST", "path": "/q", "query_string": b"",
                 "headers": [(b"content-type", b"application/json"), (b"content-length", b"%d" % len(body))]}
        sent = []

        async def receive():
            return {"type": "http.request", "body": body, "more_body": False}

        async def send(m):
            sent.append(m)
        asyncio.run(cache(scope, receive, send))
        return sent[-1]["body"]
    assert [ask(b) for b in (b"ab", b"cd", b"ab", b"ef")] == [b"ba", b"dc", b"ba", b"fe"]
    assert [key[2] for key in cache._answers] == [b"ab", b"ef"]      # "cd" was the least recently used


def test_static_pages_and_plotly(client):
    for page in ("/", "/sweep.html", "/calibrate.html"):
        r = client.get(page)
        assert r.status_code == 200 and "cdn" not in r.text.lower()
    js = client.get("/vendor/plotly.min.js")
    assert js.status_code == 200 and len(js.content) > 1_000_000
    assert client.get("/docs").status_code == 200


# Schemathesis fuzzing of every operation (>= 1000 cases) lives in tests/server/test_api_fuzz.py.


def test_taken_viser_port_fails_loudly(capsys):
    import socket

    from cablelink.server.cli import main
    from cablelink.server.scene import ExplorerServer
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(RuntimeError, match="taken"):
            ExplorerServer(host="127.0.0.1", port=port)
        assert main(["serve", "--port", "0", "--viser-port", str(port)]) == 2       # port 0 is refused too
        assert main(["serve", "--port", str(port), "--viser-port", str(port + 1)]) == 2
        err = capsys.readouterr().err
        assert "already in use" in err


def test_share_url_refused(free_port):
    from cablelink.server.scene import ExplorerServer
    port = free_port()
    ex = ExplorerServer(host="127.0.0.1", port=port)
    try:
        assert ex.port == ex.server.get_port() == port
        assert ex.server.request_share_url() is None
    finally:
        ex.stop()


def test_browser_leaving_while_its_explorer_is_built_is_not_kept(monkeypatch, free_port):
    """A student who leaves during the set-up (GUI, plotly.js, a simulation) must not stay registered:
    that race kept ~10 MB per visit for good under churn (found with tracemalloc)."""
    import threading
    import types

    import cablelink.server.scene as scene_mod
    import cablelink.server.scene.hub as hub_mod         # the registry's module: where _connect finds ClientExplorer
    release, started = threading.Event(), threading.Event()

    class SlowExplorer:
        def __init__(self, client, hub):
            self.closed = False
            started.set()
            release.wait(10)

    port = free_port()
    hub = scene_mod.ExplorerServer(host="127.0.0.1", port=port)
    try:
        monkeypatch.setattr(hub_mod, "ClientExplorer", SlowExplorer)
        client = types.SimpleNamespace(client_id=12345)
        t = threading.Thread(target=hub._connect, args=(client,))
        t.start()
        assert started.wait(10)
        hub._disconnect(client)              # leaves before its explorer exists
        release.set()
        t.join(10)
        assert hub.clients == {} and not hub._building and not hub._left_while_building
        # the ordinary order still registers and removes
        release.set()
        hub._connect(types.SimpleNamespace(client_id=7))
        assert list(hub.clients) == [7]
        hub._disconnect(types.SimpleNamespace(client_id=7))
        assert hub.clients == {}
    finally:
        hub.stop()


def test_simulation_report_html(client):
    r = client.post("/api/simulate/report", json={"scenario": "tang2021-steel", "duration": 2.0, "fs": 100})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert "<html" in r.text.lower() and "<script src=\"http" not in r.text


@pytest.mark.slow          # the paper's experiment calibrated in a worker: 6.5 s at load 2 on 2 cores
def test_calibration_report_html(client):
    from cablelink.solver.scenario import scenario_dir
    manifest = (scenario_dir() / "tang2021-experiment.toml").read_bytes()
    r = client.post("/api/calibrate/report", files=[("manifest", ("tang2021-experiment.toml", manifest))])
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert "error before" in r.text and "<script src=\"http" not in r.text


def test_simulate_option_limits(client):
    for options, field in (({"modes": 500}, "modes"), ({"max_step": 1e-9}, "max_step"), ({"bogus": 1}, "bogus"),
                           ({"frame_fps": 1e6}, "frame_fps")):
        r = client.post("/api/simulate", json={"duration": 1.0, "options": options})
        assert r.status_code == 422 and field in fields(r), r.text
    r = client.post("/api/simulate", json={"duration": 60.0, "fs": 5000.0})
    assert r.status_code == 422 and "fs" in fields(r)
    r = client.post("/api/simulate", json={"duration": 2.0, "fs": 50, "options": {"profile": "hold", "initial_tip": 0.002}})
    assert r.status_code == 200 and abs(r.json()["tip_m"][0] - 0.002) < 1e-4


def test_docs_pages_are_offline(client):
    """/docs loads Swagger UI from the installed fastapi-offline package, no CDN (no /redoc: ReDoc fetches its logo)."""
    import re
    assert client.get("/redoc").status_code == 404
    for page in ("/docs",):
        r = client.get(page)
        assert r.status_code == 200
        urls = re.findall(r'(?:src|href)="([^"]+)"', r.text)
        assert urls and not [u for u in urls if "//" in u], urls
        for u in urls:
            assert client.get(u).status_code == 200, u
