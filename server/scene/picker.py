"""The shaper picker (issue 12): the manoeuvre run shaped and unshaped, its residual and sensitivity curve.

The picker's runs are computed in this browser's own worker thread, coalesced like ``recompute()``:
one computation at a time, then once more with the latest controls; never in viser's event loop.
The pairs and curves are computed once for all the browsers (:class:`OnceEach`).
"""
from __future__ import annotations

import logging
import math
import threading
from collections import OrderedDict
from concurrent.futures import Future
from dataclasses import dataclass
from typing import TYPE_CHECKING

from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.shaping import DEFAULT_EI_TOLERANCE, MAX_SHAPER_MODES

from .. import scene_geometry as geo
from .. import sim_adapter
from .config import FPS, PLOT_ASPECT, RUN_DURATION_S, RUN_FS
from .hints import HINTS
from .messages import shaper_modes_refusal, student_refusal

if TYPE_CHECKING:
    from .explorer import ClientExplorer

log = logging.getLogger("cablelink.scene")


#: the explorer's modal model has this many modes (the simulator's default): the largest "modes shaped" offered
SHAPER_MODEL_MODES = sim_adapter.DEFAULT_MODES
#: the largest "modes shaped" a student may pick: the shaper's own limit, within the model's modes
SHAPER_MODES_MAX = min(MAX_SHAPER_MODES, SHAPER_MODEL_MODES)
SHAPER_INTRO = ("Pick a shaper: the manoeuvre (show = manoeuvre) is run shaped and unshaped on this rig; "
                "the shaped link is drawn solid, the unshaped one translucent, and the residual vibration and the "
                "sensitivity to a design-frequency error are shown here.")
#: the "modes shaped" control's first value, which "reset all" restores too
SHAPER_MODES_DEFAULT = 2


@dataclass(frozen=True)
class ShapingPlan:
    """What the picker does: shape with ``kind``, ``modes`` and (EI) ``tolerance_pct``, or, ``kind`` None,
    show ``note`` beside the picker (``error``: why the pair cannot be run)."""
    kind: str | None = None
    modes: int = 0
    tolerance_pct: float | None = None
    note: str = ""
    error: bool = False


def shaping_plan(label: str, run_key, modes_value, tolerance_value) -> ShapingPlan:
    """The picker's decision for the shaper ``label``, the explorer's ``run_key`` (rig, scenario, zeta, show, amp)
    and the "modes shaped" and "EI tolerance [%]" controls' values (pure: no browser, nothing computed).

    No shaper: the introduction. A show other than the manoeuvre: a note to choose it (only the manoeuvre is
    shaped). A "modes shaped" that is not a whole number: its :class:`ParameterError` as the note. Else the
    shaper's kind, its modes and (EI only) its tolerance.
    """
    kind = geo.SHAPER_CHOICES.get(label)
    if kind is None:
        return ShapingPlan(note=SHAPER_INTRO)
    if run_key is None or run_key[3] != "manoeuvre":
        return ShapingPlan(note=f"The {label} shaper shapes the manoeuvre: choose **show = manoeuvre** "
                                "to see it shaped and unshaped.")
    try:
        modes = shaper_modes_of(modes_value)
    except ParameterError as err:
        return ShapingPlan(note=shaper_modes_refusal(err.reason, SHAPER_MODES_MAX).markdown(), error=True)
    return ShapingPlan(kind=kind, modes=modes, tolerance_pct=float(tolerance_value) if kind == "ei" else None)


def shaping_refusal(err: ParameterError) -> str:
    """The note beside the picker when the shaped pair cannot be run (a shaped move longer than the run: a hint)."""
    if err.name == "shaper_modes":
        return shaper_modes_refusal(err.reason, SHAPER_MODES_MAX).markdown()
    if err.name == "duration":
        return (f"**Not shown: the shaped move.** It would last longer than the {RUN_DURATION_S:g} s the explorer "
                "simulates. Shape fewer modes, or pick ZV (the shortest shaper).")
    return student_refusal(err.name, err.reason).markdown()


def shaping_note(label: str, modes: int, stage: str = "shown") -> str:
    """The note beside the picker while the pair is ``"computing"``, once it is ``"shown"``, while its curve is
    computed (``"curve"``) and once the curve is drawn (``"done"``)."""
    plural = "s" if modes != 1 else ""
    return {"computing": f"computing the {label} shaped and unshaped moves ...",
            "shown": f"{label} shaper on the manoeuvre ({modes} mode{plural}).",
            "curve": f"{label} shaper on the manoeuvre; computing its sensitivity curve ...",
            "done": f"{label} shaper on the manoeuvre ({modes} mode{plural}); "
                    "sensitivity: the design frequencies scaled by 1 + delta."}[stage]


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


