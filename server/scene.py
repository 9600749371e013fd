"""The 3D explorer: a viser scene of the rig, per-browser controls, live plots, animation.

Every browser gets its own controls, scene and plots (``client.gui`` and
``client.scene`` from ``on_client_connect``): thirty students can each move
their sliders. One animation thread ticks every playing client at 30 fps.

Geometry (z up, the manipulator turns about z in the horizontal plane):
the hub at the origin with its rigid bar along y (cable anchors at y = +-D),
the link along x in the hub's rotating frame with its deflection v(s) along
y, the payload box at the tip, the two cables from the anchors to the tip.
Deflections are drawn magnified by the factor shown in the scene.

Safety: the share-URL tunnel is disabled (``request_share_url`` overridden,
button hidden), and a taken port is an error, never a silent move.

Limits on visitors (issue 16): at most ``max_clients`` browsers get an explorer (the
next one sees a message saying the class is full, not a blank page); a websocket
message above :data:`MAX_MESSAGE_BYTES` closes that browser's connection (viser's
own limit is 50 MB); a browser that does not answer the keep-alive ping within
:data:`PING_TIMEOUT_S` is dropped; each browser's control changes are coalesced
(:meth:`ClientExplorer.recompute`: one computation at a time, then only the latest
value), so one browser flooding slider events costs the others nothing but its one
thread.
"""
from __future__ import annotations

import hmac
import logging
import math
import threading
import time
import warnings
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from functools import cache
from pathlib import Path

import numpy as np
import viser

from cablelink.solver.frequencies import analyse
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import MATERIALS, ParameterError, Rig
from cablelink.solver.scenario import load_scenario, scenario_names
from cablelink.solver.shaping import DEFAULT_EI_TOLERANCE
from cablelink.solver.simulation import DEFAULT_ZETA
from cablelink.solver.simulation.cables import cables_at, rest_length

from . import scene_geometry as geo
from . import sim_adapter
from .scene_process import new_teacher_code

log = logging.getLogger("cablelink.scene")

# viser warns for every message queued to a browser that has just left (its explorer still
# finishing a frame or its set-up); expected here, and thirty students leaving would flood the log.
warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")

FPS = 30.0
LINK_SEGMENTS = 30
N_MODES = 5
TRACE_POINTS = 120          # rolling window of the live tip/tension plot
TRACE_HZ = 6.0              # how often the live plot is resent
STATUS_HZ = 6.0             # how often tension labels and the status text are resent
DEFAULT_SCENARIO = "tang2021-steel"
#: browsers served at once (a class of 30 with room for the teacher's spares); `cablelink serve --max-viewers`
MAX_CLIENTS = 60
#: largest websocket message a browser may send (control updates are a few hundred bytes)
MAX_MESSAGE_BYTES = 1 << 20
PING_INTERVAL_S = 10.0
PING_TIMEOUT_S = 20.0

#: simulated seconds per real second of the manoeuvre and the free vibration at speed 1 (the cables
#: swap 5-6 times a second in real time: slowed four times, a class can follow each swap)
SLOW_MOTION = 0.25
#: the FE mesh that draws the mode shapes of a rig with located effects (24 elements: 14 ms, drawing only)
FE_DRAW_ELEMENTS = 24
#: live plot of a simulated run: at most this many samples sent (a 6 s run at 100 Hz is 600)
RUN_PLOT_POINTS = 200
#: the explorer's simulated runs (the manoeuvre, the free vibration, the shaped pair): time [s], output rate [Hz]
RUN_DURATION_S = 6.0
RUN_FS = 100.0
#: viser 1.1's client draws a plotly figure PLOT_ASPECT x the panel's width tall (height/width, despite
#: its docstring): 0.55 of a 364 px panel is 200 px, leaving the Lesson tab's sliders in view at 1024x768
PLOT_ASPECT = 0.55
#: points of each drawn cable (a slack one is a curve)
CABLE_POINTS = 12
#: the followers' camera copied from the teacher's at most this often [Hz]
CAMERA_SHARE_HZ = 10.0

LINK_COLOR = (40, 90, 200)
PAYLOAD_COLOR = (235, 150, 20)
MASS_COLOR = (20, 150, 60)
HINGE_COLOR = (200, 30, 170)
SLACK_COLOR = np.array(geo.SLACK_COLOR, np.uint8)


#: the page script that draws each plotly figure one call at a time (viser's plot component does not wait for a
#: draw before the next one or a purge: plotly.js's "_redrawFromAutoMarginCount" page error); shipped with the pages
PLOTLY_SERIAL_JS = Path(__file__).resolve().parent.parent / "static" / "plotly-serial.js"


@cache
def _plotly_serial_source() -> str:
    return PLOTLY_SERIAL_JS.read_text(encoding="utf-8")


def _serialise_plotly(gui) -> None:
    """Run static/plotly-serial.js in this browser's page before its first figure (viser 1.1 has no public call
    for a page script: this is the message it sends plotly.min.js with; the script wraps Plotly when it is set)."""
    from viser import _messages
    gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=_plotly_serial_source()))


def _cable_colors(rgb) -> np.ndarray:
    """A drawn cable's colours, one per vertex (CABLE_POINTS - 1 segments of 2 points), never one uniform colour:
    viser 1.1's client keeps a line's first shader (with or without vertex colours) once it has drawn it."""
    return np.tile(np.asarray(rgb, np.uint8), (CABLE_POINTS - 1, 2, 1))


