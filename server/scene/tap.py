"""The teaching tap view (issue 21 item 4): tap the rig, watch it ring, and its frequency against its amplitude
(the backbone) drawn live as it decays, so that the frequency is seen to change when a cable goes slack.

The tap releases the link ringing in its first mode at the "tip amplitude" control's deflection (the show
"free vibration": the simulator, the hub held, T0, k and the damping of the controls). Each full cycle the
clock has passed adds a point (:func:`cablelink.solver.simulation.cycles.cycle_backbone`); beside them the
equivalent-linearised cables' frequency at every amplitude (:func:`cablelink.solver.cable_averaging.amplitude_frequencies`,
the model the points are compared with) and the slack amplitude ``T0 l0/(k D)`` where a cable starts to go
slack each half cycle. Each browser its own (a part of :class:`~.explorer.ClientExplorer`).
"""
from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np

from cablelink.solver.cable_averaging import amplitude_frequencies, slack_amplitude
from cablelink.solver.simulation.cycles import cycle_backbone, first_mode_cutoff

from .. import scene_geometry as geo
from .config import PLOT_ASPECT
from .hints import HINTS

if TYPE_CHECKING:
    from .explorer import ClientExplorer

log = logging.getLogger("cablelink.scene")

#: the show a tap animates
TAP_SHOW = "free vibration"
TAP_INTRO = ("Tap: the link rings in its first mode from the tip amplitude (View tab), with the T0, k and "
             "damping set here; each cycle adds a point of its frequency against its amplitude. With T0 > 0 "
             "both cables are taut below the slack amplitude (dotted line) and one goes slack each half cycle "
             "above it: watch the frequency change as the ringing decays through it.")
#: a follower's note while no tap is shown: the button is the teacher's, the teacher's taps are shown here
FOLLOWER_NOTE = ("You follow the teacher: the tap is the teacher's. When the teacher taps, the ringing and its "
                 "backbone appear here too (this browser computes the same rig's run).")
#: amplitudes [m] at which the averaged cables' curve is drawn (from this fraction of the largest cycle's)
MODEL_POINTS = 24
MODEL_FROM = 0.05


def regime(amplitude_m: float, slack_m: float | None, cables: bool) -> str:
    """What the cables do at a cycle's tip amplitude: both taut below the slack amplitude, one slack each half
    cycle above it (``slack_m`` None: T0 = 0, one cable always slack)."""
    if not cables:
        return "no cables"
    if slack_m is None or slack_m <= 0:
        return "one cable slack"
    return "both cables taut" if amplitude_m < slack_m else "a cable slack each half cycle"


def backbone_text(points: dict, n: int, slack_m: float | None, cables: bool) -> str:
    """The note under the figure: the first and the latest of the ``n`` cycles seen, their frequency, amplitude
    and regime, and the slack amplitude."""
    slack = f"slack amplitude {1e3 * slack_m:.2f} mm" if slack_m else "T0 = 0: no slack amplitude"
    if n == 0:
        return f"**tapped**: ringing ... ({slack})"
    A, f = points["amplitude_m"], points["frequency_hz"]

    def line(i: int, what: str) -> str:
        return f"{what}: **{f[i]:.3f} Hz** at {1e3 * A[i]:.2f} mm ({regime(A[i], slack_m, cables)})"

    text = line(0, "first cycle")
    if n > 1:
        text += f" · {line(n - 1, f'cycle {n}')}"
    return f"{text} · {slack}"


def backbone_figure(points: dict, n: int, model: tuple, slack_m: float | None, height: int = 220) -> geo.FigureJSON:
    """Frequency against tip amplitude: the first ``n`` cycles' points, the averaged cables' curve ``model``
    ((amplitudes [m], frequencies [Hz])) and the slack amplitude (plotly JSON)."""
    A = [round(1e3 * a, 6) for a in points["amplitude_m"][:n]]
    f = [round(v, 6) for v in points["frequency_hz"][:n]]
    mA, mf = model
    traces = [dict(type="scatter", x=[round(1e3 * a, 6) for a in mA], y=[round(v, 6) for v in mf], mode="lines",
                   name="model (cables averaged)", line=dict(color="#285aaa", width=1.5, dash="dash")),
              dict(type="scatter", x=A, y=f, mode="markers", name="each cycle (simulated)",
                   marker=dict(color="#dc3c14", size=7))]
    shapes = []
    if slack_m:
        shapes.append(dict(type="line", xref="x", yref="paper", x0=1e3 * slack_m, x1=1e3 * slack_m, y0=0, y1=1,
                           line=dict(color="#888888", width=1.5, dash="dot")))
    top = 1e3 * max(max(mA, default=0.0), max(points["amplitude_m"], default=0.0), slack_m or 0.0)
    layout = dict(
        template="none", height=height, margin=dict(l=48, r=8, t=40, b=38), shapes=shapes,
        title=dict(text="tap: frequency against amplitude", font=dict(size=geo.PLOT_TITLE_FONT), x=0.01, y=0.98,
                   yanchor="top"),
        xaxis=dict(title=dict(text="tip amplitude [mm]", font=dict(size=geo.PLOT_FONT - 1)), range=[0, 1.05 * top],
                   tickfont=dict(size=geo.PLOT_FONT)),
        yaxis=dict(title=dict(text="frequency [Hz]", font=dict(size=geo.PLOT_FONT - 1)),
                   tickfont=dict(size=geo.PLOT_FONT)),
        # inside, low left: small amplitudes ring at the taut (highest) frequency, that corner stays empty
        legend=dict(x=0.02, y=0.02, xanchor="left", yanchor="bottom", bgcolor="rgba(255,255,255,0.8)",
                    font=dict(size=geo.PLOT_FONT - 1)),
    )
    return geo.FigureJSON(dict(data=traces, layout=layout))


