"""The scene's objects: ground and scale, hub and bar, the link strip, the payload, the cables and their labels,
the located-effect markers, the translucent unshaped link; the camera framing and the drawn magnification.

Pure geometry is in :mod:`cablelink.server.scene_geometry`; this module assigns it to one browser's viser handles.
"""
from __future__ import annotations

import logging
import math
import threading
import time

from typing import TYPE_CHECKING

import numpy as np

from cablelink.solver.parameters import Rig
from cablelink.solver.simulation.cables import cables_at, rest_length

from .. import scene_geometry as geo
from .config import (CABLE_POINTS, HINGE_COLOR, LINK_COLOR, LINK_SEGMENTS, MASS_COLOR, PAYLOAD_COLOR, SLACK_COLOR,
                     STATION_COLORS, STATUS_HZ)

if TYPE_CHECKING:
    from .explorer import ClientExplorer

log = logging.getLogger("cablelink.scene")

#: the unshaped run's link and payload: the main ones' colours, translucent (the same rig, ghosted)
GHOST_OPACITY = 0.35


def _cable_colors(rgb) -> np.ndarray:
    """A drawn cable's colours, one per vertex (CABLE_POINTS - 1 segments of 2 points), never one uniform colour:
    viser 1.1's client keeps a line's first shader (with or without vertex colours) once it has drawn it."""
    return np.tile(np.asarray(rgb, np.uint8), (CABLE_POINTS - 1, 2, 1))


