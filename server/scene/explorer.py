"""One browser's explorer: :class:`ClientExplorer` = its controls, teacher mode, clock, figures, picker and
scene objects (one mixin each, in the modules beside this one), its state, and the coalesced recompute.
"""
from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING

import numpy as np
import viser

from cablelink.solver.frequencies import analyse
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import ParameterError, without_inert_cables
from cablelink.solver.scenario import load_scenario

from .. import scene_geometry as geo
from .clock import AnimationClock
from .config import DEFAULT_SCENARIO, N_MODES, TRACE_HZ, TRACE_POINTS
from .controls import Controls
from .figures import Figures, buckling_note, frequency_markdown
from .messages import inert_cables_hint, lesson_frequencies_markdown
from .objects import SceneObjects
from .picker import ShaperPicker
from .teacher import TeacherControls

if TYPE_CHECKING:
    from .hub import ExplorerServer



class ClientExplorer(Controls, TeacherControls, AnimationClock, Figures, ShaperPicker, SceneObjects):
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
        self.run_show: str | None = None      # the show of the run animated now
        self.compare_run = None               # the previous rig's run, drawn translucent while "compare" is ticked
        self.compare_text = ""
        self.browser_key: str | None = None   # this browser's key (its localStorage), given by the page script
        self._followed_values: dict = {}      # the teacher's settings last copied (a follower's change undone to them)
        self._outline = None                  # what the framing depends on (L, D, payload, e): reframed when it changes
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
        self._framing_lock = threading.Lock()   # one framing at a time (SceneObjects.frame_view)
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

    def _send(self, handle, attr: str, value):
        """Assign ``handle.attr = value`` only if it differs from what was sent last (viser resends on every set)."""
        key = (id(handle), attr)
        if self._sent.get(key) == value:
            return
        self._sent[key] = value
        setattr(handle, attr, value)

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
            chosen = self.rig_from_controls()
            rig = without_inert_cables(chosen)      # k = 0 or D = 0: the rig without cables, and a hint
            answer = analyse(rig, N_MODES).to_json()
            # located effects: the segmented link's modes, the time simulator's basis (one source for both)
            shapes, from_fe = mode_shapes(rig, N_MODES), False
        except ParameterError as err:
            self._show_error(err.name, err.reason)
            return
        except (ArithmeticError, ValueError) as err:     # a rig the solver cannot compute: said, never a dead page
            self._show_error("rig", f"cannot compute this rig: {err}")
            return
        fig = geo.frequency_figure(answer, bool(rig.cables))
        md, t0_text = frequency_markdown(rig, answer), buckling_note(rig, answer)
        hint = inert_cables_hint(chosen)
        if hint:
            t0_text = hint + ("\n\n" + t0_text if t0_text else "")
        with self.lock:
            if gen != self.generation:       # a newer slider position is already being computed
                return
            self.rig, self.shapes, self.shapes_from_fe = rig, shapes, from_fe
        with self.client.atomic():
            if self._sent.get((id(self.fig), "json")) != fig.to_json():   # the whole figure: only when it changed
                self._sent[(id(self.fig), "json")] = fig.to_json()
                self.fig.figure = fig
            self._send(self.freq_md, "content", md)
            self._send(self.lesson_freq_md, "content", lesson_frequencies_markdown(answer))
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
        outline = geo.framing_key(rig)
        if outline != self._outline:            # a longer link, a wider bar, a heavier payload: framed again
            first = self._outline is None
            self._outline = outline
            if not first:
                self.frame_view()
        if not self.playing:
            self.draw(self.t, force_status=True)
