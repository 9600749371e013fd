"""One browser's controls: the GUI built (tabs Lesson, Rig, Located, View, Class), their callbacks, the rig
they describe, the settings copied to and from the teacher, reset all.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from contextlib import contextmanager
from typing import TYPE_CHECKING

import viser

from cablelink.solver.parameters import MATERIALS, ParameterError, Rig
from cablelink.solver.scenario import load_scenario, scenario_names
from cablelink.solver.shaping import DEFAULT_EI_TOLERANCE
from cablelink.solver.stations import stations_from_list

from .. import scene_geometry as geo
from .config import DEFAULT_SCENARIO, SHOWS, default_zeta
from .hints import HINTS
from .messages import range_for, student_refusal
from .picker import SHAPER_MODES_DEFAULT
from .sliders import NUMBER_BOX_DIGITS, STATION_PARAMETERS, allowed_ranges, parameter_slider, shown_value, si_value
from .station_controls import StationControls

if TYPE_CHECKING:
    from .explorer import ClientExplorer

#: the view and animation controls' first values, which "reset all" restores too (their one owner)
VIEW_DEFAULTS = {"w_speed": 1.0, "w_amp": 5.0, "w_auto_mag": True, "w_mag": 10.0, "w_consistent": False}
#: the controls whose range a scenario's value is clamped to (the rest take the scenario's value as it is)
CLAMPED = ("w_k", "w_D", "w_mp", "w_Jp", "w_T0", "w_e", "w_khub", "w_ms", "w_Js", "w_ks")
#: what a follower cannot touch besides the shared controls: the animation's buttons, the time, compare
FOLLOWER_LOCKED = ("w_scrub", "w_compare")


def rig_from_values(base: Rig, values: Mapping) -> Rig:
    """The rig that the controls' values describe over a scenario's rig ``base`` (pure: no browser needed).

    Parameters
    ----------
    base : Rig
        The chosen scenario's rig (its L, EI, rho and the rest the controls do not show).
    values : mapping
        Control name (``w_k``, ``w_material``, ...: :attr:`Controls.SHARED`) to its value, in the
        controls' units: E [GPa], density [kg/m^3], the rig parameters' as their sliders show them
        (:func:`~.sliders.si_value`: m_s [g], J_s [kg m^2], k_hub and k_s as log10 [N m/rad]).

    The material's scaling is applied once (:func:`~cablelink.server.scene_geometry.material_rig`:
    EI with E, rho with the density only when ``w_consistent``); an unticked point mass is
    m_s = J_s = 0, an unticked hinge k_s = inf, a clamped hub k_hub = inf. ``stations`` (the further stations'
    JSON forms, :meth:`~.station_controls.StationControls.values`), when given, replace the scenario's.
    """
    v = values
    rig = geo.material_rig(base, v["w_material"], 1e9 * float(v["w_E"]), float(v["w_density"]), bool(v["w_consistent"]))
    located = dict(m_s=si_value("m_s", float(v["w_ms"])), J_s=si_value("J_s", float(v["w_Js"])),
                   s_m=float(v["w_sm"])) if v["w_point"] else dict(m_s=0.0, J_s=0.0, s_m=0.0)
    located.update(dict(k_s=si_value("k_s", float(v["w_ks"])), s_k=float(v["w_sk"])) if v["w_hinge"]
                   else dict(k_s=math.inf, s_k=0.0))
    return rig.replace(
        k=float(v["w_k"]), D=float(v["w_D"]), mp=float(v["w_mp"]), Jp=float(v["w_Jp"]), cables=bool(v["w_cables"]),
        T0=float(v["w_T0"]), e=float(v["w_e"]),
        k_hub=math.inf if v["w_clamped"] else si_value("k_hub", float(v["w_khub"])), **located,
        **({"stations": stations_from_list(v["stations"])} if "stations" in v else {}))


def scenario_settings(r: Rig, limits: Mapping) -> dict:
    """The rig controls' values that show a scenario's rig ``r``, in the order they are set (pure).

    ``limits`` maps each control of :data:`CLAMPED` to its (min, max): a value outside is clamped to
    the control's range. The material box shows the scenario's material
    (:func:`~cablelink.server.scene_geometry.scenario_material`); a control of an effect the rig does
    not have (a hub spring, a point mass, a hinge) keeps its value, only its box is unticked.
    """
    def clamp(name: str, value: float) -> float:
        lo, hi = limits[name]
        return float(min(max(value, lo), hi))

    material, E, density = geo.scenario_material(r)
    out = {name: clamp(name, value) for name, value in (("w_k", r.k), ("w_D", r.D), ("w_mp", r.mp), ("w_Jp", r.Jp),
                                                       ("w_T0", r.T0), ("w_e", r.e))}
    out["w_cables"] = bool(r.cables)
    out["w_clamped"] = math.isinf(r.k_hub)
    if not math.isinf(r.k_hub):
        out["w_khub"] = clamp("w_khub", shown_value("k_hub", r.k_hub))
    out["w_material"] = material
    out["w_E"], out["w_density"] = E / 1e9, density
    out["w_point"] = r.m_s > 0 or r.J_s > 0          # a point mass: its mass, its rotary inertia or both
    if out["w_point"]:
        out["w_ms"] = clamp("w_ms", shown_value("m_s", r.m_s))
        out["w_Js"] = clamp("w_Js", shown_value("J_s", r.J_s))
        out["w_sm"] = float(r.s_m)
    out["w_hinge"] = not math.isinf(r.k_s)
    if not math.isinf(r.k_s):
        out["w_ks"] = clamp("w_ks", shown_value("k_s", r.k_s))
        out["w_sk"] = float(r.s_k)
    return out


def reset_values() -> dict:
    """What "reset all" sets, in this order, before the default scenario's rig controls (pure)."""
    return {"w_scenario": DEFAULT_SCENARIO, "w_show": SHOWS[0], "w_speed": VIEW_DEFAULTS["w_speed"],
            "w_amp": VIEW_DEFAULTS["w_amp"], "w_auto_mag": VIEW_DEFAULTS["w_auto_mag"], "w_mag": VIEW_DEFAULTS["w_mag"],
            "w_consistent": VIEW_DEFAULTS["w_consistent"], "w_zeta": default_zeta(DEFAULT_SCENARIO),
            "w_point": False, "w_hinge": False, "w_shaper": "none", "w_shaper_modes": SHAPER_MODES_DEFAULT,
            "w_shaper_tol": 100 * DEFAULT_EI_TOLERANCE}