def _rot_z(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def _default_zeta(scenario: str = DEFAULT_SCENARIO) -> float:
    """The scenario's damping ([damping] zeta, the first if one per mode), else the simulator's default."""
    try:
        z = sim_adapter.scenario_zeta(scenario)
    except ParameterError:
        z = DEFAULT_ZETA                         # the simulator's default, its one owner
    z = z[0] if isinstance(z, (list, tuple)) else z
    return float(min(max(z, 0.0), 0.2))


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


class ExplorerServer:
    """The viser server of the explorer, with one :class:`ClientExplorer` per browser (at most ``max_clients``)."""

    def __init__(self, host: str | None = "127.0.0.1", port: int = 8080, *, max_clients: int = MAX_CLIENTS,
                 teacher_code: str | None = None):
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
        if explorer is not None:
            explorer.closed = True
        if explorer is not None and left_teacher:
            self._tell_followers("The teacher left", "The teacher's browser closed: you keep the last settings.")

    # -- teacher mode: the browser that gave the teacher code leads; browsers that tick "follow" copy it

    def check_code(self, code: str) -> bool:
        """The teacher code, compared in constant time (a guessing browser learns nothing from timing)."""
        return hmac.compare_digest(str(code).strip().encode(), self.teacher_code.encode())

    def claim_teacher(self, explorer: "ClientExplorer", code: str) -> bool:
        """Lead the class with the teacher code; a wrong code is refused (and counted), a take-over announced.

        Never silent: the previous teacher is told that another browser took over, every follower that
        the class has a new teacher, and the new teacher whom it replaced.
        """
        if not self.check_code(code):
            with self._lock:
                self.refused_codes += 1
            log.warning("a browser gave a wrong teacher code (refused; %d so far)", self.refused_codes)
            return False
        with self._lock:
            previous, self.teacher = self.teacher, explorer
        took_over = previous is not None and previous is not explorer and not previous.closed
        if took_over:
            previous.lost_lead()
        if previous is not explorer:
            self._tell_followers("New teacher" if took_over else "The teacher leads",
                                 "Another browser took over as the teacher: you now follow it." if took_over
                                 else "The teacher leads the class: you follow its rig, play, time.")
        explorer.got_lead(took_over)
        self.share(explorer)
        self.share_clock(explorer)
        self._refresh_class_status()
        return True

    def release_teacher(self, explorer: "ClientExplorer"):
        with self._lock:
            was = self.teacher is explorer
            if was:
                self.teacher = None
        if was:
            self._tell_followers("The teacher stopped leading", "You keep the last settings; untick follow to explore.")
            self._refresh_class_status()

    def _followers(self, teacher) -> list:
        with self._lock:
            if teacher is None or self.teacher is not teacher:
                return []
            return [e for e in self.clients.values() if e is not teacher and e.following and not e.closed]

    def _tell_followers(self, title: str, body: str):
        with self._lock:
            followers = [e for e in self.clients.values() if getattr(e, "following", False) and not e.closed]
        for f in followers:
            f.notify(title, body)
        self._refresh_class_status()

    def _refresh_class_status(self):
        with self._lock:
            explorers = list(self.clients.values())
        for e in explorers:
            refresh = getattr(e, "refresh_class_status", None)
            if refresh is not None and not e.closed:
                try:
                    refresh()
                except Exception:
                    log.debug("class status not sent", exc_info=True)

    def share(self, teacher: "ClientExplorer"):
        """Copy the teacher's controls to the followers (in a small pool: the teacher's callback returns at once)."""
        followers = self._followers(teacher)
        if not followers:
            return
        values = teacher.control_values()
        for f in followers:
            self._share_pool.submit(f.apply_controls, values)

    def share_clock(self, teacher: "ClientExplorer"):
        """The teacher's play/pause and time to the followers (after a play, pause, step or scrub)."""
        for f in self._followers(teacher):
            f.follow_clock(teacher.playing, teacher.t)

    def share_camera(self, teacher: "ClientExplorer"):
        """The teacher's camera to the followers that asked for it (at most :data:`CAMERA_SHARE_HZ`)."""
        now = time.perf_counter()
        if now - self._last_camera_share < 1.0 / CAMERA_SHARE_HZ:
            return
        self._last_camera_share = now
        cam = teacher.client.camera
        try:
            pose = (tuple(cam.position), tuple(cam.look_at), tuple(cam.up_direction))
        except AssertionError:              # no camera message from the teacher yet
            return
        for f in self._followers(teacher):
            if f.w_follow_camera.value:
                self._share_pool.submit(f.set_camera, *pose)

    def _animate(self):
        period = 1.0 / FPS
        last = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            dt, last = now - last, now
            with self._lock:
                explorers = list(self.clients.values())
            teacher = self.teacher
            if teacher is not None and teacher in explorers:       # the teacher's clock first: followers copy it
                explorers.remove(teacher)
                explorers.insert(0, teacher)
            for ex in explorers:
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


SHOWS = ["manoeuvre", "free vibration"] + [f"mode {i}" for i in range(1, N_MODES + 1)]

#: hover explanations (every control has one)
HINTS = {
    "scenario": "A rig of the paper (Tables 1-4): sets every parameter below to the scenario's values.",
    "material": "The link's material. The paper keeps the steel section: EI scales with E (EI = 0.1775 N m^2 x E/207 GPa).",
    "E": "Young's modulus of a custom material [GPa]; EI scales with it.",
    "density": "Density of a custom material [kg/m^3]; used only with 'scale rho with density'.",
    "scale_rho": "Off: the paper's choice (only EI changes with the material). On: rho scales with the density too.",
    "cables": "The two cables from the hub bar (+-D) to the tip. Off: the bare flexible link.",
    "k": "Axial stiffness of each cable [N/m]: the stiffer, the higher the first frequencies (chi grows).",
    "D": "Half-length of the hub bar [m]: the cables' anchors sit at y = +-D.",
    "mp": "Payload mass at the tip [kg] (Mp = mp/(rho L)).",
    "Jp": "Payload rotary inertia about its centre [kg m^2] (Gamma_p = Jp/(rho L^3)).",
    "T0": "Pretension of both cables [N]: it compresses the link, which buckles at the value shown below.",
    "clamped": "Ticked: the link is clamped to the hub. Unticked: a rotational hub spring k_hub.",
    "khub": "Stiffness of the hub's rotational spring, log10 [N m/rad].",
    "e": "Offset of the payload's centre beyond the link's tip [m].",
    "zeta": "Modal damping ratio of the simulation (the scenario's value by default).",
    "point_mass": "A point mass on the link (a sensor, a clamp): issue 11's located effect.",
    "m_s": "Mass of the point on the link [g].",
    "s_m": "Station of the point mass from the hub [m].",
    "hinge": "A rotational hinge in the link (a crack, a loose joint) of stiffness k_s.",
    "k_s": "Stiffness of the hinge, log10 [N m/rad]; very stiff = the intact link.",
    "s_k": "Station of the hinge from the hub [m] (0: the hub's compliance).",
    "show": "What the scene animates: the paper's manoeuvre (0 to 90 degrees in 1 s), a free vibration, or one mode shape.",
    "play": "Play or pause the animation.",
    "step": "Pause and advance by one frame (1/30 s of simulated time, or 1/30 of a mode's period).",
    "speed": "Speed of the animation; the manoeuvre and free vibration run in slow motion (the factor is shown).",
    "time": "Simulated time [s]: drag to scrub the animation.",
    "amp": "Tip amplitude of the free vibration and the mode shapes [mm] (real, before magnification).",
    "auto_mag": "Ticked: the magnification is chosen so the largest drawn deflection is 15 % of L.",
    "mag": "Manual magnification of the deflection (used when 'automatic' is unticked).",
    "frame": "Point the camera at the rig (keeps the current view: top or oblique).",
    "top": "Look straight down: the planar motion seen true.",
    "oblique": "Look from 40 degrees above the plane.",
    "reset": "Every control back to the scenario tang2021-steel, the view framed, the animation playing.",
    "code": "The teacher code printed by `cablelink serve` (or set with --teacher-code).",
    "lead": "Lead the class with the teacher code: followers get your rig, play, pause and time.",
    "unlead": "Stop leading the class.",
    "follow": "Follow the teacher: your rig, play, pause and time become the teacher's (your controls are locked).",
    "follow_camera": "Also follow the teacher's camera.",
}


# ----------------------------------------------------------------------------- input shaping (issue 12)

HINTS.update({
    "shaper": ("Input shaping of the manoeuvre: the hub command convolved with impulses designed from this rig's "
               "frequencies and damping (ZV: zero vibration; ZVD: also robust to a frequency error; EI: extra "
               "insensitive). The shaped move is drawn solid, the unshaped one translucent beside it."),
    "shaper_modes": ("How many of the rig's modes the shaper cancels (one shaper per mode, convolved): each mode "
                     "adds its damped period or half of it to the move."),
    "shaper_tol": "EI only: the residual vibration allowed at the design frequency [%] (the robustness bought with it).",
})
#: the explorer's modal model has this many modes (the simulator's default): the largest "modes shaped" offered
SHAPER_MODEL_MODES = sim_adapter.DEFAULT_MODES
SHAPER_INTRO = ("Pick a shaper: the manoeuvre (show = manoeuvre) is run shaped and unshaped on this rig; "
                "the shaped link is drawn solid, the unshaped one translucent, and the residual vibration and the "
                "sensitivity to a design-frequency error are shown here.")
#: the unshaped run's link and payload: the main ones' colours, translucent (the same rig, ghosted)
GHOST_OPACITY = 0.35


class OnceEach:
    """``fn(*key)`` computed once per key for all the browsers, also when they ask at the same moment.

    A class following its teacher asks for the same shaped pair and curve thirty times at once: the
    first caller computes, the others wait for its answer (a plain cache would let all thirty compute).
    The last ``size`` answers are kept; an exception reaches every waiter and is not kept.
    """

    def __init__(self, fn, size: int):
        self.fn, self.size = fn, size
        self.calls = 0                  # computations actually run
        self._lock = threading.Lock()
        self._answers: OrderedDict = OrderedDict()      # key -> Future

    def __call__(self, *key):
        with self._lock:
            future = self._answers.get(key)
            owner = future is None
            if owner:
                future = self._answers[key] = Future()
                self.calls += 1
                while len(self._answers) > self.size:
                    self._answers.popitem(last=False)
            else:
                self._answers.move_to_end(key)
        if owner:
            try:
                future.set_result(self.fn(*key))
            except BaseException as err:
                future.set_exception(err)
                with self._lock:
                    if self._answers.get(key) is future:
                        del self._answers[key]
        return future.result()

    def cache_clear(self):
        with self._lock:
            self._answers.clear()


def _compute_pair(rig: Rig, scenario: str, kind: str, modes: int, tolerance_pct, zeta: float):
    """The shaped and unshaped runs of one rig and shaper (:func:`sim_adapter.shaped_runs`) at the explorer's
    duration, output rate and frame rate."""
    return sim_adapter.shaped_runs(rig, scenario=scenario, shaper=kind, shaper_modes=modes,
                                   shaper_tolerance_pct=tolerance_pct, zeta=zeta, fs=RUN_FS, duration=RUN_DURATION_S,
                                   frame_fps=FPS)


def _compute_curve(rig: Rig, scenario: str, kind: str, modes: int, tolerance_pct, zeta: float) -> dict:
    """The sensitivity curve (:func:`sim_adapter.shaped_sensitivity`, delta -30..+30 %)."""
    return sim_adapter.shaped_sensitivity(rig, scenario=scenario, shaper=kind, shaper_modes=modes,
                                          shaper_tolerance_pct=tolerance_pct, zeta=zeta)


_shaped_pair = OnceEach(_compute_pair, 8)
_sensitivity_curve = OnceEach(_compute_curve, 16)


def shaper_modes_of(value) -> int:
    """The "modes shaped" control's value as a whole number, or a ParameterError naming ``shaper_modes``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError("shaper_modes", f"must be a whole number, got {value!r}") from None
    if not math.isfinite(v) or v != int(v):
        raise ParameterError("shaper_modes", f"must be a whole number, got {value!r}")
    return int(v)


class ClientExplorer:
    """One browser's controls, scene, plots and animation."""

    def __init__(self, client: viser.ClientHandle, hub: "ExplorerServer | None" = None):
        self.client = client
        self.hub = hub
        self.following = False
        self.leading = False
        self._applying = False
        self.gui, self.scene = client.gui, client.scene
        self.closed = False
        self.last_plot_ms = float("nan")
        self.playing = True
        self.t = 0.0                    # animation clock [s of simulated time]
        self.lock = threading.RLock()
        self.generation = 0
        sc = load_scenario(DEFAULT_SCENARIO, allow_path=False)
        self.rig = sc.rig
        self.base = self.rig
        self.scenario = DEFAULT_SCENARIO
        self.shapes = None
        self.shapes_from_fe = False
        self.run = None                 # a simulator Run when the manoeuvre is shown
        self.run_key = None
        self.sim_refusal: str | None = None   # the simulator's message when it cannot run this rig
        self.trace = np.zeros((3, TRACE_POINTS))
        self.trace_t = np.linspace(-TRACE_POINTS / TRACE_HZ, 0, TRACE_POINTS)
        self._next_trace = 0.0
        self._next_status = 0.0
        self.last_tensions = (0.0, 0.0)
        self.cable_states = ("slack", "slack")
        self.shown_labels = ("", "")    # the cables' 3D labels as last sent
        self.magnification = 1.0
        self.max_deflection = 0.0       # largest real |v| of what is shown [m]
        self.T_max = 1.0                # top of the tension colour scale [N]
        self.view = "top"
        self._framed = None             # (aspect, camera position) of the last framing
        self._sent: dict = {}           # last content sent per handle (send only what changed)
        self._recomputing = False       # one computation at a time per browser ...
        self._recompute_pending = False  # ... and at most one more, with the latest controls
        self.recomputes = 0             # computations actually run (a flood of events coalesced)
        self._init_shaping_state()
        self._build_gui()
        self._build_scene()
        self._build_ghost()
        self._set_scenario_controls(sc.rig)
        client.camera.on_update(lambda _c: self._camera_moved())
        self.recompute()
        self.frame_view("top")

    # ------------------------------------------------------------------ GUI

    def _send(self, handle, attr: str, value):
        """Assign ``handle.attr = value`` only if it differs from what was sent last (viser resends on every set)."""
        key = (id(handle), attr)
        if self._sent.get(key) == value:
            return
        self._sent[key] = value
        setattr(handle, attr, value)

    def _build_gui(self):
        gui, H = self.gui, HINTS
        gui.configure_theme(show_share_button=False, control_width="large", dark_mode=False)
        gui.add_markdown("**cablelink**: flexible link with two cables (Tang et al. 2021); hover a control for its meaning.")
        self.badge = gui.add_markdown("", visible=False)
        # created with the default rig's figure: each re-render of a plotly element in viser's client
        # can race a pending plotly redraw (a page error "_redrawFromAutoMarginCount"), so no empty first figure
        first = geo.frequency_figure(analyse(self.rig, N_MODES).to_json(), bool(self.rig.cables))
        _serialise_plotly(gui)
        self.fig = gui.add_plotly(first, config=geo.PLOTLY_CONFIG, aspect=PLOT_ASPECT)
        self._sent[(id(self.fig), "json")] = first.to_json()
        self.status = gui.add_markdown("")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Lesson", viser.Icon.SCHOOL):
            self.w_cables = gui.add_checkbox("cables", True, hint=H["cables"])
            r = self.rig
            self.w_k = gui.add_slider("k [N/m]", min=0.0, max=20000.0, step=100.0, initial_value=r.k, hint=H["k"])
            self.w_T0 = gui.add_slider("T0 [N]", min=0.0, max=6.0, step=0.1, initial_value=0.0, hint=H["T0"])
            self.t0_note = gui.add_markdown("")
            self.w_mp = gui.add_slider("mp [kg]", min=0.0, max=0.2, step=0.005, initial_value=r.mp, hint=H["mp"])
            self.w_show = gui.add_dropdown("show", SHOWS, initial_value=SHOWS[0], hint=H["show"])
            self._build_shaping_gui()
            buttons = gui.add_button_group("animation", ("pause", "step", "reset all"),
                                           hint=f"{H['play']} Step: {H['step']} Reset all: {H['reset']}")
            self.w_buttons = buttons
            self.w_play = buttons        # the play/pause label is the group's first option
            self.w_speed = gui.add_slider("speed", min=0.1, max=2.0, step=0.1, initial_value=1.0, hint=H["speed"])
            self.w_scrub = gui.add_slider("time [s]", min=0.0, max=10.0, step=0.01, initial_value=0.0, hint=H["time"])
            self.legend = gui.add_html(geo.tension_legend_html(1.0))
            self.live = gui.add_uplot(
                data=(self.trace_t, self.trace[0], self.trace[1], self.trace[2], np.zeros(TRACE_POINTS)),
                series=({"label": "t [s]"}, {"label": "tip [mm]", "stroke": "#285aaa", "scale": "mm"},
                        {"label": "T1 [N]", "stroke": "#dc3c14", "scale": "N"},
                        {"label": "T2 [N]", "stroke": "#e0a000", "scale": "N"},
                        {"label": "now", "stroke": "#000000", "width": 1.5, "scale": "now", "points": {"show": False}}),
                scales={"x": {"time": False}, "now": {"auto": False, "range": (0.0, 1.0)}},
                axes=({"label": "t [s]"}, {"scale": "mm", "label": "tip [mm]"},
                      {"scale": "N", "side": 1, "label": "tension [N]", "grid": {"show": False}}),
                title="tip and cable tensions (line: now)", aspect=2.2)
        with tabs.add_tab("Rig", viser.Icon.SETTINGS):
            names = scenario_names() or [DEFAULT_SCENARIO]
            self.w_scenario = gui.add_dropdown("scenario", names, hint=H["scenario"],
                                               initial_value=DEFAULT_SCENARIO if DEFAULT_SCENARIO in names else names[0])
            self.w_material = gui.add_dropdown("material", ("steel", "copper", "aluminium", "custom"),
                                               initial_value="steel", hint=H["material"])
            self.w_E = gui.add_number("E [GPa]", 207.0, min=1.0, max=1000.0, step=1.0, visible=False, hint=H["E"])
            self.w_density = gui.add_number("density [kg/m^3]", 7850.0, min=100.0, max=30000.0, step=10.0,
                                            visible=False, hint=H["density"])
            self.w_consistent = gui.add_checkbox("scale rho with density", False, hint=H["scale_rho"])
            self.w_D = gui.add_slider("D [m]", min=0.0, max=0.3, step=0.01, initial_value=r.D, hint=H["D"])
            self.w_Jp = gui.add_slider("Jp [kg m^2]", min=0.0, max=0.01, step=1e-6, initial_value=r.Jp, hint=H["Jp"])
            self.w_e = gui.add_slider("e [m]", min=-0.05, max=0.1, step=0.005, initial_value=0.0, hint=H["e"])
            self.w_clamped = gui.add_checkbox("clamped hub (k_hub = inf)", True, hint=H["clamped"])
            self.w_khub = gui.add_slider("log10 k_hub [N m/rad]", min=-1.0, max=4.0, step=0.1, initial_value=2.0,
                                         disabled=True, hint=H["khub"])
            self.w_zeta = gui.add_slider("damping zeta", min=0.0, max=0.2, step=0.001, initial_value=_default_zeta(),
                                         hint=H["zeta"])
            self.rig_note = gui.add_markdown("")
        with tabs.add_tab("Located", viser.Icon.MAP_PIN):
            self.w_point = gui.add_checkbox("point mass on the link", False, hint=H["point_mass"])
            self.w_ms = gui.add_slider("m_s [g]", min=0.5, max=50.0, step=0.5, initial_value=7.0, hint=H["m_s"])
            self.w_sm = gui.add_slider("s_m [m]", min=0.0, max=r.L, step=0.01, initial_value=0.5 * r.L, hint=H["s_m"])
            self.w_hinge = gui.add_checkbox("hinge in the link", False, hint=H["hinge"])
            self.w_ks = gui.add_slider("log10 k_s [N m/rad]", min=-0.5, max=3.0, step=0.1, initial_value=1.0,
                                       hint=H["k_s"])
            self.w_sk = gui.add_slider("s_k [m]", min=0.0, max=r.L, step=0.01, initial_value=0.3 * r.L, hint=H["s_k"])
            self.located_note = gui.add_markdown(
                "Frequencies: the exact segmented solver. Mode shapes: drawn from the FE model. "
                "The manoeuvre simulation does not model located effects yet.")
        with tabs.add_tab("View", viser.Icon.EYE):
            self.w_views = gui.add_button_group("camera", ("frame the rig", "top view", "oblique view"),
                                                hint=f"{H['frame']} Top: {H['top']} Oblique: {H['oblique']}")
            self.w_auto_mag = gui.add_checkbox("automatic magnification", True, hint=H["auto_mag"])
            self.w_mag = gui.add_slider("magnification", min=1.0, max=500.0, step=1.0, initial_value=10.0,
                                        hint=H["mag"])
            self.w_amp = gui.add_slider("tip amplitude [mm]", min=0.5, max=30.0, step=0.5, initial_value=5.0,
                                        hint=H["amp"])
            self.freq_md = gui.add_markdown("")
        with tabs.add_tab("Class", viser.Icon.USERS):
            self.w_code = gui.add_text("teacher code", "", hint=H["code"])
            self.w_lead = gui.add_button("lead the class", icon=viser.Icon.SCHOOL, hint=H["lead"])
            self.w_unlead = gui.add_button("stop leading", visible=False, hint=H["unlead"])
            self.w_follow = gui.add_checkbox("follow the teacher", False, hint=H["follow"])
            self.w_follow_camera = gui.add_checkbox("follow the teacher's camera too", False, hint=H["follow_camera"])
            self.class_md = gui.add_markdown("")

        for w in (self.w_k, self.w_D, self.w_mp, self.w_Jp, self.w_T0, self.w_khub, self.w_e, self.w_zeta,
                  self.w_cables, self.w_clamped, self.w_E, self.w_density, self.w_consistent,
                  self.w_point, self.w_ms, self.w_sm, self.w_hinge, self.w_ks, self.w_sk):
            w.on_update(lambda _e: self.recompute())
        self.w_material.on_update(lambda _e: self._material_changed())
        self.w_lead.on_click(lambda _e: self._lead())
        self.w_unlead.on_click(lambda _e: self._unlead())
        self.w_follow.on_update(lambda _e: self._follow_changed())
        self.w_follow_camera.on_update(lambda _e: self._follow_changed())
        self.w_scenario.on_update(lambda _e: self._scenario_changed())
        self.w_show.on_update(lambda _e: self._show_changed())
        self.w_buttons.on_click(lambda e: self._button(e.target.value))
        self.w_views.on_click(lambda e: self.frame_view({"top view": "top", "oblique view": "oblique"}
                                                        .get(e.target.value, self.view)))
        self.w_scrub.on_update(lambda e: self._scrubbed(e))
        self.w_mag.on_update(lambda _e: self._view_changed())
        self.w_auto_mag.on_update(lambda _e: self._view_changed())
        self.w_speed.on_update(lambda _e: self._share_if_teacher())
        self.w_amp.on_update(lambda _e: self._amp_changed())

    #: the controls a follower copies from the teacher (and that are locked while following)
    SHARED = ("w_scenario", "w_material", "w_E", "w_density", "w_consistent", "w_cables", "w_k", "w_D", "w_mp", "w_Jp",
              "w_T0", "w_clamped", "w_khub", "w_e", "w_zeta", "w_point", "w_ms", "w_sm", "w_hinge", "w_ks", "w_sk",
              "w_show", "w_speed", "w_amp", "w_mag", "w_auto_mag", "w_shaper", "w_shaper_modes", "w_shaper_tol")

    def control_values(self) -> dict:
        return {name: getattr(self, name).value for name in self.SHARED}

    def _set_controls(self, values: dict):
        """Set many controls with their callbacks muted, then recompute once."""
        with self.lock:
            self._applying = True
        try:
            if "w_scenario" in values and values["w_scenario"] != self.w_scenario.value:
                self.w_scenario.value = values["w_scenario"]
                self._load_scenario_base()
            for name, value in values.items():
                if name != "w_scenario":
                    getattr(self, name).value = value
            self.w_E.visible = self.w_density.visible = self.w_material.value == "custom"
        finally:
            with self.lock:
                self._applying = False
        self.recompute()

    def apply_controls(self, values: dict):
        """Take the teacher's settings: set every control, then recompute once."""
        if not self.following or self.closed:
            return
        self._set_controls(values)

    # -- teacher mode

    def notify(self, title: str, body: str, color: str = "blue"):
        try:
            self.client.add_notification(title, body, auto_close_seconds=8.0, color=color)
        except Exception:
            log.debug("notification not sent", exc_info=True)

    def _lead(self):
        hub = self.hub
        if hub is None:
            return
        if hub.claim_teacher(self, self.w_code.value):
            return
        self.w_code.value = ""
        self.class_md.content = "**Wrong teacher code: refused.** Leading the class needs the code `cablelink serve` printed."
        self.notify("Wrong teacher code", "Refused: ask for the code printed by `cablelink serve`.", color="red")

    def _unlead(self):
        self.leading = False
        self.w_unlead.visible = False
        self.w_lead.visible = True
        if self.hub is not None:
            self.hub.release_teacher(self)

    def got_lead(self, took_over: bool):
        self.leading = True
        self.w_code.value = ""
        self.w_lead.visible, self.w_unlead.visible = False, True
        if self.following:
            self.w_follow.value = False
        self.notify("You lead the class", "You took over from the previous teacher." if took_over
                    else "Followers now get your rig, play, pause and time.", color="green")

    def lost_lead(self):
        self.leading = False
        self.w_lead.visible, self.w_unlead.visible = True, False
        self.notify("Another browser took over", "Someone gave the teacher code and now leads the class.", color="red")

    def refresh_class_status(self):
        hub = self.hub
        if hub is None:
            return
        teacher = hub.teacher
        followers = sum(1 for e in list(hub.clients.values()) if getattr(e, "following", False))
        if teacher is self:
            text = f"**You lead the class** ({followers} following)."
        elif teacher is None:
            text = "No teacher leads the class now."
        else:
            text = f"A teacher leads the class ({followers} following)."
        self._send(self.class_md, "content", text)
        self._update_badge()

    def _update_badge(self):
        hub = self.hub
        teacher = hub.teacher if hub is not None else None
        if self.following:
            text = ("### 🎓 following the teacher\nrig, play, pause and time are the teacher's; untick *follow* "
                    "(Class tab) to explore alone." if teacher is not None and teacher is not self
                    else "### 🎓 following the teacher\n(no teacher leads yet: waiting)")
            self._send(self.badge, "content", text)
            self._send(self.badge, "visible", True)
        else:
            self._send(self.badge, "visible", False)

    def _follow_changed(self):
        self.following = bool(self.w_follow.value)
        for name in self.SHARED:
            getattr(self, name).disabled = self.following
        self.w_khub.disabled = self.following or bool(self.w_clamped.value)
        hub = self.hub
        if self.following and self.leading:
            self._unlead()
        if self.following and hub is not None and hub.teacher is not None and hub.teacher is not self:
            teacher = hub.teacher
            self.apply_controls(teacher.control_values())
            self.follow_clock(teacher.playing, teacher.t)
            if self.w_follow_camera.value:
                hub._last_camera_share = 0.0
                hub.share_camera(teacher)
        self._update_badge()
        if hub is not None:
            hub._refresh_class_status()

    def follow_clock(self, playing: bool, t: float):
        """The teacher's play state and time (a follower's clock is the teacher's)."""
        if self.playing != playing:
            self._set_playing(playing)
        with self.lock:
            self.t = float(t)
        if not playing:
            self.draw(self.t, force_status=True)

    def follow_tick(self, playing: bool, t: float):
        if self.playing != playing:
            self._set_playing(playing)
        if playing:
            with self.lock:
                self.t = float(t)
            self.draw(self.t)

    def set_camera(self, position, look_at, up):
        with self.client.atomic():
            self.client.camera.up_direction = up
            self.client.camera.position = position
            self.client.camera.look_at = look_at

    def _camera_moved(self):
        # the first camera messages come before the page has laid out its panel: frame again once the
        # canvas has its real aspect, unless the user has moved the camera since we framed it
        cam = self.client.camera
        try:
            aspect, position = float(cam.aspect), np.asarray(cam.position, float)
        except AssertionError:
            aspect, position = 0.0, None
        framed = self._framed
        if framed is not None and position is not None and aspect > 0 and abs(aspect / framed[0] - 1) > 0.03 \
                and np.allclose(position, framed[1], atol=1e-3):
            self._share_pool_frame()
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share_camera(self)

    def _share_if_teacher(self):
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share(self)

    # -- controls

    def _load_scenario_base(self):
        sc = load_scenario(self.w_scenario.value, allow_path=False)
        with self.lock:
            self.base, self.scenario = sc.rig, sc.name
        return sc

    def _set_scenario_controls(self, r: Rig):
        """Every rig control to the scenario's values; the material box shows the scenario's material."""
        material, E, density = geo.scenario_material(r)
        with self.lock:
            self._applying = True
        try:
            for w, v in ((self.w_k, r.k), (self.w_D, r.D), (self.w_mp, r.mp), (self.w_Jp, r.Jp), (self.w_T0, r.T0),
                         (self.w_e, r.e)):
                w.value = float(min(max(v, w.min), w.max))
            self.w_cables.value = bool(r.cables)
            self.w_clamped.value = math.isinf(r.k_hub)
            if not math.isinf(r.k_hub):
                self.w_khub.value = float(min(max(math.log10(r.k_hub), self.w_khub.min), self.w_khub.max))
            self.w_material.value = material
            self.w_E.value, self.w_density.value = E / 1e9, density
            self.w_E.visible = self.w_density.visible = material == "custom"
            self.w_sm.max = self.w_sk.max = float(r.L)
            self.w_point.value = r.m_s > 0
            if r.m_s > 0:
                self.w_ms.value = float(min(max(1e3 * r.m_s, self.w_ms.min), self.w_ms.max))
                self.w_sm.value = float(r.s_m)
            self.w_hinge.value = not math.isinf(r.k_s)
            if not math.isinf(r.k_s):
                self.w_ks.value = float(min(max(math.log10(r.k_s), self.w_ks.min), self.w_ks.max))
                self.w_sk.value = float(r.s_k)
        finally:
            with self.lock:
                self._applying = False

    def _material_changed(self):
        custom = self.w_material.value == "custom"
        self.w_E.visible = self.w_density.visible = custom
        if not custom and not self._applying:
            m = MATERIALS[self.w_material.value]
            with self.lock:
                self._applying = True
            try:
                self.w_E.value, self.w_density.value = m.E / 1e9, m.density
            finally:
                with self.lock:
                    self._applying = False
        self.recompute()

    def _scenario_changed(self):
        if self._applying:
            return
        try:
            sc = self._load_scenario_base()
        except ParameterError as err:
            self.status.content = f"**scenario**: {err.reason}"
            return
        self._set_scenario_controls(sc.rig)
        self.w_zeta.value = _default_zeta(sc.name)
        self.recompute()

    def _amp_changed(self):
        if self.w_show.value != "manoeuvre":
            self.recompute()

    def _show_changed(self):
        with self.lock:
            self.t = 0.0
        self.recompute()
        with self.lock:
            self._reset_trace(0.0)

    def _view_changed(self):
        self._update_magnification()
        self._share_if_teacher()
        self._redraw_still()

    def _set_playing(self, playing: bool):
        self.playing = bool(playing)
        label = "pause" if self.playing else "play"
        self._send(self.w_buttons, "options", (label, "step", "reset all"))

    def _button(self, which: str):
        if which in ("pause", "play"):
            self._set_playing(which == "play")
            if not self.playing:
                self.draw(self.t, force_status=True)
        elif which == "step":
            self._set_playing(False)
            with self.lock:
                self.t = self._wrap(self.t + self.step_size())
            self.draw(self.t, force_status=True)
        elif which == "reset all":
            self.reset_all()
            return
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share_clock(self)

    def step_size(self) -> float:
        """One frame of simulated time: 1/30 s of a run, 1/30 of the period of the shown mode."""
        if self.run is None and self.shapes is not None:
            return 1.0 / (FPS * max(float(self._shown_frequency()), 1e-9))
        return 1.0 / FPS

    def reset_all(self):
        """Every control to the default scenario and view, the animation playing from 0, the camera framed."""
        if self.following:
            return
        sc = load_scenario(DEFAULT_SCENARIO, allow_path=False)
        with self.lock:
            self._applying = True
        try:
            self.w_scenario.value = DEFAULT_SCENARIO
            self.w_show.value = SHOWS[0]
            self.w_speed.value, self.w_amp.value = 1.0, 5.0
            self.w_auto_mag.value, self.w_mag.value = True, 10.0
            self.w_consistent.value = False
            self.w_zeta.value = _default_zeta(DEFAULT_SCENARIO)
            self.w_point.value = self.w_hinge.value = False
            self.w_shaper.value, self.w_shaper_modes.value = "none", 2
            self.w_shaper_tol.value = 100 * DEFAULT_EI_TOLERANCE
        finally:
            with self.lock:
                self._applying = False
                self.base, self.scenario, self.t = sc.rig, sc.name, 0.0
        self._set_scenario_controls(sc.rig)
        self._set_playing(True)
        self.recompute()
        self.frame_view("top")
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share_clock(self)

    def _scrubbed(self, event):
        if event.client is None:        # our own updates of the slider while playing
            return
        with self.lock:
            self.t = float(self.w_scrub.value)
        if not self.playing:
            self.draw(self.t, force_status=True)
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share_clock(self)

    def _redraw_still(self):
        if not self.playing:
            self.draw(self.t, force_status=True)

    # ------------------------------------------------------------------ model

    def rig_from_controls(self) -> Rig:
        """The rig of this browser's controls over the chosen scenario (the material's scaling applied once)."""
        rig = geo.material_rig(self.base, self.w_material.value, 1e9 * float(self.w_E.value),
                               float(self.w_density.value), bool(self.w_consistent.value))
        located = dict(m_s=1e-3 * float(self.w_ms.value), s_m=float(self.w_sm.value)) if self.w_point.value \
            else dict(m_s=0.0, s_m=0.0)
        located.update(dict(k_s=10.0 ** float(self.w_ks.value), s_k=float(self.w_sk.value)) if self.w_hinge.value
                       else dict(k_s=math.inf, s_k=0.0))
        return rig.replace(
            k=float(self.w_k.value), D=float(self.w_D.value), mp=float(self.w_mp.value),
            Jp=float(self.w_Jp.value), cables=bool(self.w_cables.value), T0=float(self.w_T0.value), e=float(self.w_e.value),
            k_hub=math.inf if self.w_clamped.value else 10.0 ** float(self.w_khub.value), J_s=0.0, **located)

    def recompute(self):
        """Called on every control change (from viser's threadpool): new rig, plots, shapes.

        Coalesced: while one computation runs, further calls only mark the controls as changed, and
        the running thread computes once more with the latest values when it is done. A drag of 100
        events (or a flood of 500) is then two or three computations, and the final value is always
        the one computed last.
        """
        with self.lock:
            if self._recomputing:
                self._recompute_pending = True
                return
            self._recomputing = True
        try:
            while True:
                self._recompute_once()
                with self.lock:
                    if not self._recompute_pending:
                        self._recomputing = False
                        return
                    self._recompute_pending = False
        except BaseException:
            with self.lock:
                self._recomputing = self._recompute_pending = False
            raise

    #: the note beside the controls of each parameter (a refusal is shown where its cause is)
    def _note_for(self, name: str):
        if name in ("T0",):
            return self.t0_note
        if name in ("m_s", "J_s", "s_m", "k_s", "s_k"):
            return self.located_note
        if name in ("k", "mp", "cables"):
            return self.t0_note
        return self.rig_note

    def _show_error(self, name: str, text: str):
        note = self._note_for(name)
        with self.client.atomic():
            for other in {self.t0_note, self.located_note, self.rig_note} - {note}:
                self._send(other, "content", "")
            self._send(note, "content", f"⚠️ **{name}**: {text}")
            self._send(self.status, "content", f"⚠️ **{name}**: {text} (see the control)")

    def _recompute_once(self):
        if self._applying:          # a bulk copy of the teacher's settings: one recompute at its end
            return
        t_start = time.perf_counter()
        with self.lock:
            self.generation += 1
            self.recomputes += 1
            gen = self.generation
        self.w_khub.disabled = bool(self.w_clamped.value) or self.following
        try:
            rig = self.rig_from_controls()
            answer = analyse(rig, N_MODES).to_json()
            if rig.has_located_effects:     # mode_shapes refuses them: draw from the FE model's eigenvectors
                shapes, from_fe = geo.FEModeShapes(rig, N_MODES, FE_DRAW_ELEMENTS), True
            else:
                shapes, from_fe = mode_shapes(rig, N_MODES), False
        except ParameterError as err:
            self._show_error(err.name, err.reason)
            return
        except (ArithmeticError, ValueError) as err:     # a rig the solver cannot compute: said, never a dead page
            self._show_error("rig", f"cannot compute this rig: {err}")
            return
        fig = geo.frequency_figure(answer, bool(rig.cables))
        rows = "\n".join(f"| {i + 1} | {wo:.6g} | {w:.6g} | {c:.3f} |" for i, (wo, w, c) in
                         enumerate(zip(answer["without_cables_hz"], answer["with_cables_hz"], answer["chi"])))
        nd = answer["nondimensional"]
        md = (f"EI = {rig.EI:.4g} N m^2, rho = {rig.rho:.4g} kg/m, k = {rig.k:g} N/m\n\n"
              f"| mode | no cables [Hz] | cables [Hz] | chi |\n|---|---|---|---|\n{rows}\n\n"
              f"Mp = {nd['Mp']:.4g}, Gamma_p = {nd['Gamma_p']:.4g}, K = {nd['K']:.4g}")
        buckling = answer.get("buckling_T0_N")
        t0_text = (f"buckles at T0 = {buckling:.3g} N (both cables taut)" if buckling else
                   ("no buckling load claimed with a hinge" if not math.isinf(rig.k_s) else ""))
        if buckling and rig.T0 > 0.8 * buckling:
            t0_text = f"⚠️ **close to buckling**: T0 = {rig.T0:.2g} N of {buckling:.3g} N"
        with self.lock:
            if gen != self.generation:       # a newer slider position is already being computed
                return
            self.rig, self.shapes, self.shapes_from_fe = rig, shapes, from_fe
        with self.client.atomic():
            if self._sent.get((id(self.fig), "json")) != fig.to_json():   # the whole figure: only when it changed
                self._sent[(id(self.fig), "json")] = fig.to_json()
                self.fig.figure = fig
            self._send(self.freq_md, "content", md)
            self._send(self.t0_note, "content", t0_text)
            self._send(self.rig_note, "content", "")
            self._send(self.located_note, "content", self._located_text(rig))
            self._update_static_scene(rig)
        self.last_plot_ms = 1e3 * (time.perf_counter() - t_start)     # control change -> plots sent
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share(self)
        self._prepare_animation()
        self._request_shaping()
        self._update_magnification()
        if not self.playing:
            self.draw(self.t, force_status=True)

    def _located_text(self, rig: Rig) -> str:
        if not rig.has_located_effects:
            return "No located effect. Tick one: its frequencies come from the exact segmented solver."
        parts = []
        if rig.m_s > 0:
            parts.append(f"point mass {1e3 * rig.m_s:.1f} g at s = {rig.s_m:.2f} m (green ball)")
        if not math.isinf(rig.k_s):
            parts.append(f"hinge k_s = {rig.k_s:.3g} N m/rad at s = {rig.s_k:.2f} m (magenta joint)")
        return ("; ".join(parts) + ". Frequencies: the exact segmented solver; mode shapes: drawn from the FE model "
                f"({FE_DRAW_ELEMENTS} elements). The manoeuvre simulation does not model located effects yet.")

    def _prepare_animation(self):
        show = self.w_show.value
        if show in ("manoeuvre", "free vibration"):
            zeta = float(self.w_zeta.value)
            amp = 1e-3 * float(self.w_amp.value)
            key = (self.rig, self.scenario, zeta, show, amp if show == "free vibration" else None)
            if key != self.run_key:
                opts = dict(profile="hold", initial_tip=amp) if show == "free vibration" else {}
                try:
                    run = sim_adapter.simulate(self.rig, scenario=self.scenario, zeta=zeta, fs=RUN_FS,
                                               duration=RUN_DURATION_S, frame_fps=FPS, **opts)
                except ParameterError as err:       # e.g. located effects: the simulator's own message, shown
                    with self.lock:
                        self.run, self.run_key, self.sim_refusal = None, key, f"{err.name}: {err.reason}"
                    if self.rig.has_located_effects:      # the simulator's whole message beside the controls
                        self._send(self.located_note, "content",
                                   self._located_text(self.rig) + f"\n\n⚠️ simulator: **{err.name}**: {err.reason}")
                    return
                except Exception as err:            # shown, never a crash of the page
                    with self.lock:
                        self.run, self.run_key, self.sim_refusal = None, key, f"simulation failed: {err}"
                    return
                with self.lock:
                    self.run, self.run_key, self.t, self.sim_refusal = run, key, 0.0, None
                self._show_run(run)
        else:
            with self.lock:
                self.run, self.run_key, self.sim_refusal = None, None, None
            self.w_scrub.max = 10.0
        self._send(self.legend, "visible", bool(self.rig.cables))
        if self.run is None and self.shapes is not None:
            amp = 1e-3 * float(self.w_amp.value)
            self.T_max = max(max(cable_tensions(self.rig, amp)), max(cable_tensions(self.rig, -amp)), 1e-3)
            self._send(self.legend, "content", geo.tension_legend_html(self.T_max))

    def _reset_trace(self, t: float):
        """An empty rolling window ending at simulated time t (its samples TRACE_HZ apart in real time)."""
        dt = max(self.time_rate(), 1e-6) / TRACE_HZ
        self.trace_t = t - dt * np.arange(TRACE_POINTS)[::-1]
        self.trace[:] = 0.0

    def _send_live(self, t: float):
        """The live plot: the run's series (or the rolling trace) and the 'now' line at t (a step of its scale)."""
        if self.run is not None:
            x, tip, T1, T2 = self._run_plot
        else:
            x, tip, T1, T2 = self.trace_t, self.trace[0], self.trace[1], self.trace[2]
        now = np.where(x < t, -1.0, 2.0)        # clipped outside [0, 1]: only the jump at t is drawn
        self.live.data = (x, tip, T1, T2, now)

    def _update_magnification(self):
        """The drawn factor (automatic: the largest drawn deflection 15 % of L) and the real deflection."""
        rig, run, shapes = self.rig, self.run, self.shapes
        if run is not None and run.frame_v.size:
            vmax = max(float(np.max(np.abs(run.frame_v))), self._ghost_max_deflection())
        elif shapes is not None:
            s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
            psi = shapes(s)[self._shown_mode()]
            ref = psi[-1] if abs(psi[-1]) > 1e-6 * np.max(np.abs(psi)) else np.max(np.abs(psi))
            vmax = 1e-3 * float(self.w_amp.value) * float(np.max(np.abs(psi)) / abs(ref))
        else:
            vmax = 0.0
        self.max_deflection = vmax
        self.magnification = (geo.auto_magnification(vmax, rig.L) if self.w_auto_mag.value
                              else float(self.w_mag.value))
        self.w_mag.disabled = bool(self.w_auto_mag.value) or self.following
        mode = "automatic" if self.w_auto_mag.value else "manual"
        text = (f"deflection drawn x{self.magnification:g} ({mode})" if self.magnification != 1
                else f"deflection to scale ({mode})")
        self._send(self.mag_label, "text", text)

    # ------------------------------------------------------------------ scene

    def _build_scene(self):
        sc, rig = self.scene, self.rig
        sc.add_grid("/ground", width=1.6, height=1.6, plane="xy", cell_size=0.1, section_size=0.5,
                    position=(0.3, 0.3, -0.06), cell_color=(235, 235, 235), section_color=(215, 215, 215))
        # a 0.5 m scale bar with 0.1 m ticks, beside the link
        ticks = [[[x, -0.2, -0.055], [x, -0.18, -0.055]] for x in np.arange(0.0, 0.51, 0.1)]
        sc.add_line_segments("/scale", np.array([[[0.0, -0.19, -0.055], [0.5, -0.19, -0.055]]] + ticks, np.float32),
                             colors=(30, 30, 30), thickness=0.004)
        sc.add_label("/scale/label", "0.5 m (grid 0.1 m)", position=(0.25, -0.22, -0.05), anchor="top-center")
        self.frame = sc.add_frame("/rig", show_axes=False)
        sc.add_cylinder("/rig/hub", radius=0.035, height=0.05, color=(60, 60, 60), wxyz=(1, 0, 0, 0))
        sc.add_label("/rig/hub/label", "hub", position=(-0.05, 0.0, 0.03), anchor="center-right")
        self.bar = sc.add_box("/rig/bar", color=(30, 30, 30), dimensions=(0.02, 0.2, 0.02))
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        self.link = sc.add_mesh_simple(
            "/rig/link", geo.link_prism(s, np.zeros_like(s), geo.LINK_DRAWN_THICKNESS * rig.L, geo.LINK_DRAWN_HEIGHT * rig.L),
            geo.link_prism_faces(s.size), color=LINK_COLOR, side="double", flat_shading=True)
        drawn, _ = geo.payload_sizes(rig)
        self.payload = sc.add_box("/rig/payload", color=PAYLOAD_COLOR, dimensions=drawn, position=(rig.L, 0, 0))
        self.payload_label = sc.add_label("/rig/payload/label", geo.payload_label(rig), position=(0.0, 0.0, 0.04),
                                          anchor="bottom-center", font_screen_scale=0.8)
        self.mass = sc.add_icosphere("/rig/mass", radius=0.018, color=MASS_COLOR, visible=False)
        self.hinge = sc.add_cylinder("/rig/hinge", radius=0.016, height=0.07, color=HINGE_COLOR, visible=False)
        # per-vertex colours from the start, as every frame sends them: a line that viser 1.1's client drew once
        # with a uniform colour ignores the per-vertex colours sent later (drawn white-grey, "taut" or not)
        self.cable1 = sc.add_line_segments("/rig/cable1", np.zeros((CABLE_POINTS - 1, 2, 3), np.float32),
                                           colors=_cable_colors(SLACK_COLOR), thickness=0.006)
        self.cable2 = sc.add_line_segments("/rig/cable2", np.zeros((CABLE_POINTS - 1, 2, 3), np.float32),
                                           colors=_cable_colors(SLACK_COLOR), thickness=0.006)
        self.t1_label = sc.add_label("/rig/t1", "", position=(0.3, 0.1, 0.02), anchor="bottom-center")
        self.t2_label = sc.add_label("/rig/t2", "", position=(0.3, -0.1, 0.02), anchor="top-center")
        self.mag_label = sc.add_label("/mag", "", position=(-0.1, -0.12, 0.0), anchor="top-left")
        self.warn_label = sc.add_label("/warning", "", position=(-0.1, 0.55, 0.0), anchor="bottom-left", visible=False)

    def _update_static_scene(self, rig: Rig):
        """Payload, bar and located-effect markers of a new rig (inside the caller's atomic block)."""
        drawn, _ = geo.payload_sizes(rig)
        self._send(self.payload, "dimensions", drawn)
        self._send(self.payload_label, "text", geo.payload_label(rig))
        self._send(self.bar, "dimensions", (0.02, max(2 * rig.D, 0.02), 0.02))
        self._send(self.mass, "visible", rig.m_s > 0)
        self._send(self.hinge, "visible", not math.isinf(rig.k_s))

    def _theta_max(self) -> float:
        run = self.run
        if run is not None and run.frame_theta.size:
            return float(np.max(np.abs(run.frame_theta)))
        return math.pi / 2 if self.w_show.value == "manoeuvre" else 0.0

    def frame_view(self, view: str | None = None):
        """Frame the camera on the rig's swept area, from above ("top") or obliquely."""
        self.view = view or self.view
        cam = self.client.camera
        try:
            aspect, fov = float(cam.aspect), float(cam.fov)
        except AssertionError:          # no camera message yet
            aspect, fov = 1.3, math.radians(60)
        if not (aspect > 0 and fov > 0):
            aspect, fov = 1.3, math.radians(60)
        pose = geo.frame_camera(self.rig, self.view, aspect, fov, self._theta_max())
        self._framed = (aspect, np.asarray(pose.position, float))
        try:
            self.set_camera(pose.position, pose.look_at, pose.up)
        except Exception:
            log.debug("camera not set", exc_info=True)

    def _share_pool_frame(self):
        threading.Thread(target=self.frame_view, name="cablelink-frame", daemon=True).start()

    def _shown_mode(self) -> int:
        mode = int(self.w_show.value.split()[-1]) - 1 if self.w_show.value.startswith("mode") else 0
        return min(mode, len(self.shapes.omega) - 1) if self.shapes is not None else 0

    def _shown_frequency(self) -> float:
        return float(self.shapes.frequencies_hz[self._shown_mode()])

    def state_at(self, t: float):
        """(theta, s, v(s), v'(L), tip_v, T1, T2) at animation time t: simulator frames or a mode shape."""
        rig, shapes, run = self.rig, self.shapes, self.run
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        if run is not None and run.frame_t.size:
            i = geo.frame_index(run.frame_t, t)
            if run.frame_s.size > 2:
                v = np.interp(s, run.frame_s, run.frame_v[i])
            else:
                psi = shapes(s)[0]
                v = float(run.frame_v[i, -1]) * psi / psi[-1]
            tip = float(v[-1])
            slope = float((v[-1] - v[-2]) / (s[-1] - s[-2]))
            return float(run.frame_theta[i]), s, v, slope, tip, float(run.frame_T1[i]), float(run.frame_T2[i])
        mode = self._shown_mode()
        psi = shapes(s)[mode]
        dpsi_L = float(shapes(rig.L, 1)[mode, 0])
        ref = psi[-1] if abs(psi[-1]) > 1e-6 * np.max(np.abs(psi)) else np.max(np.abs(psi))
        q = 1e-3 * float(self.w_amp.value) / ref
        phase = math.sin(float(shapes.omega[mode]) * t)
        v = q * psi * phase
        tip = float(v[-1])
        T1, T2 = cable_tensions(rig, tip)
        return 0.0, s, v, q * dpsi_L * phase, tip, T1, T2

    def time_rate(self) -> float:
        """Simulated seconds per real second: slow motion (shown in the status)."""
        speed = float(self.w_speed.value)
        if self.run is None and self.shapes is not None:
            return speed * min(1.0, 1.0 / max(self._shown_frequency(), 1e-9))
        return speed * SLOW_MOTION

    def _wrap(self, t: float) -> float:
        run = self.run
        if run is not None and run.frame_t.size and t > float(run.frame_t[-1]):
            return 0.0
        return t

    def tick(self, dt: float):
        with self.lock:
            self.t = self._wrap(self.t + dt * self.time_rate())
            t = self.t
        self.draw(t)

    def draw(self, t: float, force_status: bool = False):
        """One frame at time t: link, payload, cables, their labels and colours from one state."""
        if self.shapes is None:
            return
        theta, s, v, slope, tip, T1, T2 = self.state_at(t)
        rig = self.rig
        M = self.magnification
        vd = M * v
        pose = geo.link_pose(rig, s, v, slope, M)
        verts, tip_pt, ang, box_pos = pose.vertices, pose.tip, pose.payload_angle, pose.payload_position
        a1, a2 = np.array([0.0, rig.D, 0.0], np.float32), np.array([0.0, -rig.D, 0.0], np.float32)
        states, texts = [], []
        now = time.perf_counter()
        with self.client.atomic():
            self.frame.wxyz = _rot_z(theta)
            self.link.vertices = verts
            self.payload.position = tuple(box_pos)
            self.payload.wxyz = _rot_z(ang)
            self._draw_ghost(t, M)
            if rig.m_s > 0:
                self.mass.position = (rig.s_m, float(np.interp(rig.s_m, s, vd)), 0.0)
            if not math.isinf(rig.k_s):
                self.hinge.position = (rig.s_k, float(np.interp(rig.s_k, s, vd)), 0.0)
            for i, (cable, anchor, T) in enumerate(((self.cable1, a1, T1), (self.cable2, a2, T2))):
                taut = geo.is_taut(rig, T)              # one rule for the colour, the shape and the label
                state = "taut" if taut else ("slack" if rig.cables else "off")
                states.append(state)
                texts.append(f"cable {i + 1}: taut {newtons(T)}" if taut else f"cable {i + 1}: {state}")
                self._send(cable, "visible", bool(rig.cables))
                cable.points = geo.cable_polyline(anchor, tip_pt, taut, CABLE_POINTS)
                color = tuple(int(c) for c in (geo.tension_color(T, self.T_max) if taut else SLACK_COLOR))
                if self._sent.get((id(cable), "rgb")) != color:
                    self._sent[(id(cable), "rgb")] = color
                    cable.colors = _cable_colors(color)
                self._send(cable, "thickness", 0.012 if taut else 0.005)
            for label, anchor, text in ((self.t1_label, a1, texts[0]), (self.t2_label, a2, texts[1])):
                self._send(label, "visible", bool(rig.cables))
                label.position = tuple((anchor + tip_pt) / 2 + np.array([0, 0.05 * np.sign(anchor[1] or 1), 0.02],
                                                                        np.float32))
                self._send(label, "text", text)
            # the status line is throttled, but never lags a swap: it says what the cables show
            if force_status or now >= self._next_status or tuple(states) != self.cable_states:
                self._next_status = now + 1.0 / STATUS_HZ
                self._send(self.status, "content", self._status_text(t, tip, T1, T2, states))
                warning = geo.deflection_warning(self.max_deflection, rig.L)
                self._send(self.warn_label, "visible", warning is not None)
                if warning:
                    self._send(self.warn_label, "text", f"⚠ real deflection {1e3 * self.max_deflection:.0f} mm = "
                               f"{100 * self.max_deflection / rig.L:.0f} % of L: beyond the small-deflection model")
                if self.playing:
                    self.w_scrub.value = round(min(t, self.w_scrub.max), 2)
            if force_status or now >= self._next_trace:
                self._next_trace = now + 1.0 / TRACE_HZ
                last = float(self.trace_t[-1])
                if self.run is None and (t < last - 1e-9 or t > last + 2.0):   # a new show, a scrub back, a jump
                    self._reset_trace(t)
                    last = float(self.trace_t[-1])
                if self.run is None and t > last + 1e-9:
                    self.trace = np.roll(self.trace, -1, axis=1)
                    self.trace[:, -1] = (1e3 * tip, T1, T2)
                    self.trace_t = np.roll(self.trace_t, -1)
                    self.trace_t[-1] = t
                self._send_live(t)
        self.cable_states = tuple(states)
        self.last_tensions = (T1, T2)
        self.shown_labels = tuple(texts)

    def _status_text(self, t, tip, T1, T2, states) -> str:
        rate = self.time_rate()
        slow = f" (slow motion x{1 / rate:.3g})" if rate < 0.999 else ""
        paused = " · paused" if not self.playing else ""
        c = [f"{st} {newtons(T)}" if st == "taut" else st for st, T in zip(states, (T1, T2))]
        text = (f"t = {t:.2f} s{slow}{paused} · tip {1e3 * tip:+.2f} mm · drawn x{self.magnification:g} · "
                f"cable 1 (+D): {c[0]} · cable 2 (-D): {c[1]}")
        if self.sim_refusal:
            text += (f"\n\n⚠️ **{self.w_show.value} not simulated**: {self.sim_refusal.split(';')[0]}; "
                     f"showing mode 1 instead.")
        warning = geo.deflection_warning(self.max_deflection, self.rig.L)
        if warning:
            text += f"\n\n⚠️ **small-deflection model exceeded**: {warning}"
        return text

    # ------------------------------------------------------------------ input shaping (issue 12)
    # The picker's runs are computed in this browser's own worker thread, coalesced like recompute():
    # one computation at a time, then once more with the latest controls; never in viser's event loop.

    def _init_shaping_state(self):
        self.shaped = None              # the ShapedRuns animated now (main link shaped, ghost unshaped), or None
        self.shaped_key = None          # (run_key, kind, modes, tolerance %) of it
        self.ghost_run = None           # the unshaped Run drawn translucent, or None
        self.sensitivity_key = None     # the curve in the panel: (rig, scenario, zeta, kind, modes, tolerance %)
        self.shaping_error: str | None = None   # the message beside the picker, when the pair cannot be run
        self._shaping_busy = False
        self._shaping_pending = False
        self.shapings = 0               # shaping computations actually run (a flood of events coalesced)

    def _build_shaping_gui(self):
        """A folder under "show" (closed, one line; a sixth tab would wrap the tab bar onto two lines)."""
        gui, H = self.gui, HINTS
        self.shaping_folder = gui.add_folder("input shaping", expand_by_default=False)
        with self.shaping_folder:
            self._build_shaping_controls(gui, H)

    def _build_shaping_controls(self, gui, H):
        self.w_shaper = gui.add_dropdown("shaper", tuple(geo.SHAPER_CHOICES), initial_value="none", hint=H["shaper"])
        self.w_shaper_modes = gui.add_number("modes shaped", 2, min=1, max=SHAPER_MODEL_MODES, step=1,
                                             hint=H["shaper_modes"])
        self.w_shaper_tol = gui.add_slider("EI tolerance [%]", min=0.5, max=20.0, step=0.5,
                                           initial_value=100 * DEFAULT_EI_TOLERANCE, visible=False,
                                           hint=H["shaper_tol"])
        self.shaper_note = gui.add_markdown(SHAPER_INTRO)
        self.residual_md = gui.add_markdown("", visible=False)
        # hidden until its first curve: the client mounts it then, drawn once with the real figure
        self.sens_fig = gui.add_plotly(geo.FigureJSON(dict(data=[], layout=dict(template="none"))),
                                       config=geo.PLOTLY_CONFIG, aspect=PLOT_ASPECT, visible=False)
        for w in (self.w_shaper, self.w_shaper_modes, self.w_shaper_tol):
            w.on_update(lambda _e: self._shaper_changed())

    def _build_ghost(self):
        """The unshaped run's link and payload: translucent, in their own frame (their own hub angle)."""
        sc, rig = self.scene, self.rig
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        self.ghost_frame = sc.add_frame("/ghost", show_axes=False, visible=False)
        self._sent[(id(self.ghost_frame), "visible")] = False
        self.ghost_link = sc.add_mesh_simple(
            "/ghost/link", geo.link_prism(s, np.zeros_like(s), geo.LINK_DRAWN_THICKNESS * rig.L,
                                          geo.LINK_DRAWN_HEIGHT * rig.L),
            geo.link_prism_faces(s.size), color=LINK_COLOR, opacity=GHOST_OPACITY, side="double", flat_shading=True)
        drawn, _ = geo.payload_sizes(rig)
        self.ghost_payload = sc.add_box("/ghost/payload", color=PAYLOAD_COLOR, dimensions=drawn, opacity=GHOST_OPACITY,
                                        position=(rig.L, 0, 0))
        sc.add_label("/ghost/payload/label", "unshaped", position=(0.0, 0.0, -0.03), anchor="top-center",
                     font_screen_scale=0.8)

    def _ghost_max_deflection(self) -> float:
        ghost = self.ghost_run
        return float(np.max(np.abs(ghost.frame_v))) if ghost is not None and ghost.frame_v.size else 0.0

    def _draw_ghost(self, t: float, magnification: float):
        """The unshaped run at time t, drawn like the main link (inside draw()'s atomic block)."""
        ghost = self.ghost_run
        if ghost is None or not ghost.frame_t.size:
            return
        rig = ghost.result.rig
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        theta, v, slope = geo.run_state(ghost.frame_t, ghost.frame_theta, ghost.frame_s, ghost.frame_v, t, s)
        pose = geo.link_pose(rig, s, v, slope, magnification)
        self.ghost_frame.wxyz = _rot_z(theta)
        self.ghost_link.vertices = pose.vertices
        self.ghost_payload.position = tuple(pose.payload_position)
        self.ghost_payload.wxyz = _rot_z(pose.payload_angle)

    def _show_run(self, run):
        """A new run as the animated one: the time slider's range, the live plot's series, the tension scale."""
        self.w_scrub.max = float(run.frame_t[-1]) if run.frame_t.size else 1.0
        r = run.result
        step = max(1, int(math.ceil(r.time_s.size / RUN_PLOT_POINTS)))
        self._run_plot = (r.time_s[::step].copy(), 1e3 * r.tip_m[::step], r.tension1_N[::step].copy(),
                          r.tension2_N[::step].copy())
        self.T_max = max(float(np.max(run.frame_T1, initial=0.0)), float(np.max(run.frame_T2, initial=0.0)), 1e-3)
        self._send(self.legend, "content", geo.tension_legend_html(self.T_max))
        self._send_live(0.0)

    def _shaper_changed(self):
        self._send(self.w_shaper_tol, "visible", self.w_shaper.value == "EI")
        if self._applying:              # a bulk copy of the teacher's settings: its recompute asks for shaping
            return
        self._share_if_teacher()
        self._request_shaping()

    def _request_shaping(self):
        """Shape (or unshape) in this browser's worker; coalesced. Nothing at all while no shaper is picked."""
        with self.lock:
            if self.w_shaper.value == "none" and self.shaped is None and self.shaping_error is None \
                    and self.sensitivity_key is None:
                return
            if self._shaping_busy:
                self._shaping_pending = True
                return
            self._shaping_busy = True
        threading.Thread(target=self._shaping_worker, name="cablelink-shaping", daemon=True).start()

    def _shaping_worker(self):
        try:
            while not self.closed:
                try:
                    self._shape_once()
                except Exception as err:            # shown beside the picker, never a dead page
                    log.warning("shaping failed", exc_info=True)
                    self._shaping_message(f"⚠️ **shaping failed**: {err}")
                with self.lock:
                    if not self._shaping_pending:
                        return
                    self._shaping_pending = False
        finally:
            with self.lock:
                self._shaping_busy = self._shaping_pending = False

    def _shaping_message(self, text: str, error: bool = True):
        with self.lock:
            self.shaping_error = text if error else None
        self._send(self.shaper_note, "content", text)

    def _unshape(self, note: str, error: bool = True):
        """No shaped pair shown: the ghost and the residual hidden, the main link back to the unshaped run;
        ``note`` beside the picker (``error``: why the pair cannot be run)."""
        with self.lock:
            pair, self.shaped, self.shaped_key, self.ghost_run = self.shaped, None, None, None
            was_shown = pair is not None and self.run is pair.shaped
            if was_shown:
                self.run_key = None         # the explorer's own unshaped run is simulated again
        with self.client.atomic():
            self._send(self.ghost_frame, "visible", False)
            self._send(self.residual_md, "visible", False)
            self._send(self.sens_fig, "visible", False)
        self.sensitivity_key = None
        self._shaping_message(note, error=error)
        if was_shown:
            self.recompute()

    def _shape_once(self):
        with self.lock:
            self.shapings += 1
            run_key = self.run_key
        label = self.w_shaper.value
        kind = geo.SHAPER_CHOICES.get(label)
        if kind is None:
            self._unshape(SHAPER_INTRO, error=False)
            return
        if run_key is None or run_key[3] != "manoeuvre":
            self._unshape(f"ℹ️ The {label} shaper shapes the manoeuvre: choose **show = manoeuvre** "
                          "to see it shaped and unshaped.", error=False)
            return
        rig, scenario, zeta = run_key[0], run_key[1], run_key[2]
        try:
            modes = shaper_modes_of(self.w_shaper_modes.value)
        except ParameterError as err:
            self._unshape(f"⚠️ **{err.name}**: {err.reason}")
            return
        tol = float(self.w_shaper_tol.value) if kind == "ei" else None
        key = (run_key, kind, modes, tol)
        pair = self.shaped if self.shaped_key == key else None
        if pair is None:
            self._shaping_message(f"computing the {label} shaped and unshaped moves ...", error=False)
            try:
                pair = _shaped_pair(rig, scenario, kind, modes, tol, zeta)
            except ParameterError as err:
                hint = (f" (the explorer simulates {RUN_DURATION_S:g} s: fewer modes shaped, or ZV, is shorter)"
                        if err.name == "duration" else "")
                self._unshape(f"⚠️ **{err.name}**: {err.reason}{hint}")
                return
        with self.lock:
            if self.closed or self.run_key != run_key:      # a newer rig: its recompute asks again
                return
            installed = self.run is pair.shaped
            self.shaped, self.shaped_key, self.ghost_run = pair, key, pair.unshaped
            if not installed:
                self.run, self.t = pair.shaped, 0.0
        if not installed:
            self._show_run(pair.shaped)
        self._update_magnification()
        drawn, _ = geo.payload_sizes(pair.unshaped.result.rig)
        with self.client.atomic():
            self._send(self.ghost_payload, "dimensions", drawn)
            self._send(self.ghost_frame, "visible", True)
            self._send(self.residual_md, "content",
                       geo.shaping_residual_markdown(pair.shaper, pair.residual, pair.time_penalty_s))
            self._send(self.residual_md, "visible", True)
        self._shaping_message(f"{label} shaper on the manoeuvre ({modes} mode{'s' if modes != 1 else ''}).",
                              error=False)
        if not self.playing:
            self.draw(self.t, force_status=True)
        with self.lock:
            if self._shaping_pending:       # newer controls wait: the curve is for them
                return
        skey = (rig, scenario, zeta, kind, modes, tol)
        if skey == self.sensitivity_key:
            return
        self._shaping_message(f"{label} shaper on the manoeuvre; computing its sensitivity curve ...", error=False)
        curve = _sensitivity_curve(rig, scenario, kind, modes, tol, zeta)
        with self.lock:
            if self.closed or self.shaped_key != key or self._shaping_pending:
                return
        fig = geo.sensitivity_figure(curve)
        with self.client.atomic():
            self.sens_fig.figure = fig
            self._send(self.sens_fig, "visible", True)
        self.sensitivity_key = skey
        self._shaping_message(f"{label} shaper on the manoeuvre ({modes} mode{'s' if modes != 1 else ''}); "
                              "sensitivity: the design frequencies scaled by 1 + delta.", error=False)


def newtons(T: float) -> str:
    """A tension for a label: never "taut 0.00 N" (a small tension in mN, below 1 mN said so)."""
    if T >= 0.1:
        return f"{T:.2f} N"
    if T >= 1e-3:
        return f"{1e3 * T:.0f} mN"
    return "< 1 mN"


def cable_tensions(rig: Rig, tip_v: float) -> tuple[float, float]:
    """Tensions [N] of the cables anchored at (0, +D) and (0, -D) for a real tip deflection (no magnification).

    The simulator's cable law (:mod:`cablelink.solver.simulation.cables`): each cable's length from its
    anchor (0, +-D) to the tip (L, v), the tension T0 + k (l - l0) while positive (a cable cannot push).
    """
    if not rig.cables:
        return 0.0, 0.0
    *_, T1, T2 = cables_at(rig.L, float(tip_v), rig.D, rig.T0, rig.k, rest_length(rig.L, rig.D))
    return T1, T2
