"""The explorer's server: the viser server, its client registry (at most ``max_clients`` browsers, a browser
that leaves while its explorer is built never kept), the bounded websockets, the animation thread.
"""
from __future__ import annotations

import logging
import math
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import viser

from cablelink.solver.scenario import load_scenario

from .. import scene_geometry as geo
from ..teacher_code import new_teacher_code
from .config import DEFAULT_SCENARIO, FPS, MAX_CLIENTS, MAX_MESSAGE_BYTES, PING_INTERVAL_S, PING_TIMEOUT_S
from .explorer import ClientExplorer
from .clock import tick_order
from .teacher import CodeGuard, RoleBook, TeacherHub

log = logging.getLogger("cablelink.scene")

# viser warns for every message queued to a browser that has just left (its explorer still
# finishing a frame or its set-up); expected here, and thirty students leaving would flood the log.
warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")


def _bound_websockets() -> None:
    """viser's websocket server with our message limit and keep-alive (viser 1.1 exposes neither).

    viser calls ``websockets.asyncio.server.serve(...)`` through the module attribute at start, so a
    wrapper there, installed once per process, sets ``max_size``, ``ping_interval`` and ``ping_timeout``.
    """
    import websockets.asyncio.server as ws_server

    original = ws_server.serve
    if getattr(original, "cablelink_bounded", False):
        return

    def serve(*args, **kwargs):
        kwargs["max_size"] = MAX_MESSAGE_BYTES
        kwargs["ping_interval"], kwargs["ping_timeout"] = PING_INTERVAL_S, PING_TIMEOUT_S
        return original(*args, **kwargs)

    serve.cablelink_bounded = True
    ws_server.serve = serve


