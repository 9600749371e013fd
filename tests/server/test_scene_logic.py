"""The explorer's pure logic (server/scene/): what a control change computes, the clock, the picker's decision,
teacher mode's texts and followers, the figures' data and the cables' look, tested without a browser.

The truths are the paper's (EI = 0.1775 N m^2 x E/207 GPa, Table 2), closed forms (the cable law from the
two anchors' geometry, sin(omega t) at a quarter period, a finite difference of the mode shape) and each
control's documented meaning; the viser-facing methods call these functions (tests/server/test_browser.py
and tests/server/test_explorer_shaping.py drive them).
"""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

from cablelink.server.scene import clock, controls, figures, objects, picker, teacher
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import ParameterError
from cablelink.solver.scenario import load_scenario, scenario_names

STEEL = load_scenario("tang2021-steel", allow_path=False).rig
#: the values of the controls a scenario does not set (an unticked effect keeps its slider)
UNSET = dict(w_consistent=False, w_ms=7.0, w_Js=0.0, w_sm=0.3, w_ks=1.0, w_sk=0.2, w_khub=2.0)
WIDE = {name: (-1e9, 1e9) for name in controls.CLAMPED}


def steel_values(**changes) -> dict:
    return UNSET | controls.scenario_settings(STEEL, WIDE) | changes


# --------------------------------------------------------------------------- controls

@pytest.mark.parametrize("name", scenario_names())
def test_a_scenario_shown_by_the_controls_is_the_scenario(name):
    """scenario_settings then rig_from_values: the rig the scenario file gives (two functions, inverse)."""
    rig = load_scenario(name, allow_path=False).rig
    back = controls.rig_from_values(rig, UNSET | controls.scenario_settings(rig, WIDE))
    for field in ("L", "D", "k", "T0", "mp", "Jp", "e", "rho", "m_s", "k_s", "k_hub", "cables"):
        assert getattr(back, field) == getattr(rig, field), field
    # EI is rescaled by E/E_base with E = E_base: the same value but for the last bit (copper: 1 ulp)
    assert back.EI == pytest.approx(rig.EI, rel=4e-16)


def test_control_values_mean_what_their_labels_say():
    # the paper keeps the steel section: EI = 0.1775 N m^2 x E/207 GPa; rho only with "scale rho with density"
    half = controls.rig_from_values(STEEL, steel_values(w_material="custom", w_E=103.5, w_density=3925.0))
    assert half.EI == pytest.approx(0.1775 / 2, rel=1e-12) and half.rho == STEEL.rho
    both = controls.rig_from_values(STEEL, steel_values(w_material="custom", w_E=103.5, w_density=3925.0,
                                                        w_consistent=True))
    assert both.rho == pytest.approx(STEEL.rho / 2, rel=1e-12)
    # m_s in grams, k_s and k_hub as log10 [N m/rad]; unticked: no point mass, an intact link, a clamped hub
    located = controls.rig_from_values(STEEL, steel_values(w_point=True, w_ms=12.0, w_sm=0.4, w_hinge=True,
                                                           w_ks=0.8, w_sk=0.2, w_clamped=False, w_khub=1.5))
    assert (located.m_s, located.s_m, located.s_k) == (pytest.approx(0.012), 0.4, 0.2)
    assert located.k_s == pytest.approx(6.309573, rel=1e-6) and located.k_hub == pytest.approx(31.622777, rel=1e-6)
    plain = controls.rig_from_values(STEEL, steel_values(w_ms=12.0, w_ks=0.8, w_khub=1.5))
    assert plain.m_s == 0 and math.isinf(plain.k_s) and math.isinf(plain.k_hub)
    assert not controls.rig_from_values(STEEL, steel_values(w_cables=False)).cables


def test_a_scenario_value_outside_a_control_is_clamped_to_its_range():
    stiff = STEEL.replace(k=50000.0, k_hub=1e6)
    limits = WIDE | {"w_k": (0.0, 20000.0), "w_khub": (-1.0, 4.0)}
    values = controls.scenario_settings(stiff, limits)
    assert values["w_k"] == 20000.0 and values["w_khub"] == 4.0 and values["w_clamped"] is False
    assert "w_ms" not in values and values["w_point"] is False       # an absent effect: only its box unticked