class TapView:
    """One browser's tap: its button, the backbone of the run tapped and the cycles drawn so far."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.active = False             # a tap's run is animated: the backbone follows the clock
        self.taps = 0                   # taps given
        self.run = None                 # the run the backbone is of
        self.points: dict | None = None     # its cycles (cycle_backbone)
        self.model: tuple = ((), ())    # the averaged cables' (amplitudes [m], frequencies [Hz])
        self.slack_m: float | None = None
        self.shown = -1                 # cycles drawn (-1: none yet)
        self.following = False          # a follower's button is the teacher's (:meth:`lock`)
        self._teachers_taps = None      # a follower: the teacher's tap count last taken (a new tap starts again)

    def build_gui(self, gui):
        """A folder under "show" (closed, one line, like the shaper picker)."""
        self.folder = gui.add_folder("tap the rig (backbone)", expand_by_default=False)
        with self.folder:
            self.w_tap = gui.add_button("tap the rig", hint=HINTS["tap"])
            self.note = gui.add_markdown(TAP_INTRO)
            # hidden until the first tap: the client mounts it then, drawn once with the real figure
            self.fig = gui.add_plotly(geo.FigureJSON(dict(data=[], layout=dict(template="none"))),
                                      config=geo.PLOTLY_CONFIG, aspect=PLOT_ASPECT, visible=False)
        self.w_tap.on_click(lambda _e: self.tap())

    def tap(self):
        """The button: the free vibration from t = 0, playing, its backbone drawn from its first cycle."""
        ex = self.ex
        if self.following:              # a follower's show and clock are the teacher's (its taps: take_teachers)
            return
        with ex.lock:
            self.active, self.run, self.shown = True, None, -1
            self.taps += 1
        ex.clock.set_time(0.0)
        ex.clock.set_playing(True)
        controls = ex.controls
        if controls.show() != TAP_SHOW:
            controls.choose_show(TAP_SHOW)          # its callback recomputes: the run simulated, then run_changed
        else:
            ex.recompute()
        ex.share_if_teacher()
        if ex.is_teacher():             # the followers' clocks from 0 too
            ex.hub.share_clock(ex)

    # ------------------------------------------------------------------ a follower's tap: the teacher's
    def shared(self) -> dict:
        """What a follower takes of this browser's tap (:meth:`take_teachers`): a tap animated, taps given."""
        return {"active": self.active, "taps": self.taps}

    def lock(self, following: bool):
        """A follower's button locked (the tap is the teacher's), the page saying so; unlocked when exploring."""
        self.following = following
        self.w_tap.disabled = following
        if not self.active:
            self.ex.send(self.note, "content", self._idle_note())

    def take_teachers(self, state: dict | None):
        """A follower: the teacher's tap shown (its backbone from this browser's own run of the same rig, the
        clock the teacher's), before the teacher's controls are applied; the teacher's tap ended, this one too."""
        if not state:
            return
        ex = self.ex
        with ex.lock:
            new_tap = state["active"] and (not self.active or state["taps"] != self._teachers_taps)
            if new_tap:
                self.active, self.run, self.shown = True, None, -1
            ended = not state["active"] and self.active
            if ended:
                self.active, self.run, self.points = False, None, None
            self._teachers_taps = state["taps"]
        if ended:
            ex.send(self.fig, "visible", False)
            ex.send(self.note, "content", self._idle_note())

    def _idle_note(self) -> str:
        return FOLLOWER_NOTE if self.following else TAP_INTRO

    def run_changed(self):
        """After a recompute: the backbone of the run now animated (a new rig tapped again), or none."""
        ex = self.ex
        run = ex.clock.current_run()
        if not self.active:
            return
        if ex.controls.show() != TAP_SHOW or run is None:
            with ex.lock:
                self.active, self.run, self.points = False, None, None
            ex.send(self.fig, "visible", False)
            ex.send(self.note, "content", self._idle_note() if run is not None or ex.clock.refusal() is None
                    else f"**Not tapped**: {ex.clock.refusal()}")
            return
        if run is self.run:
            return
        res = run.result
        try:
            points = cycle_backbone(res.time_s, res.tip_m, first_mode_cutoff(res.modal_frequencies_hz))
            rig = res.rig
            top = max(points["amplitude_m"], default=float(np.max(np.abs(res.tip_m))))
            amps = np.linspace(MODEL_FROM * top, 1.1 * top, MODEL_POINTS)
            model = (amps.tolist(), [float(amplitude_frequencies(rig, [a], modes=1)[0]) for a in amps]) \
                if rig.cables else ((), ())
            slack = slack_amplitude(rig) if rig.cables else None
        except Exception as err:        # said beside the button, never a dead page
            log.warning("tap backbone failed", exc_info=True)
            ex.send(self.note, "content", f"**Not drawn: the backbone.** ({err})")
            return
        with ex.lock:
            self.run, self.points, self.model, self.slack_m, self.shown = run, points, model, slack, -1
        self.follow(ex.clock.time())

    def follow(self, t: float):
        """At clock time t: the cycles that have ended by then drawn (a new one: the figure and note sent)."""
        points = self.points
        if not self.active or points is None:
            return
        n = int(np.searchsorted(np.asarray(points["t_s"]), t, side="right"))
        if n == self.shown:
            return
        self.shown = n
        ex = self.ex
        run = ex.clock.current_run()
        cables = bool(run.result.rig.cables) if run is not None else True
        with ex.client.atomic():
            self.fig.figure = backbone_figure(points, n, self.model, self.slack_m)
            ex.send(self.fig, "visible", True)
            ex.send(self.note, "content", backbone_text(points, n, self.slack_m, cables))