class ExplorerServer(TeacherHub):
    """The viser server of the explorer, with one :class:`ClientExplorer` per browser (at most ``max_clients``)."""

    def __init__(self, host: str | None = "127.0.0.1", port: int = 8080, *, max_clients: int = MAX_CLIENTS,
                 teacher_code: str | None = None, api_url: str | None = None):
        if isinstance(max_clients, bool) or not isinstance(max_clients, int) or max_clients < 1:
            raise ValueError(f"max_clients must be a whole number >= 1, got {max_clients!r}")
        if teacher_code is None:
            teacher_code = new_teacher_code()
            log.warning("teacher code of the 3D explorer: %s", teacher_code)
        teacher_code = str(teacher_code).strip()
        if not teacher_code:
            raise ValueError("teacher_code must not be empty")
        self.teacher_code = teacher_code
        self.refused_codes = 0                          # wrong teacher codes tried
        self.code_guard = CodeGuard()                   # five wrong codes from one browser: a minute locked out
        self.roles = RoleBook()                         # browser key -> role, kept across a reload
        #: the REST server's address (its /doc/ pages hold the equations a refusal links to), None: named only
        self.api_url = api_url
        self.max_clients = max_clients
        self.refused = 0                                # browsers turned away because the class was full
        self.requested_port = port
        _bound_websockets()
        self.server = viser.ViserServer(host=host or "127.0.0.1", port=port, label="cablelink explorer", verbose=False)
        real = self.server.get_port()
        if real != port:
            self.server.stop()
            raise RuntimeError(f"viser port {port} is taken (viser would have moved to {real}); choose --viser-port")
        self.port = real
        # Any browser can ask for a public share tunnel, even with the button hidden: refuse.
        self.server.request_share_url = self._no_share          # type: ignore[method-assign]
        self.server.gui.configure_theme(show_share_button=False, control_width="large", dark_mode=False)
        # docked, not floating over the scene: the canvas is what is left. Server-wide, so a browser gets it
        # before its own controls: docking after a plotly figure is drawn re-renders the figure while its
        # first draw is pending, a page error ("_redrawFromAutoMarginCount") in plotly.js
        self.server.gui.main_panel.dock_right()
        # "Reset View" returns here: the paper's rig framed from above (viser's own default is far away)
        pose = geo.frame_camera(load_scenario(DEFAULT_SCENARIO, allow_path=False).rig, "top", 1.0, math.radians(60),
                                theta_max=math.pi / 2)
        self.server.initial_camera.position, self.server.initial_camera.look_at = pose.position, pose.look_at
        self._last_camera_share = 0.0
        self.clients: dict[int, ClientExplorer] = {}
        self.teacher: ClientExplorer | None = None
        self._share_pool = ThreadPoolExecutor(max_workers=4, thread_name_prefix="cablelink-follow")
        self._lock = threading.Lock()
        self._building: set[int] = set()                # client ids whose explorer is being built
        self._left_while_building: set[int] = set()
        self._stop = threading.Event()
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self._thread = threading.Thread(target=self._animate, name="cablelink-animation", daemon=True)
        self._thread.start()

    @staticmethod
    def _no_share(*args, **kwargs):
        log.warning("a browser asked for a public share URL: refused (classroom server)")
        return None

    def _connect(self, client: viser.ClientHandle):
        # Building a browser's explorer takes a while (GUI, plotly.js, a simulation); a student who
        # leaves meanwhile is disconnected before we register: never register it then (it was a leak
        # of ~10 MB per such visit, its unsent messages and plotly.js held for good).
        explorer = None
        with self._lock:
            full = len(self.clients) + len(self._building) >= self.max_clients
            if full:
                self.refused += 1
            else:
                self._building.add(client.client_id)
        if full:
            self._refuse(client)
            return
        try:
            explorer = ClientExplorer(client, self)
        finally:
            with self._lock:
                self._building.discard(client.client_id)
                gone = client.client_id in self._left_while_building
                self._left_while_building.discard(client.client_id)
                if explorer is not None and not gone:
                    self.clients[client.client_id] = explorer
        if gone and explorer is not None:
            explorer.closed = True

    def _refuse(self, client: viser.ClientHandle):
        """A browser over the limit: a message that says so (never a blank page) and nothing else."""
        text = (f"**The classroom explorer is full**: {self.max_clients} browsers are connected, the most this "
                f"server takes (`cablelink serve --max-viewers`). Close another explorer tab, or ask the teacher "
                f"to raise the limit, then reload this page.")
        try:
            client.gui.configure_theme(show_share_button=False, dark_mode=False)
            client.gui.add_markdown(text)
            client.add_notification("Explorer full", f"{self.max_clients} browsers already connected; reload later.",
                                    auto_close_seconds=None, with_close_button=False, color="red")
        except Exception:           # the browser may already be gone
            log.warning("could not tell a refused browser", exc_info=True)
        log.warning("a browser was refused: %d explorers already served (max_clients)", self.max_clients)

    def _disconnect(self, client: viser.ClientHandle):
        with self._lock:
            explorer = self.clients.pop(client.client_id, None)
            if explorer is None and client.client_id in self._building:
                self._left_while_building.add(client.client_id)
            left_teacher = explorer is not None and self.teacher is explorer
            if left_teacher:
                self.teacher = None
        if explorer is not None and left_teacher:
            self.remember_teacher(explorer)         # a reload gets the lead and these settings back
        if explorer is not None:
            explorer.closed = True
        if explorer is not None and left_teacher:
            self._tell_followers("The teacher left", "The teacher's browser closed: you keep the last settings.")

    def _animate(self):
        period = 1.0 / FPS
        last = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            dt, last = now - last, now
            with self._lock:
                explorers = list(self.clients.values())
            teacher = self.teacher
            for ex in tick_order(explorers, teacher):              # the teacher's clock first: followers copy it
                if ex.closed:
                    continue
                try:
                    if ex.following and teacher is not None and ex is not teacher and not teacher.closed:
                        ex.follow_tick(teacher.playing, teacher.t)
                    elif ex.playing:
                        ex.tick(min(dt, 0.1))
                except Exception:               # a vanished client must not stop the others
                    log.debug("animation tick failed", exc_info=True)
            self._stop.wait(max(0.0, period - (time.perf_counter() - now)))

    @property
    def alive(self) -> bool:
        """Serving (the same handle interface as server.scene_process.SceneProcess: port, alive, stop)."""
        return not self._stop.is_set()

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=2)
        self._share_pool.shutdown(wait=False, cancel_futures=True)
        self.server.stop()