class ShaperPicker:
    """One browser's shaper picker: its controls, its worker (coalesced), the shaped pair animated, its curve."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.shaped = None              # the ShapedRuns animated now (main link shaped, ghost unshaped), or None
        self.shaped_key = None          # (run_key, kind, modes, tolerance %) of it
        self.ghost_run = None           # the unshaped Run drawn translucent, or None
        self.sensitivity_key = None     # the curve in the panel: (rig, scenario, zeta, kind, modes, tolerance %)
        self.shaping_error: str | None = None   # the message beside the picker, when the pair cannot be run
        self.busy = False               # the worker runs ...
        self._pending = False           # ... and once more with the latest controls
        self.shapings = 0               # shaping computations actually run (a flood of events coalesced)

    def ghost(self):
        """The unshaped run drawn translucent beside the shaped one, or None."""
        return self.ghost_run

    def build_gui(self, gui):
        """A folder under "show" (closed, one line; a sixth tab would wrap the tab bar onto two lines)."""
        H = HINTS
        self.shaping_folder = gui.add_folder("input shaping", expand_by_default=False)
        with self.shaping_folder:
            self.w_shaper = gui.add_dropdown("shaper", tuple(geo.SHAPER_CHOICES), initial_value="none",
                                             hint=H["shaper"])
            self.w_shaper_modes = gui.add_number("modes shaped", SHAPER_MODES_DEFAULT, min=1, max=SHAPER_MODES_MAX,
                                                 step=1, hint=H["shaper_modes"])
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

    def _shaper_changed(self):
        ex = self.ex
        ex.send(self.w_shaper_tol, "visible", self.w_shaper.value == "EI")
        if ex.controls.is_applying():        # a bulk copy of the teacher's settings: its recompute asks for shaping
            return
        ex.share_if_teacher()
        self.request()

    def request(self):
        """Shape (or unshape) in this browser's worker; coalesced. Nothing at all while no shaper is picked."""
        with self.ex.lock:
            if self.w_shaper.value == "none" and self.shaped is None and self.shaping_error is None \
                    and self.sensitivity_key is None:
                return
            if self.busy:
                self._pending = True
                return
            self.busy = True
        threading.Thread(target=self._worker, name="cablelink-shaping", daemon=True).start()

    def _worker(self):
        ex = self.ex
        try:
            while not ex.closed:
                try:
                    self._shape_once()
                except Exception as err:            # shown beside the picker, never a dead page
                    log.warning("shaping failed", exc_info=True)
                    self._message(f"**Not shown: the shaped move.** The shaping failed ({err}). Change a parameter back, or pick no shaper.")
                with ex.lock:
                    if not self._pending:
                        return
                    self._pending = False
        finally:
            with ex.lock:
                self.busy = self._pending = False

    def _message(self, text: str, error: bool = True):
        with self.ex.lock:
            self.shaping_error = text if error else None
        self.ex.send(self.shaper_note, "content", text)

    def _unshape(self, note: str, error: bool = True):
        """No shaped pair shown: the ghost and the residual hidden, the main link back to the unshaped run;
        ``note`` beside the picker (``error``: why the pair cannot be run)."""
        ex = self.ex
        clock = ex.clock
        with ex.lock:
            pair, self.shaped, self.shaped_key, self.ghost_run = self.shaped, None, None, None
            was_shown = pair is not None and clock.current_run() is pair.shaped
            if was_shown:
                clock.forget_run()          # the explorer's own unshaped run is simulated again
        with ex.client.atomic():
            ex.objects.hide_ghost()
            ex.send(self.residual_md, "visible", False)
            ex.send(self.sens_fig, "visible", False)
        self.sensitivity_key = None
        ex.objects.update_compare_ghost()
        self._message(note, error=error)
        if was_shown:
            ex.recompute()

    def _shape_once(self):
        ex = self.ex
        clock = ex.clock
        with ex.lock:
            self.shapings += 1
            run_key = clock.current_key()
        label = self.w_shaper.value
        plan = shaping_plan(label, run_key, self.w_shaper_modes.value, self.w_shaper_tol.value)
        if plan.kind is None:
            self._unshape(plan.note, error=plan.error)
            return
        rig, scenario, zeta = run_key[0], run_key[1], run_key[2]
        kind, modes, tol = plan.kind, plan.modes, plan.tolerance_pct
        key = (run_key, kind, modes, tol)
        pair = self.shaped if self.shaped_key == key else None
        if pair is None:
            self._message(shaping_note(label, modes, "computing"), error=False)
            try:
                pair = _shaped_pair(rig, scenario, kind, modes, tol, zeta)
            except ParameterError as err:
                self._unshape(shaping_refusal(err))
                return
        with ex.lock:
            if ex.closed or clock.current_key() != run_key:      # a newer rig: its recompute asks again
                return
            installed = clock.current_run() is pair.shaped
            self.shaped, self.shaped_key, self.ghost_run = pair, key, pair.unshaped
            if not installed:
                clock.animate(pair.shaped)
        if not installed:
            ex.figures.show_run(pair.shaped)
        ex.objects.update_magnification()
        ex.objects.show_ghost(pair.unshaped, "unshaped")
        with ex.client.atomic():
            ex.send(self.residual_md, "content",
                    geo.shaping_residual_markdown(pair.shaper, pair.residual, pair.time_penalty_s))
            ex.send(self.residual_md, "visible", True)
        self._message(shaping_note(label, modes, "shown"), error=False)
        if not clock.is_playing():
            ex.draw(clock.time(), force_status=True)
        with ex.lock:
            if self._pending:               # newer controls wait: the curve is for them
                return
        skey = (rig, scenario, zeta, kind, modes, tol)
        if skey == self.sensitivity_key:
            return
        self._message(shaping_note(label, modes, "curve"), error=False)
        curve = _sensitivity_curve(rig, scenario, kind, modes, tol, zeta)
        with ex.lock:
            if ex.closed or self.shaped_key != key or self._pending:
                return
        fig = geo.sensitivity_figure(curve)
        with ex.client.atomic():
            self.sens_fig.figure = fig
            ex.send(self.sens_fig, "visible", True)
        self.sensitivity_key = skey
        self._message(shaping_note(label, modes, "done"), error=False)
