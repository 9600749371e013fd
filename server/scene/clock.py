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
from .objects import cable_tensions, tip_reference


def frame_step(mode_frequency_hz: float | None = None) -> float:
    """One frame of simulated time [s]: 1/FPS of a run, 1/FPS of the period of the shown mode (``mode_frequency_hz``,
    None while a run is shown)."""
    if mode_frequency_hz is not None:
        return 1.0 / (FPS * max(float(mode_frequency_hz), 1e-9))
    return 1.0 / FPS


def animation_rate(speed: float, mode_frequency_hz: float | None = None) -> float:
    """Simulated seconds per real second at the speed control's ``speed``: a run in slow motion (:data:`SLOW_MOTION`),
    a mode shape at most one period per real second (``mode_frequency_hz``, None while a run is shown)."""
    if mode_frequency_hz is not None:
        return speed * min(1.0, 1.0 / max(mode_frequency_hz, 1e-9))
    return speed * SLOW_MOTION


def wrapped_time(t: float, run_end: float | None = None) -> float:
    """The clock after a step to ``t``: back to 0 past the run's last frame ``run_end`` (a mode shape never wraps)."""
    if run_end is not None and t > run_end:
        return 0.0
    return t


def shown_mode(show: str, n_modes: int | None) -> int:
    """The index of the mode the "show" control ``show`` draws ("mode 3": 2), within the ``n_modes`` computed;
    0 for a run (its frames are drawn with mode 1's shape when they hold only the tip)."""
    mode = int(show.split()[-1]) - 1 if show.startswith("mode") else 0
    return min(mode, n_modes - 1) if n_modes is not None else 0


def mode_state(rig, shapes, mode: int, amplitude_m: float, t: float, s: np.ndarray):
    """(theta, s, v(s), v'(L), tip_v, T1, T2) of mode ``mode`` vibrating at time t [s]: the hub at rest,
    v(s, t) = q psi(s) sin(omega t) with q such that the tip's amplitude is ``amplitude_m`` (:func:`~cablelink.server.scene.objects.tip_reference`),
    the cables' tensions from the simulator's cable law (:func:`~cablelink.server.scene.objects.cable_tensions`)."""
    psi = shapes(s)[mode]
    dpsi_L = float(shapes(rig.L, 1)[mode, 0])
    q = amplitude_m / tip_reference(psi)
    phase = math.sin(float(shapes.omega[mode]) * t)
    v = q * psi * phase
    tip = float(v[-1])
    T1, T2 = cable_tensions(rig, tip)
    return 0.0, s, v, q * dpsi_L * phase, tip, T1, T2


def run_state(run, shapes, t: float, s: np.ndarray):
    """(theta, s, v(s), v'(L), tip_v, T1, T2) of a simulated run's frame at time t: its deflection at the stations
    ``s`` (interpolated, or mode 1's shape scaled to the tip when the frames hold only the tip)."""
    i = geo.frame_index(run.frame_t, t)
    if run.frame_s.size > 2:
        v = np.interp(s, run.frame_s, run.frame_v[i])
    else:
        psi = shapes(s)[0]
        v = float(run.frame_v[i, -1]) * psi / psi[-1]
    tip = float(v[-1])
    slope = float((v[-1] - v[-2]) / (s[-1] - s[-2]))
    return float(run.frame_theta[i]), s, v, slope, tip, float(run.frame_T1[i]), float(run.frame_T2[i])


def run_request(show: str, rig, scenario: str, zeta: float, amplitude_m: float):
    """The run the "show" control asks for: (its key, the simulator's options), or None for a mode shape.

    The key is what the run depends on (the free vibration's start also on ``amplitude_m``): the same key,
    no new simulation.
    """
    if show not in ("manoeuvre", "free vibration"):
        return None
    free = show == "free vibration"
    key = (rig, scenario, zeta, show, amplitude_m if free else None)
    return key, (dict(profile="hold", initial_tip=amplitude_m) if free else {})


def tick_order(explorers: list, teacher) -> list:
    """The explorers in the order the animation thread ticks them: the teacher's clock first (followers copy it)."""
    explorers = list(explorers)
    if teacher is not None and teacher in explorers:
        explorers.remove(teacher)
        explorers.insert(0, teacher)
    return explorers


class AnimationClock:
    """One browser's animation clock and the state it draws."""

    def _set_playing(self, playing: bool):
        self.playing = bool(playing)
        label = "pause" if self.playing else "play"
        self._send(self.w_buttons, "options", (label, "step", "reset all"))

    def _mode_frequency(self) -> float | None:
        """The shown mode's frequency [Hz], None while a run is shown (or nothing computed yet)."""
        return self._shown_frequency() if self.run is None and self.shapes is not None else None

    def step_size(self) -> float:
        """One frame of simulated time (:func:`frame_step`)."""
        return frame_step(self._mode_frequency())

    def time_rate(self) -> float:
        """Simulated seconds per real second: slow motion (shown in the status; :func:`animation_rate`)."""
        return animation_rate(float(self.w_speed.value), self._mode_frequency())

    def _wrap(self, t: float) -> float:
        run = self.run
        return wrapped_time(t, float(run.frame_t[-1]) if run is not None and run.frame_t.size else None)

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
        return shown_mode(self.w_show.value, len(self.shapes.omega) if self.shapes is not None else None)

    def _shown_frequency(self) -> float:
        return float(self.shapes.frequencies_hz[self._shown_mode()])

    def state_at(self, t: float):
        """(theta, s, v(s), v'(L), tip_v, T1, T2) at animation time t: simulator frames or a mode shape."""
        rig, shapes, run = self.rig, self.shapes, self.run
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        if run is not None and run.frame_t.size:
            return run_state(run, shapes, t, s)
        return mode_state(rig, shapes, self._shown_mode(), 1e-3 * float(self.w_amp.value), t, s)

    def _prepare_animation(self):
        zeta = float(self.w_zeta.value)
        request = run_request(self.w_show.value, self.rig, self.scenario, zeta, 1e-3 * float(self.w_amp.value))
        if request is not None:
            key, opts = request
            if key != self.run_key:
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
