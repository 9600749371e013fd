"""One browser's explorer: :class:`ClientExplorer`, the rig it shows and the coalesced recompute, composed of its
parts (each in the module beside this one, each owning its state and its viser handles):

- ``controls`` (:class:`~.controls.Controls`): the panel, the inputs, the rig they describe;
- ``roles`` (:class:`~.teacher.TeacherRole`): leading, following, the badge and the Class tab;
- ``clock`` (:class:`~.clock.AnimationClock`): play, pause, the time, the run animated;
- ``figures`` (:class:`~.figures.Figures`): the frequency figure, the status line, the live plot;
- ``picker`` (:class:`~.picker.ShaperPicker`): the shaped pair, its worker and curve;
- ``objects`` (:class:`~.objects.SceneObjects`): the 3D scene, its ghost, the camera's framing;
- ``tap`` (:class:`~.tap.TapView`): the tap the rig button and the backbone drawn as the link decays.

The parts talk through the explorer (``self.ex.is_following()``) and their methods (``self.ex.clock.time()``,
``self.ex.controls.show()``), never through a sibling's attributes or handles;
the explorer's flat names (``explorer.t``, ``explorer.w_k``) are views of its parts' state (:class:`~.handles.PartView`),
the interface the hub, the tests and the other modules read.
"""
from __future__ import annotations

import logging
import threading
import time
from typing import TYPE_CHECKING

import viser

from cablelink.solver.frequencies import analyse
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import ParameterError, Rig, without_inert_cables
from cablelink.solver.scenario import load_scenario

from .. import scene_geometry as geo
from .clock import AnimationClock
from .config import DEFAULT_SCENARIO, N_MODES
from .controls import Controls
from .figures import Figures, buckling_note, located_text
from .handles import PartView, Sender
from .messages import inert_cables_hint
from .objects import SceneObjects
from .picker import ShaperPicker
from .tap import TapView
from .teacher import TeacherRole

if TYPE_CHECKING:
    from .hub import ExplorerServer

log = logging.getLogger("cablelink.scene")


