"""The explorer's figures: plotly drawn one at a time in the page, the live tip/tension plot, the status line.

The frequency/chi figure and the sensitivity figure themselves are built by the pure
:mod:`cablelink.server.scene_geometry` (``frequency_figure``, ``sensitivity_figure``); here is what
sends them to one browser and the text that goes beside them.
"""
from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

from cablelink.solver.frequencies import analyse
from cablelink.solver.parameters import Rig

from .. import scene_geometry as geo
from .config import LIVE_PLOT_ASPECT, N_MODES, PLOT_ASPECT, RUN_PLOT_POINTS, TRACE_HZ, TRACE_POINTS
from .messages import lesson_frequencies_markdown
from .sliders import DISPLAY_UNITS
from .objects import newtons

if TYPE_CHECKING:
    from .explorer import ClientExplorer

#: the page script that draws each plotly figure one call at a time (viser's plot component does not wait for a
#: draw before the next one or a purge: plotly.js's "_redrawFromAutoMarginCount" page error); shipped with the pages
PLOTLY_SERIAL_JS = Path(__file__).resolve().parents[2] / "static" / "plotly-serial.js"


#: the page script that locks a slider's number box with its slider and keeps this browser's key in its
#: localStorage (roles across a reload): static/explorer-page.js
EXPLORER_PAGE_JS = PLOTLY_SERIAL_JS.with_name("explorer-page.js")


@cache
def _plotly_serial_source() -> str:
    return PLOTLY_SERIAL_JS.read_text(encoding="utf-8")


@cache
def _explorer_page_source() -> str:
    return EXPLORER_PAGE_JS.read_text(encoding="utf-8")


def _serialise_plotly(gui) -> None:
    """Run static/plotly-serial.js (and static/explorer-page.js) in this browser's page before its first figure
    (viser 1.1 has no public call for a page script: this is the message it sends plotly.min.js with; the script
    wraps Plotly when it is set)."""
    from viser import _messages
    gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=_plotly_serial_source()))
    gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=_explorer_page_source()))


def frequency_markdown(rig: Rig, answer: dict) -> str:
    """The View tab's table: EI, rho, k, each mode's frequency without and with the cables and chi, the
    nondimensional groups (``answer``: :meth:`~cablelink.solver.frequencies.Analysis.to_json`)."""
    rows = "\n".join(f"| {i + 1} | {wo:.6g} | {w:.6g} | {c:.3f} |" for i, (wo, w, c) in
                     enumerate(zip(answer["without_cables_hz"], answer["with_cables_hz"], answer["chi"])))
    nd = answer["nondimensional"]
    return (f"EI = {rig.EI:.4g} N m^2, rho = {rig.rho:.4g} kg/m, k = {rig.k:g} N/m\n\n"
            f"| mode | no cables [Hz] | cables [Hz] | chi |\n|---|---|---|---|\n{rows}\n\n"
            f"Mp = {nd['Mp']:.4g}, Gamma_p = {nd['Gamma_p']:.4g}, K = {nd['K']:.4g}")


def buckling_note(rig: Rig, answer: dict) -> str:
    """The note under the T0 slider: the buckling pretension (a warning above 80 % of it), none claimed with a
    hinge."""
    buckling = answer.get("buckling_T0_N")
    text = (f"buckles at T0 = {buckling:.3g} N (both cables taut)" if buckling else
            ("no buckling load claimed with a hinge" if not math.isinf(rig.k_s) else ""))
    if buckling and rig.T0 > 0.8 * buckling:
        text = f"**Close to buckling**: T0 = {rig.T0:.2g} N of {buckling:.3g} N"
    return text


def station_text(st) -> str:
    """One further station in words: its kind and its fields in the units its sliders show (a point mass in grams:
    :data:`~.sliders.DISPLAY_UNITS`)."""
    parts = []
    for name, v in st.to_dict().items():
        if name in ("kind", "s"):
            continue
        unit, factor = DISPLAY_UNITS.get((st.kind, name), (st.rule(name).unit, 1.0))
        parts.append(f"{name} = {'inf' if v is None else format(factor * v, '.3g')}" + (f" {unit}" if unit != "1" else ""))
    return f"{st.kind.replace('_', ' ')} at s = {st.s:.2f} m ({', '.join(parts)})"