def test_a_refusal_is_shown_beside_its_cause():
    assert controls.note_for("T0") == controls.note_for("k") == "t0_note"
    assert controls.note_for("s_m") == controls.note_for("k_s") == "located_note"
    assert controls.note_for("EI") == controls.note_for("rig") == "rig_note"


def _explorer():
    """A real ClientExplorer on its own viser server, no browser (its camera a stand-in)."""
    import socket

    import viser

    from cablelink.server.scene import ClientExplorer
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    camera = types.SimpleNamespace(aspect=1.3, fov=1.0, on_update=lambda _f: None)
    client = types.SimpleNamespace(gui=server.gui, scene=server.scene, atomic=server.atomic, camera=camera,
                                   client_id=1, add_notification=lambda *a, **k: None)
    e = ClientExplorer(client, None)
    e.playing = False
    return server, e


def test_reset_all_gives_the_controls_a_new_browser_gets():
    """reset_values and the scenario's settings against the controls as _build_gui creates them."""
    fresh_server, fresh = _explorer()
    server, e = _explorer()
    try:
        first = fresh.control_values()
        changes = dict(w_show="mode 2", w_speed=0.5, w_amp=12.0, w_auto_mag=False, w_mag=40.0, w_consistent=True,
                       w_zeta=0.1, w_point=True, w_hinge=True, w_shaper="ZV", w_shaper_modes=1, w_k=1000.0,
                       w_T0=1.0, w_material="copper", w_scenario="tang2021-aluminium")
        e.controls.set_controls(changes)
        assert all(e.control_values()[k] != first[k] for k in changes)
        e.reset_all()
        assert e.control_values() == first
    finally:
        for x, srv in ((e, server), (fresh, fresh_server)):
            x.closed = True
            srv.stop()


def test_a_refused_rig_is_said_beside_its_control():
    """T0 past buckling (steel buckles at 5.005 N, the slider goes to 6 N): the note under T0 and the status say
    so and the last computed rig stays (the refusal once raised TypeError in the slider's callback instead)."""
    server, e = _explorer()
    try:
        before = e.rig
        e.w_T0.value = 5.5
        # written for a student (issue 25): the cause, then what to do, then where the equations are
        assert e.t0_note.content.startswith("**Not shown: T0.**") and "buckle" in e.t0_note.content
        assert "Lower T0" in e.t0_note.content and "Eqs." in e.t0_note.content
        assert e.status.content.startswith("**Not shown: T0.**") and e.status.content.endswith("(see the control)")
        assert e.rig is before and e.rig_note.content == ""
        e.w_T0.value = 1.0                                  # back below buckling: computed again, the note cleared
        assert e.rig.T0 == 1.0 and e.t0_note.content.startswith("buckles at T0 = 5")
    finally:
        e.closed = True
        server.stop()


# --------------------------------------------------------------------------- clock

def test_a_mode_plays_one_period_per_real_second_at_most_and_a_run_in_slow_motion():
    f1 = 2.724224                                    # Table 2, steel, cables: 2.72 periods per second in reality
    assert clock.animation_rate(1.0, f1) * f1 == pytest.approx(1.0)
    assert clock.animation_rate(2.0, f1) * f1 == pytest.approx(2.0)
    assert clock.animation_rate(1.0, 0.5) == 1.0    # a slow mode is never sped up
    assert clock.animation_rate(1.0) == clock.SLOW_MOTION < 1
    # a step is one frame: 1/FPS of the mode's period, 1/FPS s of a run
    assert clock.frame_step(f1) * f1 * clock.FPS == pytest.approx(1.0)
    assert clock.frame_step() * clock.FPS == pytest.approx(1.0)


def test_the_clock_wraps_only_past_a_runs_end():
    assert clock.wrapped_time(6.01, 6.0) == 0.0
    assert clock.wrapped_time(6.0, 6.0) == 6.0
    assert clock.wrapped_time(1e6) == 1e6              # a mode shape never wraps


def test_the_show_control_names_its_mode():
    assert clock.shown_mode("mode 3", 5) == 2
    assert clock.shown_mode("mode 5", 3) == 2          # only three computed: the last of them
    assert clock.shown_mode("manoeuvre", 5) == clock.shown_mode("free vibration", None) == 0