#: the parameter each ranged control sets (where its note is)
_PARAMETER_OF = {"w_k": "k", "w_D": "D", "w_mp": "mp", "w_Jp": "Jp", "w_T0": "T0", "w_e": "e", "w_khub": "k_hub",
                 "w_zeta": "zeta", "w_ms": "m_s", "w_Js": "J_s", "w_ks": "k_s"}


def note_for(name: str) -> str:
    """The note (``t0_note``, ``located_note`` or ``rig_note``) beside the controls of the parameter ``name``:
    a refusal is shown where its cause is."""
    if name in ("T0", "k", "mp", "cables"):
        return "t0_note"
    if name in ("m_s", "J_s", "s_m", "k_s", "s_k", "stations") or name.startswith("stations["):
        return "located_note"
    return "rig_note"


def _rule_slider(gui, name: str, rig: Rig, initial_value: float, hint: str, **kwargs):
    """The slider of the rig parameter ``name``: its label, range, step and scale from the one table of rules
    (solver/parameter_table.py, a station field's from solver/stations.py; :func:`~.sliders.parameter_slider`),
    scaled by ``rig``; ``initial_value`` as the slider shows it."""
    spec = parameter_slider(name, rig)
    return gui.add_slider(spec.label, min=spec.low, max=spec.high, step=spec.step,
                          initial_value=min(max(initial_value, spec.low), spec.high), hint=hint, **kwargs)


