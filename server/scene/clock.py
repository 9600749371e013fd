"""The animation clock of one browser: play, pause, step, the time rate (slow motion), the wrap at a run's end,
the state drawn at a time (a simulator frame or a mode shape), the run prepared for the show chosen.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from cablelink.solver.parameters import ParameterError
from cablelink.solver.simulation import small_deflection_exceeded

from .. import scene_geometry as geo
from .. import sim_adapter
from .config import FPS, LINK_SEGMENTS, RUN_DURATION_S, RUN_FS, SLOW_MOTION
from .figures import located_text, shown_time
from .messages import deflection_refusal, student_refusal
from .objects import cable_tensions, tip_reference

if TYPE_CHECKING:
    from .explorer import ClientExplorer

#: a mode shape's clock runs over whole periods, about this long [s], then wraps (its time box has an end)
MODE_SPAN_S = 10.0


def mode_span(mode_frequency_hz: float) -> float:
    """The time box's end while a mode is shown [s]: a whole number of the mode's periods, about
    :data:`MODE_SPAN_S` (so the wrap back to 0 is at the same phase: no jump)."""
    period = 1.0 / max(float(mode_frequency_hz), 1e-9)
    return period * max(1, round(MODE_SPAN_S / period))


def kept_time(t: float, run_end: float | None) -> float:
    """The clock after a parameter change: the same instant (the new rig shown at it), within the new run."""
    return float(min(max(t, 0.0), run_end)) if run_end is not None else float(max(t, 0.0))


def run_peak_deflection(run) -> float:
    """The largest real |v| [m] of a simulated run: its frames' and its output's tip (the refusal's number)."""
    peak = float(np.max(np.abs(run.frame_v))) if run.frame_v.size else 0.0
    tip = getattr(getattr(run, "result", None), "tip_m", None)
    if tip is not None and np.size(tip):
        peak = max(peak, float(np.max(np.abs(tip))))
    return peak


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
    """The clock after a step to ``t``: back to 0 past the run's last frame ``run_end`` (a mode shape's
    :func:`mode_span`)."""
    if run_end is not None and t > run_end + 1e-9:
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
    """One browser's animation clock (playing, the time t), the run it animates (or its refusal) and the state
    drawn at a time."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.playing = True
        self.t = 0.0                    # animation clock [s of simulated time]
        self.run = None                 # a simulator Run when the manoeuvre is shown
        self.run_key = None
        self.sim_refusal: str | None = None   # the simulator's message when it cannot run this rig
        self.run_show: str | None = None      # the show of the run animated now

    # ------------------------------------------------------------------ what the other parts read
    def time(self) -> float:
        """The clock's time [s]."""
        return self.t

    def is_playing(self) -> bool:
        return self.playing

    def current_run(self):
        """The run animated now (None: a mode shape, or a refused run)."""
        return self.run

    def current_key(self):
        """The key of the run animated now (what it was simulated for)."""
        return self.run_key

    def refusal(self) -> str | None:
        """The simulator's message when it cannot run this rig, else None."""
        return self.sim_refusal

    def forget_run(self):
        """The next :meth:`prepare_animation` simulates its run again."""
        with self.ex.lock:
            self.run_key = None

    def set_playing(self, playing: bool):
        self.playing = bool(playing)
        self.ex.controls.show_playing(self.playing)

    def _mode_frequency(self) -> float | None:
        """The shown mode's frequency [Hz], None while a run is shown (or nothing computed yet)."""
        return self.shown_frequency() if self.run is None and self.ex.shapes is not None else None

    def step_size(self) -> float:
        """One frame of simulated time (:func:`frame_step`)."""
        return frame_step(self._mode_frequency())

    def time_rate(self) -> float:
        """Simulated seconds per real second: slow motion (shown in the status; :func:`animation_rate`)."""
        return animation_rate(self.ex.controls.speed(), self._mode_frequency())

    def run_end(self) -> float | None:
        """The time box's end [s]: the run's last frame, or a shown mode's :func:`mode_span`."""
        run = self.run
        if run is not None and run.frame_t.size:
            return float(run.frame_t[-1])
        if self.ex.shapes is not None:
            return mode_span(self.shown_frequency())
        return None

    def wrap(self, t: float) -> float:
        return wrapped_time(t, self.run_end())

    def _shown_time(self, t: float) -> float:
        """The one clock's value (:func:`~.figures.shown_time`), within the time box's range."""
        end = self.run_end()
        return shown_time(min(t, end) if end is not None else t)

    def send_scrub(self, t: float):
        """The time box at the clock's time (playing or paused: one clock)."""
        self.ex.controls.show_time(self._shown_time(t))

    def set_time(self, t: float):
        with self.ex.lock:
            self.t = float(t)

    def step(self):
        """One frame on, paused (exact: a mode's frame is well below 0.01 s)."""
        self.set_playing(False)
        with self.ex.lock:
            self.t = self.wrap(self.t + self.step_size())

    def tick(self, dt: float):
        with self.ex.lock:
            self.t = self.wrap(self.t + dt * self.time_rate())
            t = self.t
        self.ex.draw(t)

    def follow_clock(self, playing: bool, t: float):
        """The teacher's play state and time (a follower's clock is the teacher's)."""
        if self.playing != playing:
            self.set_playing(playing)
        self.set_time(t)
        if not playing:
            self.ex.draw(self.t, force_status=True)
        self.send_scrub(self.t)

    def follow_tick(self, playing: bool, t: float):
        if self.playing != playing:
            self.set_playing(playing)
        if playing:
            self.set_time(t)
            self.ex.draw(self.t)

    def shown_mode(self) -> int:
        shapes = self.ex.shapes
        return shown_mode(self.ex.controls.show(), len(shapes.omega) if shapes is not None else None)

    def shown_frequency(self) -> float:
        return float(self.ex.shapes.frequencies_hz[self.shown_mode()])

    def state_at(self, t: float):
        """(theta, s, v(s), v'(L), tip_v, T1, T2) at animation time t: simulator frames or a mode shape."""
        ex = self.ex
        rig, shapes, run = ex.rig, ex.shapes, self.run
        s = np.linspace(0.0, rig.L, LINK_SEGMENTS + 1)
        if run is not None and run.frame_t.size:
            return run_state(run, shapes, t, s)
        return mode_state(rig, shapes, self.shown_mode(), ex.controls.amplitude_m(), t, s)

    def animate(self, run):
        """``run`` as the animated one (the shaper's shaped run), the clock kept within it (the caller shows it:
        :meth:`~.figures.Figures.show_run`)."""
        with self.ex.lock:
            self.run = run
            self.t = kept_time(self.t, float(run.frame_t[-1]) if run.frame_t.size else None)

    def _refuse(self, key, refusal: str):
        """No run for ``key``: ``refusal`` said in the status, a mode shape's clock."""
        with self.ex.lock:
            self.run, self.run_key, self.sim_refusal = None, key, refusal
        self._set_mode_clock()

    def prepare_animation(self):
        ex = self.ex
        controls = ex.controls
        rig = ex.rig
        zeta = controls.zeta()
        show = controls.show()
        request = run_request(show, rig, ex.scenario, zeta, controls.amplitude_m())
        if request is not None:
            key, opts = request
            if key != self.run_key:
                try:
                    run = sim_adapter.simulate(rig, scenario=ex.scenario, zeta=zeta, fs=RUN_FS,
                                               duration=RUN_DURATION_S, frame_fps=FPS, **opts)
                except ParameterError as err:       # the simulator's own message, shown
                    self._refuse(key, student_refusal(err.name, err.reason, rig).markdown(ex.api_url()))
                    if rig.has_located_effects:      # the simulator's whole message beside the controls
                        controls.say("m_s", located_text(rig) + f"\n\n**simulator**: {err.name}: {err.reason}")
                    return
                except Exception as err:            # shown, never a crash of the page
                    self._refuse(key, f"**Not shown: the {show}.** The simulation failed "
                                      f"({err}). Change a parameter back, or watch a mode shape.")
                    return
                peak = run_peak_deflection(run)
                if small_deflection_exceeded(peak, rig.L):       # outside the model: said, not drawn
                    self._refuse(key, deflection_refusal(peak, rig.L, show).markdown(ex.api_url()))
                    return
                with ex.lock:
                    previous, shown_before = self.run, self.run_show
                    self.sim_refusal, self.run_show = None, key[3]
                    self.run, self.run_key = run, key
                    self.t = kept_time(self.t, float(run.frame_t[-1]) if run.frame_t.size else None)
                ex.objects.keep_for_compare(previous, run, shown_before == key[3])
                ex.figures.show_run(run)
        else:
            with ex.lock:
                self.run, self.run_key, self.sim_refusal = None, None, None
            self._set_mode_clock()
        figures = ex.figures
        figures.show_legend(bool(rig.cables))
        if self.run is None and ex.shapes is not None:
            amp = controls.amplitude_m()
            figures.set_tension_scale(max(max(cable_tensions(rig, amp)), max(cable_tensions(rig, -amp)), 1e-3))

    def _set_mode_clock(self):
        """No run shown (a mode shape, or a refused run): the time box spans whole periods of the shown mode."""
        ex = self.ex
        if ex.shapes is not None:
            end = mode_span(self.shown_frequency())
            ex.controls.show_time(end=end)
            with ex.lock:
                self.t = kept_time(self.wrap(self.t), end)