def test_a_mode_state_has_the_tip_amplitude_asked_and_the_cable_law():
    rig = STEEL.replace(T0=1.0)
    shapes = mode_shapes(rig, 3)
    s = np.linspace(0.0, rig.L, 31)
    amp = 5e-3
    for mode in range(3):
        quarter = math.pi / (2 * float(shapes.omega[mode]))
        theta, _, v, slope, tip, T1, T2 = clock.mode_state(rig, shapes, mode, amp, quarter, s)
        assert theta == 0.0 and abs(tip) == pytest.approx(amp, rel=1e-9)        # sin(omega T/4) = 1
        h = 1e-6                                                                  # v'(L) by a finite difference
        psi = lambda x: shapes(np.array([x]))[mode][0]                           # noqa: E731
        assert slope == pytest.approx(tip / psi(rig.L) * (psi(rig.L) - psi(rig.L - h)) / h, rel=1e-4)
        # the cables anchored at (0, +-D) to the tip (L, v): T = max(0, T0 + k (l - l0)), l0 = sqrt(L^2 + D^2)
        l0 = math.hypot(rig.L, rig.D)
        law = [max(0.0, rig.T0 + rig.k * (math.hypot(rig.L, tip - y) - l0)) for y in (rig.D, -rig.D)]
        assert (T1, T2) == (pytest.approx(law[0], rel=1e-9, abs=1e-12), pytest.approx(law[1], rel=1e-9, abs=1e-12))
        _, _, v0, *_ = clock.mode_state(rig, shapes, mode, amp, 0.0, s)
        assert np.max(np.abs(v0)) == 0.0                                          # sin(0): at rest


def test_the_tip_amplitude_refers_to_the_peak_when_the_tip_is_a_node():
    psi = np.array([0.0, 0.5, 1.0, 0.2])
    assert objects.tip_reference(psi) == 0.2
    assert objects.shape_peak_deflection(psi, 2e-3) == pytest.approx(1e-2)        # the inner peak is 5x the tip
    node = np.array([0.0, 0.7, -0.3, 1e-12])
    assert objects.tip_reference(node) == 0.7


def test_a_run_is_simulated_again_only_when_what_it_depends_on_changes():
    man = clock.run_request("manoeuvre", STEEL, "tang2021-steel", 0.02, 5e-3)
    assert man == clock.run_request("manoeuvre", STEEL, "tang2021-steel", 0.02, 9e-3)   # the amplitude: no matter
    free_key, opts = clock.run_request("free vibration", STEEL, "tang2021-steel", 0.02, 5e-3)
    assert opts == {"profile": "hold", "initial_tip": 5e-3}
    assert free_key != clock.run_request("free vibration", STEEL, "tang2021-steel", 0.02, 9e-3)[0]
    assert man[0] != clock.run_request("manoeuvre", STEEL, "tang2021-steel", 0.03, 5e-3)[0]
    assert clock.run_request("mode 2", STEEL, "tang2021-steel", 0.02, 5e-3) is None


def test_the_teacher_ticks_first():
    a, b, t = object(), object(), object()
    assert clock.tick_order([a, t, b], t) == [t, a, b]
    assert clock.tick_order([a, b], t) == [a, b]           # a teacher gone: the others in their order
    assert clock.tick_order([a, b], None) == [a, b]


# --------------------------------------------------------------------------- picker

MANOEUVRE_KEY = (STEEL, "tang2021-steel", 0.02, "manoeuvre", None)