class ClientExplorer:
    """One browser's controls, scene, plots and animation: the parts composed, the rig they show."""

    SHARED = Controls.SHARED

    def __init__(self, client: viser.ClientHandle, hub: "ExplorerServer | None" = None):
        self.client = client
        self.hub = hub
        self.gui, self.scene = client.gui, client.scene
        self.closed = False
        self.lock = threading.RLock()
        self.send = Sender()            # one record of what was sent, for every part
        self.last_plot_ms = float("nan")
        self.generation = 0
        sc = load_scenario(DEFAULT_SCENARIO, allow_path=False)
        self.rig = sc.rig
        self.base = self.rig
        self.scenario = DEFAULT_SCENARIO
        self.shapes = None
        self.shapes_from_fe = False
        self._outline = None                  # what the framing depends on (L, D, payload, e): reframed when it changes
        self._recomputing = False       # one computation at a time per browser ...
        self._recompute_pending = False  # ... and at most one more, with the latest controls
        self.recomputes = 0             # computations actually run (a flood of events coalesced)
        self.roles = TeacherRole(self)
        self.figures = Figures(self)
        self.clock = AnimationClock(self)
        self.picker = ShaperPicker(self)
        self.objects = SceneObjects(self)
        self.tap = TapView(self)
        self.controls = Controls(self)
        self.controls.build()           # the panel, each part's handles at their places
        self.objects.build()
        self.controls.show_scenario(sc.rig)
        client.camera.on_update(lambda _c: self.objects.camera_moved())
        self.recompute()
        self.objects.frame_view("top")

    # ------------------------------------------------------------------ what the parts ask of each other
    def is_teacher(self) -> bool:
        """This browser leads the class."""
        return self.hub is not None and self.hub.teacher is self

    def is_following(self) -> bool:
        """This browser follows the teacher (its shared controls and clock are the teacher's)."""
        return self.roles.is_following()

    def share_if_teacher(self):
        if self.is_teacher():
            self.hub.share(self)

    def api_url(self) -> str | None:
        return getattr(self.hub, "api_url", None)

    def set_base(self, rig: Rig, scenario: str):
        """The chosen scenario's rig, under the controls."""
        with self.lock:
            self.base, self.scenario = rig, scenario

    def redraw_still(self):
        """A paused scene drawn again (a playing one is drawn by the next tick)."""
        if not self.clock.is_playing():
            self.draw(self.clock.time(), force_status=True)

    def notify(self, title: str, body: str, color: str = "blue"):
        try:
            self.client.add_notification(title, body, auto_close_seconds=8.0, color=color)
        except Exception:
            log.debug("notification not sent", exc_info=True)

    # ------------------------------------------------------------------ the hub's interface
    def draw(self, t: float, force_status: bool = False):
        self.objects.draw(t, force_status)
        self.tap.follow(t)

    def tick(self, dt: float):
        self.clock.tick(dt)

    def follow_tick(self, playing: bool, t: float):
        self.clock.follow_tick(playing, t)

    def follow_clock(self, playing: bool, t: float):
        self.clock.follow_clock(playing, t)

    def control_values(self) -> dict:
        """What a follower copies: the shared controls' values and the tap's state (:meth:`~.tap.TapView.shared`)."""
        return {**self.controls.values(), "tap": self.tap.shared()}

    def apply_controls(self, values: dict):
        self.roles.apply_controls(values)

    def got_lead(self, took_over: bool):
        self.roles.got_lead(took_over)

    def lost_lead(self):
        self.roles.lost_lead()

    def refresh_class_status(self):
        self.roles.refresh_class_status()

    def set_camera(self, position, look_at, up):
        with self.client.atomic():
            self.client.camera.up_direction = up
            self.client.camera.position = position
            self.client.camera.look_at = look_at

    def frame_view(self, view: str | None = None):
        self.objects.frame_view(view)

    def reset_all(self):
        self.controls.reset_all()

    # ------------------------------------------------------------------ the coalesced recompute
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
        controls, figures, objects = self.controls, self.figures, self.objects
        if controls.is_applying():  # a bulk copy of the teacher's settings: one recompute at its end
            return
        t_start = time.perf_counter()
        with self.lock:
            self.generation += 1
            self.recomputes += 1
            gen = self.generation
        controls.lock_hub_spring()
        try:
            chosen = controls.rig()
            rig = without_inert_cables(chosen)      # k = 0 or D = 0: the rig without cables, and a hint
            answer = analyse(rig, N_MODES).to_json()
            # located effects: the segmented link's modes, the time simulator's basis (one source for both)
            shapes, from_fe = mode_shapes(rig, N_MODES), False
        except ParameterError as err:
            controls.show_error(err.name, err.reason)
            return
        except (ArithmeticError, ValueError) as err:     # a rig the solver cannot compute: said, never a dead page
            controls.show_error("rig", f"cannot compute this rig: {err}")
            return
        fig = geo.frequency_figure(answer, bool(rig.cables))
        t0_text = buckling_note(rig, answer)
        hint = inert_cables_hint(chosen)
        if hint:
            t0_text = hint + ("\n\n" + t0_text if t0_text else "")
        with self.lock:
            if gen != self.generation:       # a newer slider position is already being computed
                return
            self.rig, self.shapes, self.shapes_from_fe = rig, shapes, from_fe
        with self.client.atomic():
            figures.show_rig(rig, answer, fig)
            controls.show_rig_notes(t0_text, located_text(rig))
            objects.update_static(rig)
        self.last_plot_ms = 1e3 * (time.perf_counter() - t_start)     # control change -> plots sent
        self.share_if_teacher()
        self.clock.prepare_animation()
        self.tap.run_changed()
        self.picker.request()
        objects.update_magnification()
        outline = geo.framing_key(rig)
        if outline != self._outline:            # a longer link, a wider bar, a heavier payload: framed again
            first = self._outline is None
            self._outline = outline
            if not first:
                objects.frame_view()
        self.redraw_still()


#: the explorer's flat names for its parts' state and handles (read by the hub, the tests, the pages' helpers)
_VIEWS = {
    "controls": ("w_cables", "w_k", "w_T0", "t0_note", "w_mp", "w_show", "w_buttons", "w_play", "w_buttons_locked",
                 "w_scrub", "w_compare", "w_speed", "w_scenario", "w_material", "w_E", "w_density", "w_consistent",
                 "w_D", "w_Jp", "w_e", "w_clamped", "w_khub", "w_zeta", "rig_note", "w_point", "w_ms", "w_Js", "w_sm",
                 "w_hinge", "w_ks", "w_sk", "located_note", "w_views", "w_auto_mag", "w_mag", "w_amp"),
    "roles": ("following", "leading", "browser_key", "badge", "w_explore", "w_code", "w_lead", "w_unlead",
              "w_follow", "w_follow_camera", "class_md", "attempts_md", "w_key"),
    "figures": ("fig", "status", "live", "legend", "freq_md", "lesson_freq_md", "trace", "trace_t", "T_max"),
    "clock": ("playing", "t", "run", "run_key", "sim_refusal", "run_show"),
    "picker": ("shaped", "shaped_key", "ghost_run", "sensitivity_key", "shaping_error", "shapings", "w_shaper",
               "w_shaper_modes", "w_shaper_tol", "shaper_note", "residual_md", "sens_fig", "shaping_folder"),
    "tap": ("w_tap",),
    "objects": ("frame", "bar", "link", "payload", "payload_label", "mass", "hinge", "cable1", "cable2", "t1_label",
                "t2_label", "mag_label", "warn_label", "ghost_frame", "ghost_link", "ghost_payload", "ghost_label",
                "magnification", "max_deflection", "view", "compare_run", "compare_text", "last_tensions",
                "cable_states", "shown_labels", "swaps"),
}
for _part, _names in _VIEWS.items():
    for _name in _names:
        setattr(ClientExplorer, _name, PartView(_part, _name))
del _part, _names, _name