def _rot_z(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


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


def tip_reference(psi: np.ndarray) -> float:
    """The value of the mode shape ``psi`` (sampled hub to tip) that the "tip amplitude" control scales: its tip's,
    or its largest magnitude when the tip is a node (a tip pinned by a very stiff payload)."""
    return psi[-1] if abs(psi[-1]) > 1e-6 * np.max(np.abs(psi)) else np.max(np.abs(psi))


def shape_peak_deflection(psi: np.ndarray, amplitude_m: float) -> float:
    """The largest real |v| [m] of the mode shape ``psi`` drawn at the tip amplitude ``amplitude_m``
    (:func:`tip_reference`): the amplitude itself, or more when the shape peaks inside the link."""
    return amplitude_m * float(np.max(np.abs(psi)) / abs(tip_reference(psi)))


def magnification_text(magnification: float, automatic: bool) -> str:
    """The scene's label of the drawn factor."""
    mode = "automatic" if automatic else "manual"
    return (f"deflection drawn x{magnification:g} ({mode})" if magnification != 1
            else f"deflection to scale ({mode})")


def cable_look(rig: Rig, T: float, T_max: float, number: int) -> tuple[str, str, tuple, float]:
    """How cable ``number`` (1: anchored at +D, 2: at -D) is drawn at tension T [N]: (state, its label, its
    colour, its line thickness). One rule for the colour, the shape and the label
    (:func:`~cablelink.server.scene_geometry.is_taut`): taut, slack, or "off" on a rig without cables; a taut
    cable coloured by its tension on the scale up to ``T_max``, a slack one grey."""
    taut = geo.is_taut(rig, T)
    state = "taut" if taut else ("slack" if rig.cables else "off")
    text = f"cable {number}: taut {newtons(T)}" if taut else f"cable {number}: {state}"
    color = tuple(int(c) for c in (geo.tension_color(T, T_max) if taut else SLACK_COLOR))
    return state, text, color, 0.012 if taut else 0.005


#: the parameters a compared rig is told by (name, unit, format)
_COMPARED = (("k", "N/m", "g"), ("D", "m", "g"), ("mp", "kg", "g"), ("Jp", "kg m^2", "g"), ("T0", "N", "g"),
             ("e", "m", "g"), ("EI", "N m^2", ".4g"), ("rho", "kg/m", ".4g"), ("L", "m", "g"), ("k_hub", "N m/rad", ".3g"))


def rig_difference(previous: Rig, new: Rig) -> str:
    """What the previous rig had that the new one has not, as a label ("k = 1000 N/m"; "cables off")."""
    parts = []
    if previous.cables != new.cables:
        parts.append("cables on" if previous.cables else "cables off")
    for name, unit, fmt in _COMPARED:
        a, b = getattr(previous, name), getattr(new, name)
        if a != b:
            parts.append(f"{name} = {a:{fmt}} {unit}")
    return ", ".join(parts) if parts else "the same rig"


def cable_label_position(anchor: np.ndarray, tip: np.ndarray) -> tuple:
    """A cable's label: beside its middle, on its own side of the link (y > 0 for the +D cable), a little above."""
    return tuple((anchor + tip) / 2 + np.array([0, 0.05 * np.sign(anchor[1] or 1), 0.02], np.float32))


class SceneObjects:
    """One browser's scene: its objects built, drawn at a time, framed by the camera; the translucent ghost (the
    shaper's unshaped run or the previous rig's), the drawn magnification, the cables' states as last drawn."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.magnification = 1.0
        self.max_deflection = 0.0       # largest real |v| of what is shown [m]
        self.view = "top"
        self.framed = None              # (aspect, camera position) of the last framing
        self._framing_lock = threading.Lock()   # one framing at a time (frame_view)
        self.compare_run = None         # the previous rig's run, drawn translucent while "compare" is ticked
        self.compare_text = ""
        self.last_tensions = (0.0, 0.0)
        self.cable_states = ("slack", "slack")
        self.shown_labels = ("", "")    # the cables' 3D labels as last sent
        #: frames drawn with the cables' states changed from the frame before (a swap): a moment between two
        #: readings of it that did not change is one cable state throughout (the browser tests' screenshots)
        self.swaps = 0
        self._next_status = 0.0
        #: one marker per further station of the rig drawn (Rig.stations): (station, handle), replaced whole
        self.station_markers: list = []
        self._marked_stations: tuple = ()

    def build(self):
        """The scene's objects and the ghost."""
        self._build_scene()
        self._build_ghost()

    def _build_scene(self):
        sc, rig = self.ex.scene, self.ex.rig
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
        # under the payload (its -y side), not above it: at 90 degrees "above" was past the canvas's top edge
        self.payload_label = sc.add_label("/rig/payload/label", geo.payload_label(rig),
                                          position=(0.0, -0.5 * drawn[1] - 0.01, 0.0), anchor="top-center",
                                          font_screen_scale=0.8)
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

    def update_static(self, rig: Rig):
        """Payload, bar and located-effect markers of a new rig (inside the caller's atomic block)."""
        send = self.ex.send
        drawn, _ = geo.payload_sizes(rig)
        send(self.payload, "dimensions", drawn)
        send(self.payload_label, "text", geo.payload_label(rig))
        send(self.payload_label, "position", (0.0, -0.5 * drawn[1] - 0.01, 0.0))
        send(self.bar, "dimensions", (0.02, max(2 * rig.D, 0.02), 0.02))
        send(self.mass, "visible", rig.m_s > 0 or rig.J_s > 0)
        send(self.hinge, "visible", not math.isinf(rig.k_s))
        self._mark_stations(rig)

    def _mark_stations(self, rig: Rig):
        """A marker per further station (``rig.stations``), made again when they change: a point mass a green
        ball, a hinge a magenta joint, a spring to ground a grey post, a band a yellow sleeve along its length."""
        if rig.stations == self._marked_stations:
            return
        sc = self.ex.scene
        for _, handle in self.station_markers:
            handle.remove()
        markers = []
        for i, st in enumerate(rig.stations):
            path, color = f"/rig/stations/{i}", STATION_COLORS.get(st.kind, (120, 120, 120))
            if st.kind == "point_mass":
                handle = sc.add_icosphere(path, radius=0.018, color=color)
            elif st.kind == "hinge":
                handle = sc.add_cylinder(path, radius=0.016, height=0.07, color=color)
            elif st.kind == "band":
                handle = sc.add_box(path, color=color, dimensions=(max(st.extent - st.s, 0.005), 0.02, 0.02),
                                    opacity=0.6)
            else:
                handle = sc.add_box(path, color=color, dimensions=(0.012, 0.012, 0.06))
            markers.append((st, handle))
        self.station_markers, self._marked_stations = markers, rig.stations

    def _build_ghost(self):
        """The unshaped run's link and payload: translucent, in their own frame (their own hub angle)."""
        sc, rig = self.ex.scene, self.ex.rig
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        self.ghost_frame = sc.add_frame("/ghost", show_axes=False, visible=False)
        self.ex.send.remember(self.ghost_frame, "visible", False)
        self.ghost_link = sc.add_mesh_simple(
            "/ghost/link", geo.link_prism(s, np.zeros_like(s), geo.LINK_DRAWN_THICKNESS * rig.L,
                                          geo.LINK_DRAWN_HEIGHT * rig.L),
            geo.link_prism_faces(s.size), color=LINK_COLOR, opacity=GHOST_OPACITY, side="double", flat_shading=True)
        drawn, _ = geo.payload_sizes(rig)
        self.ghost_payload = sc.add_box("/ghost/payload", color=PAYLOAD_COLOR, dimensions=drawn, opacity=GHOST_OPACITY,
                                        position=(rig.L, 0, 0))
        self.ghost_label = sc.add_label("/ghost/payload/label", "unshaped", position=(0.0, 0.0, -0.03),
                                        anchor="top-center", font_screen_scale=0.8)

    def ghost(self):
        """The translucent run drawn beside the main one: the shaper's unshaped run, else (compare ticked) the
        previous rig's run of the same show, else None."""
        ex = self.ex
        shaper_ghost = ex.picker.ghost()
        if shaper_ghost is not None:
            return shaper_ghost
        if ex.controls.comparing() and self.compare_run is not None and ex.clock.current_run() is not None:
            return self.compare_run
        return None

    def show_ghost(self, run, label: str):
        """``run`` drawn translucent, labelled ``label`` (the shaper's unshaped run)."""
        send = self.ex.send
        drawn, _ = geo.payload_sizes(run.result.rig)
        with self.ex.client.atomic():
            send(self.ghost_payload, "dimensions", drawn)
            send(self.ghost_label, "text", label)
            send(self.ghost_frame, "visible", True)

    def hide_ghost(self):
        self.ex.send(self.ghost_frame, "visible", False)

    def keep_for_compare(self, previous, new, same_show: bool):
        """A new run replaced ``previous``: the previous one (of the same show, ``same_show``) is kept, drawn
        translucent beside the new one while "compare" is ticked (the rig before the change, at the same instant)."""
        if previous is not None and previous is not new and same_show:
            self.compare_run = previous
            self.compare_text = "previous: " + rig_difference(previous.result.rig, new.result.rig)
        elif not same_show:
            self.compare_run, self.compare_text = None, ""
        self.update_compare_ghost()

    def update_compare_ghost(self):
        """The ghost's visibility and label for the compare toggle (the shaper's ghost has precedence)."""
        ex = self.ex
        if ex.picker.ghost() is not None:
            return
        ghost = self.ghost()
        with ex.client.atomic():
            ex.send(self.ghost_frame, "visible", ghost is not None)
            if ghost is not None:
                drawn, _ = geo.payload_sizes(ghost.result.rig)
                ex.send(self.ghost_payload, "dimensions", drawn)
                ex.send(self.ghost_label, "text", self.compare_text)
        self.update_magnification()

    def _ghost_max_deflection(self) -> float:
        ghost = self.ghost()
        return float(np.max(np.abs(ghost.frame_v))) if ghost is not None and ghost.frame_v.size else 0.0

    def update_magnification(self):
        """The drawn factor (automatic: the largest drawn deflection 15 % of L) and the real deflection."""
        ex = self.ex
        controls = ex.controls
        rig, run, shapes = ex.rig, ex.clock.current_run(), ex.shapes
        if run is not None and run.frame_v.size:
            vmax = max(float(np.max(np.abs(run.frame_v))), self._ghost_max_deflection())
        elif shapes is not None:
            s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
            psi = shapes(s)[ex.clock.shown_mode()]
            vmax = shape_peak_deflection(psi, controls.amplitude_m())
        else:
            vmax = 0.0
        self.max_deflection = vmax
        manual = controls.magnification_choice()
        self.magnification = geo.auto_magnification(vmax, rig.L) if manual is None else manual
        ex.send(self.mag_label, "text", magnification_text(self.magnification, manual is None))

    def drawn_scale(self) -> tuple[float, float]:
        """(the drawn magnification, the largest real deflection shown [m])."""
        return self.magnification, self.max_deflection

    def current_view(self) -> str:
        """The camera's view: "top" or "oblique"."""
        return self.view

    def _theta_max(self) -> float:
        run = self.ex.clock.current_run()
        if run is not None and run.frame_theta.size:
            return float(np.max(np.abs(run.frame_theta)))
        return math.pi / 2 if self.ex.controls.show() == "manoeuvre" else 0.0

    def frame_view(self, view: str | None = None):
        """Frame the camera on the rig's swept area, from above ("top") or obliquely.

        One framing at a time (each camera message with a new aspect starts one, in its own thread): the
        framing remembered in ``framed`` must be the one sent last, or the browser's camera, at the framing
        sent before, looks moved by the user and is never framed for its aspect again."""
        ex = self.ex
        with self._framing_lock:
            self.view = view or self.view
            cam = ex.client.camera
            try:
                aspect, fov = float(cam.aspect), float(cam.fov)
            except AssertionError:          # no camera message yet
                aspect, fov = 1.3, math.radians(60)
            if not (aspect > 0 and fov > 0):
                aspect, fov = 1.3, math.radians(60)
            pose = geo.frame_camera(ex.rig, self.view, aspect, fov, self._theta_max())
            self.framed = (aspect, np.asarray(pose.position, float))
            try:
                ex.set_camera(pose.position, pose.look_at, pose.up)
            except Exception:
                log.debug("camera not set", exc_info=True)

    def _share_pool_frame(self):
        threading.Thread(target=self.frame_view, name="cablelink-frame", daemon=True).start()

    def camera_moved(self):
        # the first camera messages come before the page has laid out its panel: frame again once the
        # canvas has its real aspect, unless the user has moved the camera since we framed it
        ex = self.ex
        cam = ex.client.camera
        try:
            aspect, position = float(cam.aspect), np.asarray(cam.position, float)
        except AssertionError:
            aspect, position = 0.0, None
        framed = self.framed
        if framed is not None and position is not None and aspect > 0 and abs(aspect / framed[0] - 1) > 0.03 \
                and np.allclose(position, framed[1], atol=1e-3):
            self._share_pool_frame()
        if ex.is_teacher():
            ex.hub.share_camera(ex)

    def draw(self, t: float, force_status: bool = False):
        """One frame at time t: link, payload, cables, their labels and colours from one state."""
        ex = self.ex
        if ex.shapes is None:
            return
        theta, s, v, slope, tip, T1, T2 = ex.clock.state_at(t)
        rig, send, figures = ex.rig, ex.send, ex.figures
        M = self.magnification
        vd = M * v
        pose = geo.link_pose(rig, s, v, slope, M)
        verts, tip_pt, ang, box_pos = pose.vertices, pose.tip, pose.payload_angle, pose.payload_position
        a1, a2 = np.array([0.0, rig.D, 0.0], np.float32), np.array([0.0, -rig.D, 0.0], np.float32)
        states, texts = [], []
        now = time.perf_counter()
        with ex.client.atomic():
            self.frame.wxyz = _rot_z(theta)
            self.link.vertices = verts
            self.payload.position = tuple(box_pos)
            self.payload.wxyz = _rot_z(ang)
            self._draw_ghost(t, M)
            if rig.m_s > 0 or rig.J_s > 0:
                self.mass.position = (rig.s_m, float(np.interp(rig.s_m, s, vd)), 0.0)
            if not math.isinf(rig.k_s):
                self.hinge.position = (rig.s_k, float(np.interp(rig.s_k, s, vd)), 0.0)
            for st, handle in self.station_markers:      # at its station (a band at its middle) on the link
                x = 0.5 * (st.s + st.extent)
                handle.position = (x, float(np.interp(x, s, vd)), 0.0)
            for i, (cable, anchor, T) in enumerate(((self.cable1, a1, T1), (self.cable2, a2, T2))):
                state, text, color, thickness = cable_look(rig, T, figures.tension_scale(), i + 1)
                states.append(state)
                texts.append(text)
                send(cable, "visible", bool(rig.cables))
                cable.points = geo.cable_polyline(anchor, tip_pt, state == "taut", CABLE_POINTS)
                if send.changed(cable, "rgb", color):
                    cable.colors = _cable_colors(color)
                send(cable, "thickness", thickness)
            for label, anchor, text in ((self.t1_label, a1, texts[0]), (self.t2_label, a2, texts[1])):
                send(label, "visible", bool(rig.cables))
                label.position = cable_label_position(anchor, tip_pt)
                send(label, "text", text)
            # the status line is throttled, but never lags a swap: it says what the cables show
            if force_status or now >= self._next_status or tuple(states) != self.cable_states:
                self._next_status = now + 1.0 / STATUS_HZ
                figures.send_status(t, tip, T1, T2, states)
                warning = geo.deflection_warning(self.max_deflection, rig.L)
                send(self.warn_label, "visible", warning is not None)
                if warning:
                    send(self.warn_label, "text", f"! real deflection {1e3 * self.max_deflection:.0f} mm = "
                         f"{100 * self.max_deflection / rig.L:.0f} % of L: beyond the small-deflection model")
                ex.clock.send_scrub(t)             # playing or paused: the time box is the clock
            figures.update_trace(t, tip, T1, T2, force_status, now)
        if tuple(states) != self.cable_states:
            self.swaps += 1
        self.cable_states = tuple(states)
        self.last_tensions = (T1, T2)
        self.shown_labels = tuple(texts)

    def _draw_ghost(self, t: float, magnification: float):
        """The unshaped (or the previous rig's) run at time t, drawn like the main link (inside draw()'s atomic block)."""
        ghost = self.ghost()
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