def test_the_picker_shapes_only_the_manoeuvre_with_a_whole_number_of_modes():
    none = picker.shaping_plan("none", MANOEUVRE_KEY, 2, 5.0)
    assert none.kind is None and none.note == picker.SHAPER_INTRO and not none.error
    mode = picker.shaping_plan("ZVD", (STEEL, "tang2021-steel", 0.02, "mode 1", None), 2, 5.0)
    assert mode.kind is None and "show = manoeuvre" in mode.note and not mode.error
    assert picker.shaping_plan("ZVD", None, 2, 5.0).kind is None                    # nothing computed yet
    bad = picker.shaping_plan("ZV", MANOEUVRE_KEY, 2.5, 5.0)
    assert bad.kind is None and bad.error and bad.note.startswith("**Not shown: modes shaped.**")
    assert "1 to 4" in bad.note and "2.5 asked" in bad.note and "3^" not in bad.note      # issue 25: for students
    ei = picker.shaping_plan("EI", MANOEUVRE_KEY, 3.0, 10.0)
    assert (ei.kind, ei.modes, ei.tolerance_pct) == ("ei", 3, 10.0)
    zv = picker.shaping_plan("ZV", MANOEUVRE_KEY, 1, 10.0)
    assert (zv.kind, zv.modes, zv.tolerance_pct) == ("zv", 1, None)                 # the tolerance is EI's only


def test_a_shaped_move_too_long_for_the_run_says_how_to_shorten_it():
    long = picker.shaping_refusal(ParameterError("duration", "the shaped move is longer than the run"))
    assert long.startswith("**Not shown: the shaped move.**") and f"{picker.RUN_DURATION_S:g} s" in long
    assert "ZV" in long
    other = picker.shaping_refusal(ParameterError("zeta", "must be below 1"))
    assert other.startswith("**Not shown: zeta.** Zeta must be below 1. Change zeta back")
    five = picker.shaping_refusal(ParameterError("shaper_modes", "must be from 1 to 4 (at most 4 (a convolution of "
                                                                 "up to 3^4 impulses)), got 5"))
    assert "1 to 4" in five and "5 asked" in five and "convolution" not in five
    assert picker.shaping_note("ZVD", 1, "shown").endswith("(1 mode).")
    assert picker.shaping_note("ZVD", 2, "done").startswith("ZVD shaper on the manoeuvre (2 modes);")


# --------------------------------------------------------------------------- teacher mode

def test_only_the_open_browsers_that_follow_the_current_teacher_are_its_followers():
    def browser(following=True, closed=False):
        return types.SimpleNamespace(following=following, closed=closed)
    lead, f1, f2, alone, gone = browser(False), browser(), browser(), browser(False), browser(closed=True)
    everyone = [lead, f1, alone, f2, gone]
    assert teacher.followers_of(everyone, lead, lead) == [f1, f2]
    assert teacher.followers_of(everyone, lead, f1) == []          # no longer the teacher: shares nothing
    assert teacher.followers_of(everyone, None, None) == []


def test_the_class_is_told_who_leads():
    assert teacher.class_status_text(True, True, 3) == "**You lead the class** (3 following)."
    assert teacher.class_status_text(False, True, 3) == "A teacher leads the class (3 following)."
    assert teacher.class_status_text(False, False, 0) == "No teacher leads the class now."
    assert teacher.badge_text(False, True) is None
    assert "your controls are locked" in teacher.badge_text(True, True)
    assert "waiting" in teacher.badge_text(True, False)
    # no emoji (a box without an emoji font, issue 25): the icon is an inline SVG, the text plain ASCII
    assert teacher.badge_text(True, True).isascii() and "<svg" in teacher.badge_text(True, True)
    assert teacher.lead_announcement(True)[0] == "New teacher"
    assert teacher.lead_announcement(False)[0] == "The teacher leads"


# --------------------------------------------------------------------------- figures

def test_the_frequency_table_shows_table_2():
    from cablelink.solver.frequencies import analyse
    answer = analyse(STEEL, 5).to_json()
    md = figures.frequency_markdown(STEEL, answer)
    rows = [line for line in md.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) == 5
    assert rows[0].startswith("| 1 | 1.04465 | 2.72422 |")                        # Table 2, steel: 1.0446, 2.7242


def test_the_buckling_note_warns_above_80_percent():
    answer = {"buckling_T0_N": 5.0}
    assert figures.buckling_note(STEEL.replace(T0=1.0), answer) == "buckles at T0 = 5 N (both cables taut)"
    assert figures.buckling_note(STEEL.replace(T0=4.1), answer).startswith("**Close to buckling**: T0 = 4.1 N")
    hinge = STEEL.replace(k_s=10.0, s_k=0.2)
    assert figures.buckling_note(hinge, {"buckling_T0_N": None}) == "no buckling load claimed with a hinge"
    assert figures.buckling_note(STEEL, {"buckling_T0_N": None}) == ""