class Controls:
    """One browser's controls: the panel built (the other parts' handles at their places), the inputs' handles
    and callbacks, the rig they describe, the settings copied to and from the teacher, reset all."""

    #: the controls a follower copies from the teacher (and that are locked while following)
    SHARED = ("w_scenario", "w_material", "w_E", "w_density", "w_consistent", "w_cables", "w_k", "w_D", "w_mp", "w_Jp",
              "w_T0", "w_clamped", "w_khub", "w_e", "w_zeta", "w_point", "w_ms", "w_Js", "w_sm", "w_hinge", "w_ks", "w_sk",
              "w_show", "w_speed", "w_amp", "w_mag", "w_auto_mag", "w_shaper", "w_shaper_modes", "w_shaper_tol")

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.applying = False           # a bulk change of the controls: their callbacks muted (:meth:`muted`)
        self._last_good: dict = {}      # each ranged control's last value taken (a refused one is set back to it)
        self.handles: dict = {}         # control name (w_...) -> its handle, the picker's included
        #: what a typed value of each ranged control may be, read from the table of rules when the explorer opens
        self.allowed = allowed_ranges()

    def is_applying(self) -> bool:
        """A bulk change of the controls is under way (their callbacks muted: one recompute at its end)."""
        return self.applying

    @contextmanager
    def muted(self):
        """The controls' callbacks do nothing meanwhile (a bulk change: one recompute at its end, by the caller)."""
        with self.ex.lock:
            self.applying = True
        try:
            yield
        finally:
            with self.ex.lock:
                self.applying = False

    def build(self):
        """The panel (tabs Lesson, Rig, Located, View, Class), in its order: each part builds its own handles."""
        ex = self.ex
        gui, H, figures, roles = ex.gui, HINTS, ex.figures, ex.roles
        gui.configure_theme(show_share_button=False, control_width="large", dark_mode=False)
        gui.add_markdown("**cablelink** · hover a control for its meaning")
        roles.build_badge(gui)
        figures.build_figure(gui)
        tabs = gui.add_tab_group()
        with tabs.add_tab("Lesson", viser.Icon.SCHOOL):
            figures.build_lesson_table(gui)
            self.w_cables = gui.add_checkbox("cables", True, hint=H["cables"])
            r = ex.rig
            self.w_k = _rule_slider(gui, "k", r, r.k, H["k"])
            self.w_T0 = _rule_slider(gui, "T0", r, 0.0, H["T0"])
            self.t0_note = gui.add_markdown("")
            self.w_mp = _rule_slider(gui, "mp", r, r.mp, H["mp"])
            figures.build_live_plot(gui)
            self.w_show = gui.add_dropdown("show", SHOWS, initial_value=SHOWS[0], hint=H["show"])
            buttons = gui.add_button_group("animation", ("pause", "step", "reset all"),
                                           hint=f"{H['play']} Step: {H['step']} Reset all: {H['reset']}")
            self.w_buttons = buttons
            self.w_play = buttons        # the play/pause label is the group's first option
            # viser 1.1 cannot disable a button group: a follower sees this locked button in its place
            self.w_buttons_locked = gui.add_button("play, pause, step: the teacher's", disabled=True, visible=False,
                                                   hint="You follow the teacher: the animation is the teacher's.")
            self.w_scrub = gui.add_slider("time [s]", min=0.0, max=10.0, step=0.01, initial_value=0.0, hint=H["time"])
            self.w_compare = gui.add_checkbox("compare with the previous rig", False, hint=H["compare"])
            self.w_speed = gui.add_slider("speed", min=0.1, max=2.0, step=0.1, initial_value=VIEW_DEFAULTS["w_speed"],
                                          hint=H["speed"])
            ex.picker.build_gui(gui)
            ex.tap.build_gui(gui)
        with tabs.add_tab("Rig", viser.Icon.SETTINGS):
            names = scenario_names() or [DEFAULT_SCENARIO]
            self.w_scenario = gui.add_dropdown("scenario", names, hint=H["scenario"],
                                               initial_value=DEFAULT_SCENARIO if DEFAULT_SCENARIO in names else names[0])
            self.w_material = gui.add_dropdown("material", ("steel", "copper", "aluminium", "custom"),
                                               initial_value="steel", hint=H["material"])
            self.w_E = gui.add_number("E [GPa]", 207.0, min=1.0, max=1000.0, step=1.0, visible=False, hint=H["E"])
            self.w_density = gui.add_number("density [kg/m^3]", 7850.0, min=100.0, max=30000.0, step=10.0,
                                            visible=False, hint=H["density"])
            self.w_consistent = gui.add_checkbox("scale rho with density", VIEW_DEFAULTS["w_consistent"],
                                                 hint=H["scale_rho"])
            self.w_D = _rule_slider(gui, "D", r, r.D, H["D"])
            self.w_Jp = _rule_slider(gui, "Jp", r, r.Jp, H["Jp"])
            self.w_e = _rule_slider(gui, "e", r, 0.0, H["e"])
            self.w_clamped = gui.add_checkbox("clamped hub (k_hub = inf)", True, hint=H["clamped"])
            self.w_khub = _rule_slider(gui, "k_hub", r, 2.0, H["khub"], disabled=True)
            self.w_zeta = gui.add_slider("damping zeta", min=0.0, max=0.2, step=0.001, initial_value=default_zeta(),
                                         hint=H["zeta"])
            self.rig_note = gui.add_markdown("")
        with tabs.add_tab("Located", viser.Icon.MAP_PIN):
            self.w_point = gui.add_checkbox("point mass on the link", False, hint=H["point_mass"])
            self.w_ms = _rule_slider(gui, "m_s", r, 7.0, H["m_s"])
            self.w_Js = _rule_slider(gui, "J_s", r, 0.0, H["J_s"])
            self.w_sm = _rule_slider(gui, "s_m", r, 0.5 * r.L, H["s_m"])
            self.w_hinge = gui.add_checkbox("hinge in the link", False, hint=H["hinge"])
            self.w_ks = _rule_slider(gui, "k_s", r, 1.0, H["k_s"])
            self.w_sk = _rule_slider(gui, "s_k", r, 0.3 * r.L, H["s_k"])
            self.located_note = gui.add_markdown(
                "Frequencies and mode shapes: the exact segmented solver; the manoeuvre and the free vibration "
                "are simulated on the same modes.")
            self.stations = StationControls(gui, changed=ex.recompute, guarded=self.guarded,
                                            scale_rig=lambda: ex.base, notify=ex.notify)
            self.stations.build()
        with tabs.add_tab("View", viser.Icon.EYE):
            self.w_views = gui.add_button_group("camera", ("frame the rig", "top view", "oblique view"),
                                                hint=f"{H['frame']} Top: {H['top']} Oblique: {H['oblique']}")
            self.w_auto_mag = gui.add_checkbox("automatic magnification", VIEW_DEFAULTS["w_auto_mag"], hint=H["auto_mag"])
            self.w_mag = gui.add_slider("magnification", min=1.0, max=500.0, step=1.0, initial_value=VIEW_DEFAULTS["w_mag"],
                                        hint=H["mag"])
            self.w_amp = gui.add_slider("tip amplitude [mm]", min=0.5, max=30.0, step=0.5, initial_value=VIEW_DEFAULTS["w_amp"],
                                        hint=H["amp"])
            figures.build_view_table(gui)
        with tabs.add_tab("Class", viser.Icon.USERS):
            roles.build_class_tab(gui)
        roles.build_key_box(gui)
        self.handles = {name: handle for name, handle in vars(self).items() if name.startswith("w_")}
        self.handles.update((name, getattr(ex.picker, name)) for name in ("w_shaper", "w_shaper_modes", "w_shaper_tol"))
        for w in self.ranged():
            w.precision = NUMBER_BOX_DIGITS
        self._connect()

    def _connect(self):
        """The inputs' callbacks (a follower's own change undone: :meth:`guarded`)."""
        ex = self.ex
        guard = self.guarded
        for w in (self.w_k, self.w_D, self.w_mp, self.w_Jp, self.w_T0, self.w_khub, self.w_e, self.w_zeta,
                  self.w_ms, self.w_Js, self.w_ks):
            w.on_update(guard(lambda e: self._ranged_changed(e)))
        for w in (self.w_cables, self.w_clamped, self.w_E, self.w_density, self.w_consistent,
                  self.w_point, self.w_sm, self.w_hinge, self.w_sk):
            w.on_update(guard(lambda _e: ex.recompute()))
        self.w_material.on_update(guard(lambda _e: self._material_changed()))
        self.w_scenario.on_update(guard(lambda _e: self._scenario_changed()))
        self.w_show.on_update(guard(lambda _e: self._show_changed()))
        self.w_buttons.on_click(guard(lambda e: self.press(e.target.value)))
        self.w_views.on_click(lambda e: ex.objects.frame_view({"top view": "top", "oblique view": "oblique"}
                                                              .get(e.target.value, ex.objects.current_view())))
        self.w_scrub.on_update(guard(lambda e: self._scrubbed(e)))
        self.w_compare.on_update(guard(lambda _e: self._compare_changed()))
        self.w_mag.on_update(guard(lambda e: self._ranged_changed(e, then=self._view_changed)))
        self.w_auto_mag.on_update(guard(lambda _e: self._view_changed()))
        self.w_speed.on_update(guard(lambda e: self._ranged_changed(e, then=ex.share_if_teacher)))
        self.w_amp.on_update(guard(lambda e: self._ranged_changed(e, then=self._amp_changed)))
        self._last_good = {name: self.handle(name).value for name in self.allowed}

    # ------------------------------------------------------------------ what the other parts read and set
    # (the parts never touch these handles themselves: each asks here)
    def show(self) -> str:
        """What the scene animates (the "show" control)."""
        return str(self.w_show.value)

    def choose_show(self, show: str):
        """The "show" control set to ``show`` (its callback recomputes, as a student's choice does)."""
        self.w_show.value = show

    def speed(self) -> float:
        """The animation's speed control."""
        return float(self.w_speed.value)

    def zeta(self) -> float:
        """The damping ratio of the simulated runs."""
        return float(self.w_zeta.value)

    def amplitude_m(self) -> float:
        """The free vibration's and the mode shapes' tip amplitude [m] (the control shows mm)."""
        return 1e-3 * float(self.w_amp.value)

    def comparing(self) -> bool:
        """"compare with the previous rig" ticked."""
        return bool(self.w_compare.value)

    def magnification_choice(self) -> float | None:
        """The manual magnification, or None when the automatic one is ticked; the manual box locked meanwhile
        (and while following)."""
        automatic = bool(self.w_auto_mag.value)
        self.w_mag.disabled = automatic or self.ex.is_following()
        return None if automatic else float(self.w_mag.value)

    def show_playing(self, playing: bool):
        """The animation buttons' first label: "pause" while playing, "play" while paused."""
        self.ex.send(self.w_buttons, "options", ("pause" if playing else "play", "step", "reset all"))

    def show_time(self, t: float | None = None, end: float | None = None):
        """The time box at ``t`` and (or) its range's end ``end`` [s] (each sent only when it changed)."""
        scrub = self.w_scrub
        if end is not None and abs(float(scrub.max) - end) > 1e-9:
            scrub.max = end
        if t is not None and abs(float(scrub.value) - t) > 1e-9:
            scrub.value = t

    def say(self, name: str, text: str):
        """``text`` in the note beside the controls of the parameter ``name`` (:func:`note_for`)."""
        self.ex.send(self.note_for(name), "content", text)

    def lock_hub_spring(self):
        """The hub spring's slider locked when the hub is clamped or this browser follows."""
        self.w_khub.disabled = bool(self.w_clamped.value) or self.ex.is_following()

    def show_rig_notes(self, t0_text: str, located: str):
        """A computed rig's notes: under T0, the Located tab's, the Rig tab's cleared."""
        self.ex.send(self.t0_note, "content", t0_text)
        self.ex.send(self.rig_note, "content", "")
        self.ex.send(self.located_note, "content", located)

    def handle(self, name: str):
        """The handle of the control ``name`` (``w_k``, ``w_shaper``, ...)."""
        return self.handles[name]

    def ranged(self) -> list:
        """The sliders whose number box takes a typed value (:attr:`allowed`)."""
        return [self.handle(name) for name in self.allowed]

    def guarded(self, callback):
        """``callback`` for a control event, unless it is a following browser's own change: that is undone (the
        teacher's value back) and said; the server's own updates (``event.client`` None) pass."""
        def run(event):
            if self.ex.is_following() and event.client is not None and not self.applying:
                self._undo_follower_change()
                return
            callback(event)
        return run

    def lock_for_follower(self, following: bool):
        """The shared controls, the time and compare locked (or unlocked) while this browser follows."""
        for name in self.SHARED + FOLLOWER_LOCKED:
            self.handle(name).disabled = following
        self.w_buttons.visible, self.w_buttons_locked.visible = not following, following
        self.lock_hub_spring()
        self.stations.lock(following)

    def _undo_follower_change(self):
        ex = self.ex
        hub = ex.hub
        teacher = hub.teacher if hub is not None else None
        values = teacher.control_values() if teacher is not None and teacher is not ex else ex.roles.followed()
        if values:
            self.set_controls(dict(values))
        ex.clock.send_scrub(ex.clock.time())
        ex.notify("You follow the teacher", "Your controls are locked while you follow: press "
                  "\"explore on my own\" to change them.", color="yellow")

    def _ranged_changed(self, event, then=None):
        """A slider of :attr:`allowed` changed: a typed value beyond its range grows the range (to a
        round number) or, beyond what the explorer takes, is refused with that range (the last value back);
        never clamped silently."""
        ex = self.ex
        name = next((n for n in self.allowed if self.handle(n) is event.target), None)
        if name is not None and not self.applying:
            w = self.handle(name)
            decision = range_for(w.label, float(w.value), float(w.min), float(w.max), self.allowed[name])
            if not decision.take:
                with self.muted():
                    w.value = self._last_good[name]
                ex.send(self.note_for(_PARAMETER_OF.get(name, name)), "content", decision.message)
                ex.notify("Value refused", decision.message.replace("**", ""), color="red")
                return
            if (decision.lo, decision.hi) != (w.min, w.max):
                w.min, w.max = decision.lo, decision.hi
            self._last_good[name] = float(w.value)
        (then or ex.recompute)()

    def _compare_changed(self):
        self.ex.objects.update_compare_ghost()
        self.ex.redraw_still()

    def values(self) -> dict:
        """The shared controls' values (what a follower copies), the further stations' under ``stations``."""
        out = {name: self.handle(name).value for name in self.SHARED}
        out["stations"] = self.stations.values()
        return out

    def set_controls(self, values: dict):
        """Set many controls with their callbacks muted, then recompute once."""
        with self.muted():
            if "w_scenario" in values and values["w_scenario"] != self.w_scenario.value:
                self.w_scenario.value = values["w_scenario"]
                self._load_scenario_base()
            if "stations" in values:
                self.stations.set(values["stations"])
            for name, value in values.items():
                if name in ("w_scenario", "stations", "tap"):     # not a handle's value
                    continue
                w = self.handle(name)
                if name in self.allowed:        # a teacher's grown range: the follower's grows too
                    v = float(value)
                    if v > w.max or v < w.min:
                        decision = range_for(w.label, v, float(w.min), float(w.max), self.allowed[name])
                        w.min, w.max = decision.lo, decision.hi
                    self._last_good[name] = v
                w.value = value
            self.w_E.visible = self.w_density.visible = self.w_material.value == "custom"
        self.ex.recompute()

    def _load_scenario_base(self):
        sc = load_scenario(self.w_scenario.value, allow_path=False)
        self.ex.set_base(sc.rig, sc.name)
        return sc

    def show_scenario(self, r: Rig):
        """Every rig control to the scenario's values; the material box shows the scenario's material."""
        # a scenario's value beyond a slider's range grows the range (never clamped silently); beyond what the
        # explorer takes at all it is clamped to that (a scenario file is the author's, not a student's typing)
        values = scenario_settings(r, {name: self.allowed[name] for name in CLAMPED})
        flat_off = tuple(what for what, box in (("point mass", "w_point"), ("hinge", "w_hinge"))
                         if self.handle(box).value and not values[box])
        with self.muted():
            self.scale_sliders(r)       # before s_m and s_k: a longer link's stations fit
            for name, value in values.items():
                w = self.handle(name)
                if name in self.allowed:
                    decision = range_for(w.label, float(value), float(w.min), float(w.max), self.allowed[name])
                    if (decision.lo, decision.hi) != (w.min, w.max):
                        w.min, w.max = decision.lo, decision.hi
                    self._last_good[name] = float(value)
                w.value = value
            self.w_E.visible = self.w_density.visible = values["w_material"] == "custom"
            # the scenario's further stations in place of the ones added (none when it declares none), said
            notice = self.stations.take_scenario(self.ex.scenario, [st.to_dict() for st in r.stations], flat_off)
        if notice:
            self.ex.notify("Located effects from the scenario", notice.replace("**", ""))

    def scale_sliders(self, r: Rig):
        """The station fields' sliders (their ranges in units of L, rho L, EI/L: solver/stations.py) scaled to
        the scenario's rig ``r``, widened to hold the value they show (never a value beyond its slider)."""
        for name, parameter in (("w_ms", "m_s"), ("w_Js", "J_s"), ("w_ks", "k_s"), *STATION_PARAMETERS.items()):
            w, spec = self.handle(name), parameter_slider(parameter, r)
            value = float(w.value)
            w.min, w.max, w.step = min(spec.low, value), max(spec.high, value), spec.step

    def _material_changed(self):
        custom = self.w_material.value == "custom"
        self.w_E.visible = self.w_density.visible = custom
        if not custom and not self.applying:
            m = MATERIALS[self.w_material.value]
            with self.muted():
                self.w_E.value, self.w_density.value = m.E / 1e9, m.density
        self.ex.recompute()

    def _scenario_changed(self):
        if self.applying:
            return
        try:
            sc = self._load_scenario_base()
        except ParameterError as err:
            self.ex.figures.say_status(f"**scenario**: {err.reason}")
            return
        self.show_scenario(sc.rig)
        self.w_zeta.value = default_zeta(sc.name)
        self.ex.recompute()

    def _amp_changed(self):
        if self.w_show.value != "manoeuvre":
            self.ex.recompute()

    def _show_changed(self):
        ex = self.ex
        ex.clock.set_time(0.0)
        ex.recompute()
        with ex.lock:
            ex.figures.reset_trace(0.0)

    def _view_changed(self):
        self.ex.objects.update_magnification()
        self.ex.share_if_teacher()
        self.ex.redraw_still()

    def press(self, which: str):
        """The animation's buttons: play or pause, step (one frame on, paused), reset all."""
        ex = self.ex
        clock = ex.clock
        if which in ("pause", "play"):
            clock.set_playing(which == "play")
            if not clock.is_playing():
                ex.draw(clock.time(), force_status=True)
        elif which == "step":
            clock.step()
            ex.draw(clock.time(), force_status=True)
        elif which == "reset all":
            self.reset_all()
            return
        if ex.is_teacher():
            ex.hub.share_clock(ex)

    def reset_all(self):
        """Every control to the default scenario and view, the animation playing from 0, the camera framed."""
        ex = self.ex
        if ex.is_following():
            return
        sc = load_scenario(DEFAULT_SCENARIO, allow_path=False)
        with self.muted():
            for name, value in reset_values().items():
                self.handle(name).value = value
            ex.set_base(sc.rig, sc.name)
            ex.clock.set_time(0.0)
        self.show_scenario(sc.rig)
        ex.clock.set_playing(True)
        ex.recompute()
        ex.objects.frame_view("top")
        if ex.is_teacher():
            ex.hub.share_clock(ex)

    def _scrubbed(self, event):
        if event.client is None:        # our own updates of the slider while playing
            return
        ex = self.ex
        ex.clock.set_time(float(self.w_scrub.value))
        ex.redraw_still()
        if ex.is_teacher():
            ex.hub.share_clock(ex)

    def rig(self) -> Rig:
        """The rig of this browser's controls over the chosen scenario (:func:`rig_from_values`)."""
        return rig_from_values(self.ex.base, self.values())

    def note_for(self, name: str):
        """The note beside the controls of the parameter ``name`` (:func:`note_for`)."""
        return getattr(self, note_for(name))

    def show_error(self, name: str, text: str):
        """A refused rig: the student's two sentences (:func:`~.messages.student_refusal`) beside the control."""
        ex = self.ex
        note = self.note_for(name)
        message = student_refusal(name, text).markdown(ex.api_url())
        with ex.client.atomic():
            # by identity: viser 1.1's handles are unhashable (a set of them raised TypeError in the slider's
            # callback, so a refused rig, T0 past buckling, showed no message at all)
            for other in (self.t0_note, self.located_note, self.rig_note):
                if other is not note:
                    ex.send(other, "content", "")
            ex.send(note, "content", message)
            ex.figures.say_status(f"{message} (see the control)")