def located_text(rig: Rig) -> str:
    """The Located tab's note: the located effects of ``rig`` and where their frequencies and shapes come from."""
    if not rig.has_located_effects:
        return "No located effect. Tick one: its frequencies come from the exact segmented solver."
    parts = []
    if rig.m_s > 0 or rig.J_s > 0:
        inertia = f", J = {rig.J_s:.3g} kg m^2" if rig.J_s > 0 else ""
        parts.append(f"point mass {1e3 * rig.m_s:.1f} g{inertia} at s = {rig.s_m:.2f} m (green ball)")
    if not math.isinf(rig.k_s):
        parts.append(f"hinge k_s = {rig.k_s:.3g} N m/rad at s = {rig.s_k:.2f} m (magenta joint)")
    for i, st in enumerate(rig.stations, start=1):
        parts.append(f"stations[{i}]: {station_text(st)}")
    return ("; ".join(parts) + ". Frequencies and mode shapes: the exact segmented solver; the manoeuvre and the "
            "free vibration are simulated on the same modes.")


def rolling_times(t: float, rate: float) -> np.ndarray:
    """The live plot's empty rolling window ending at simulated time t: TRACE_POINTS times, TRACE_HZ apart in
    real time at ``rate`` simulated seconds per real second."""
    dt = max(rate, 1e-6) / TRACE_HZ
    return t - dt * np.arange(TRACE_POINTS)[::-1]


def now_line(x: np.ndarray, t: float) -> np.ndarray:
    """The live plot's "now" series: a step at t of its own scale clipped to [0, 1] (only the jump is drawn)."""
    return np.where(x < t, -1.0, 2.0)


def run_plot_series(result) -> tuple:
    """A simulated run's (t [s], tip [mm], T1 [N], T2 [N]) for the live plot: every n-th sample, at most
    :data:`RUN_PLOT_POINTS` (a 6 s run at 100 Hz sent as 200 points)."""
    step = max(1, int(math.ceil(result.time_s.size / RUN_PLOT_POINTS)))
    return (result.time_s[::step].copy(), 1e3 * result.tip_m[::step], result.tension1_N[::step].copy(),
            result.tension2_N[::step].copy())


def status_text(t: float, tip: float, tensions, states, *, rate: float, playing: bool, magnification: float,
                refusal: str | None, show: str, warning: str | None) -> str:
    """The status line under the figure: time (and slow motion), tip, drawn factor, each cable's state and tension;
    the simulator's refusal of the show and the small-deflection warning below it."""
    slow = f" (slow motion x{1 / rate:.3g})" if rate < 0.999 else ""
    paused = " · paused" if not playing else ""
    c = [f"{st} {newtons(T)}" if st == "taut" else st for st, T in zip(states, tensions)]
    text = (f"t = {shown_time(t):.2f} s{slow}{paused} · tip {1e3 * tip:+.2f} mm · drawn x{magnification:g} · "
            f"cable 1 (+D): {c[0]} · cable 2 (-D): {c[1]}")
    if refusal:
        text += f"\n\n{refusal} Showing mode 1 instead."
    if warning:
        text += f"\n\n**small-deflection model exceeded**: {warning}"
    return text


def shown_time(t: float) -> float:
    """The time the explorer shows [s]: to the time box's 0.01 s (the status line, the box and a paused scene
    all show this one value: one clock)."""
    return round(float(t) + 0.0, 2)


