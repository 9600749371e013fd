"""The animation clock of one browser: play, pause, step, the time rate (slow motion), the wrap at a run's end,
the state drawn at a time (a simulator frame or a mode shape), the run prepared for the show chosen.
"""
from __future__ import annotations

import math

import numpy as np

from cablelink.solver.parameters import ParameterError

from .. import scene_geometry as geo
from .. import sim_adapter
from .config import FPS, LINK_SEGMENTS, RUN_DURATION_S, RUN_FS, SLOW_MOTION
from .objects import cable_tensions


class AnimationClock:
    """One browser's animation clock and the state it draws."""

    def _set_playing(self, playing: bool):
        self.playing = bool(playing)
        label = "pause" if self.playing else "play"
        self._send(self.w_buttons, "options", (label, "step", "reset all"))

    def step_size(self) -> float:
        """One frame of simulated time: 1/30 s of a run, 1/30 of the period of the shown mode."""
        if self.run is None and self.shapes is not None:
            return 1.0 / (FPS * max(float(self._shown_frequency()), 1e-9))
        return 1.0 / FPS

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