def test_the_live_plot_of_a_run_is_at_most_RUN_PLOT_POINTS_samples_in_mm():
    t = np.linspace(0.0, 6.0, 601)
    result = types.SimpleNamespace(time_s=t, tip_m=1e-3 * np.sin(t), tension1_N=t + 1, tension2_N=t + 2)
    x, tip, T1, T2 = figures.run_plot_series(result)
    assert 100 < x.size <= figures.RUN_PLOT_POINTS and x[0] == 0.0 and x[-1] > 5.9
    np.testing.assert_allclose(tip, np.sin(x), rtol=1e-12)
    np.testing.assert_allclose(T2 - T1, 1.0)
    assert list(figures.now_line(np.array([0.0, 1.0, 2.0, 3.0]), 2.0)) == [-1.0, -1.0, 2.0, 2.0]
    window = figures.rolling_times(10.0, 0.25)
    assert window.size == figures.TRACE_POINTS and window[-1] == 10.0
    np.testing.assert_allclose(np.diff(window), 0.25 / figures.TRACE_HZ)


def test_the_status_line_says_slow_motion_pause_and_a_refusal():
    text = figures.status_text(1.234, 2e-3, (1.5, 0.0), ("taut", "slack"), rate=0.25, playing=False,
                               magnification=20.0, refusal="**Not shown: the manoeuvre.** Cause. To do.",
                               show="manoeuvre", warning=None)
    first = text.splitlines()[0]
    assert first == ("t = 1.23 s (slow motion x4) · paused · tip +2.00 mm · drawn x20 · "
                     "cable 1 (+D): taut 1.50 N · cable 2 (-D): slack")
    assert "**Not shown: the manoeuvre.** Cause. To do. Showing mode 1 instead." in text
    assert "slow motion" not in figures.status_text(0, 0, (0, 0), ("off", "off"), rate=1.0, playing=True,
                                                    magnification=1, refusal=None, show="mode 1", warning=None)
    assert "small-deflection model exceeded" in figures.status_text(
        0, 0, (0, 0), ("off", "off"), rate=1.0, playing=True, magnification=1, refusal=None, show="mode 1",
        warning="too far")


def test_the_located_note_names_each_effect():
    assert figures.located_text(STEEL).startswith("No located effect.")
    text = figures.located_text(STEEL.replace(m_s=0.012, s_m=0.4, k_s=6.3, s_k=0.2))
    assert "point mass 12.0 g at s = 0.40 m" in text and "hinge k_s = 6.3 N m/rad at s = 0.20 m" in text


# --------------------------------------------------------------------------- scene objects

def test_a_cable_looks_as_its_tension_says():
    taut = objects.cable_look(STEEL, 1.234, 2.0, 1)
    assert taut[:2] == ("taut", "cable 1: taut 1.23 N") and taut[3] > objects.cable_look(STEEL, 0.0, 2.0, 1)[3]
    slack = objects.cable_look(STEEL, 0.0, 2.0, 2)
    assert slack[:2] == ("slack", "cable 2: slack") and slack[2] == tuple(int(c) for c in objects.SLACK_COLOR)
    assert objects.cable_look(STEEL.replace(cables=False), 0.0, 2.0, 1)[:2] == ("off", "cable 1: off")
    assert objects.cable_look(STEEL, 2.0, 2.0, 1)[2] != objects.cable_look(STEEL, 0.2, 2.0, 1)[2]  # the scale


def test_a_cable_label_sits_on_its_own_side():
    tip = np.array([0.6, 0.01, 0.0], np.float32)
    up = objects.cable_label_position(np.array([0.0, 0.1, 0.0], np.float32), tip)
    down = objects.cable_label_position(np.array([0.0, -0.1, 0.0], np.float32), tip)
    assert up[0] == pytest.approx(0.3) and up[1] > 0.055 > 0 > down[1] and up[2] > 0


def test_the_magnification_label():
    assert objects.magnification_text(1.0, True) == "deflection to scale (automatic)"
    assert objects.magnification_text(50.0, False) == "deflection drawn x50 (manual)"
