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

from cablelink.solver.parameters import Rig

from .. import scene_geometry as geo
from .config import FE_DRAW_ELEMENTS, RUN_PLOT_POINTS, TRACE_HZ, TRACE_POINTS
from .objects import newtons

#: the page script that draws each plotly figure one call at a time (viser's plot component does not wait for a
#: draw before the next one or a purge: plotly.js's "_redrawFromAutoMarginCount" page error); shipped with the pages
PLOTLY_SERIAL_JS = Path(__file__).resolve().parents[2] / "static" / "plotly-serial.js"


@cache
def _plotly_serial_source() -> str:
    return PLOTLY_SERIAL_JS.read_text(encoding="utf-8")


def _serialise_plotly(gui) -> None:
    """Run static/plotly-serial.js in this browser's page before its first figure (viser 1.1 has no public call
    for a page script: this is the message it sends plotly.min.js with; the script wraps Plotly when it is set)."""
    from viser import _messages
    gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=_plotly_serial_source()))


class Figures:
    """The live plot, the run shown in it, the status line and the located-effects note of one browser."""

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