class Figures:
    """One browser's plots and text: the frequency figure, the status line, the live tip/tension plot (the rolling
    trace or the run shown), the tension legend and the frequency tables. Built into the panel by
    :class:`~.controls.Controls` at their places (``build_*``)."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.trace = np.zeros((3, TRACE_POINTS))
        self.trace_t = np.linspace(-TRACE_POINTS / TRACE_HZ, 0, TRACE_POINTS)
        self._next_trace = 0.0
        self._run_plot: tuple | None = None
        self.T_max = 1.0                # top of the tension colour scale [N]

    # ------------------------------------------------------------------ the panel's handles, built in its order
    def build_figure(self, gui):
        """The frequency/chi figure and the status line under it (the panel's top)."""
        ex = self.ex
        # created with the default rig's figure: each re-render of a plotly element in viser's client
        # can race a pending plotly redraw (a page error "_redrawFromAutoMarginCount"), so no empty first figure
        first = geo.frequency_figure(analyse(ex.rig, N_MODES).to_json(), bool(ex.rig.cables))
        _serialise_plotly(gui)
        self.fig = gui.add_plotly(first, config=geo.PLOTLY_CONFIG, aspect=PLOT_ASPECT)
        ex.send.remember(self.fig, "json", first.to_json())
        self.status = gui.add_markdown("")

    def build_lesson_table(self, gui):
        self.lesson_freq_md = gui.add_markdown("")

    def build_live_plot(self, gui):
        """The live tip/tension plot and the tension legend (the Lesson tab)."""
        self.live = gui.add_uplot(
            data=(self.trace_t, self.trace[0], self.trace[1], self.trace[2], np.zeros(TRACE_POINTS)),
            series=({"label": "t [s]"}, {"label": "tip [mm]", "stroke": "#285aaa", "scale": "mm"},
                    {"label": "T1 [N]", "stroke": "#dc3c14", "scale": "N"},
                    {"label": "T2 [N]", "stroke": "#e0a000", "scale": "N"},
                    {"label": "now", "stroke": "#000000", "width": 1.5, "scale": "now", "points": {"show": False}}),
            scales={"x": {"time": False}, "now": {"auto": False, "range": (0.0, 1.0)}},
            axes=({"label": "t [s]"}, {"scale": "mm", "label": "tip [mm]"},
                  {"scale": "N", "side": 1, "label": "tension [N]", "grid": {"show": False}}),
            title="tip and cable tensions (line: now)", aspect=LIVE_PLOT_ASPECT)
        self.legend = gui.add_html(geo.tension_legend_html(1.0))

    def build_view_table(self, gui):
        self.freq_md = gui.add_markdown("")

    # ------------------------------------------------------------------ what they show
    def show_rig(self, rig: Rig, answer: dict, figure):
        """A new rig's figure (the whole figure only when it changed) and tables (inside the caller's atomic block)."""
        send = self.ex.send
        if send.changed(self.fig, "json", figure.to_json()):
            self.fig.figure = figure
        send(self.freq_md, "content", frequency_markdown(rig, answer))
        send(self.lesson_freq_md, "content", lesson_frequencies_markdown(answer))

    def set_tension_scale(self, T_max: float):
        """The top of the cables' colour scale [N], and its legend."""
        self.T_max = T_max
        self.ex.send(self.legend, "content", geo.tension_legend_html(T_max))

    def reset_trace(self, t: float):
        """An empty rolling window ending at simulated time t (its samples TRACE_HZ apart in real time)."""
        self.trace_t = rolling_times(t, self.ex.clock.time_rate())
        self.trace[:] = 0.0

    def update_trace(self, t: float, tip: float, T1: float, T2: float, force: bool, now: float):
        """The rolling trace gains the state drawn at t (at most TRACE_HZ), and the live plot is sent
        (inside draw()'s atomic block)."""
        if not (force or now >= self._next_trace):
            return
        self._next_trace = now + 1.0 / TRACE_HZ
        running = self.ex.clock.current_run() is not None
        last = float(self.trace_t[-1])
        if not running and (t < last - 1e-9 or t > last + 2.0):   # a new show, a scrub back, a jump
            self.reset_trace(t)
            last = float(self.trace_t[-1])
        if not running and t > last + 1e-9:
            self.trace = np.roll(self.trace, -1, axis=1)
            self.trace[:, -1] = (1e3 * tip, T1, T2)
            self.trace_t = np.roll(self.trace_t, -1)
            self.trace_t[-1] = t
        self.send_live(t)

    def send_live(self, t: float):
        """The live plot: the run's series (or the rolling trace) and the 'now' line at t (a step of its scale)."""
        if self.ex.clock.current_run() is not None and self._run_plot is not None:
            x, tip, T1, T2 = self._run_plot
        else:
            x, tip, T1, T2 = self.trace_t, self.trace[0], self.trace[1], self.trace[2]
        self.live.data = (x, tip, T1, T2, now_line(x, t))

    def show_run(self, run):
        """A new run as the animated one: the time slider's range, the live plot's series, the tension scale."""
        self.ex.controls.show_time(end=float(run.frame_t[-1]) if run.frame_t.size else 1.0)
        self._run_plot = run_plot_series(run.result)
        self.set_tension_scale(max(float(np.max(run.frame_T1, initial=0.0)), float(np.max(run.frame_T2, initial=0.0)),
                                   1e-3))
        self.send_live(0.0)

    def tension_scale(self) -> float:
        """The top of the cables' colour scale [N]."""
        return self.T_max

    def say_status(self, text: str):
        """``text`` as the status line (a refusal, a scenario that cannot be read)."""
        self.ex.send(self.status, "content", text)

    def show_legend(self, cables: bool):
        """The tension legend shown with the cables."""
        self.ex.send(self.legend, "visible", bool(cables))

    def send_status(self, t: float, tip: float, T1: float, T2: float, states):
        ex = self.ex
        clock, objects = ex.clock, ex.objects
        magnification, max_deflection = objects.drawn_scale()
        text = status_text(t, tip, (T1, T2), states, rate=clock.time_rate(), playing=clock.is_playing(),
                           magnification=magnification, refusal=clock.refusal(),
                           show=ex.controls.show(),
                           warning=geo.deflection_warning(max_deflection, ex.rig.L))
        ex.send(self.status, "content", text)
