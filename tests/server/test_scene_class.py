"""Issue 25's rules of the explorer, without a browser: what a student reads (refusals, hints, ranges), the
frequency plot's ticks, the one clock, the compare label, the framing, followers locked, wrong codes and roles.

The truths are the rules' own statements checked on numbers written out here (20 Hz is labelled "20"; a
cube of water of 100 g has a side of 46.4 mm; five wrong codes lock a minute), the cables-off solver for
inert cables, and the simulator's own run for the small-deflection refusal (tests/server/test_browser_class.py
drives the same in Chromium).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.server import scene_geometry as geo
from cablelink.server.scene import clock, messages, objects, teacher
from cablelink.solver.frequencies import analyse
from cablelink.solver.scenario import load_scenario

STEEL = load_scenario("tang2021-steel", allow_path=False).rig


# --------------------------------------------------------------------------- the frequency plot's ticks

def test_log_ticks_are_1_2_5_with_their_full_values():
    values, texts, (bottom, top) = geo.log_ticks(1.04, 105.0)
    assert texts == ["1", "2", "5", "10", "20", "50", "100", "200"]
    assert [float(t) for t in texts] == values                        # each text is the value it stands for
    assert 10**bottom <= 1.04 and 10**top >= 105.0
    small = geo.log_ticks(0.5, 14.0)[1]
    assert small == ["0.5", "1", "2", "5", "10", "20"]                # copper, 50 g: 0.5 Hz reads "0.5", not "5"
    assert geo.log_ticks(0.01, 5000.0)[1] == ["0.01", "0.1", "1", "10", "100", "1000", "10000"]   # decades only
    with pytest.raises(ValueError):
        geo.log_ticks(0.0, 1.0)


def test_the_frequency_figure_labels_its_log_axis_and_keeps_the_legend_above_the_data():
    answer = analyse(STEEL, 5).to_json()
    layout = geo.frequency_figure(answer, True).dict["layout"]
    y = layout["yaxis"]
    assert y["tickmode"] == "array" and y["ticktext"] == [f"{v:g}" for v in y["tickvals"]]
    data = answer["without_cables_hz"] + answer["with_cables_hz"]
    assert 10 ** y["range"][0] <= min(data) and 10 ** y["range"][1] >= max(data)     # every point on the axis
    assert layout["legend"]["y"] >= 1.0 and layout["legend"]["yanchor"] == "bottom"   # above the plot area
    assert y["tickfont"]["size"] >= 12 and layout["title"]["font"]["size"] >= 12      # the back row


def test_the_lesson_tab_has_f1_to_f3_with_and_without_cables():
    answer = analyse(STEEL, 5).to_json()
    md = messages.lesson_frequencies_markdown(answer)
    assert "no cables 1.045, 3.124, 13.11" in md and "cables 2.724, 6.935, 14.38" in md     # Table 2 of the paper


# --------------------------------------------------------------------------- refusals and hints

def test_inert_cables_are_said_as_a_hint_not_refused():
    assert "k = 0" in messages.inert_cables_hint(STEEL.replace(k=0.0))
    assert "D = 0" in messages.inert_cables_hint(STEEL.replace(D=0.0))
    assert messages.inert_cables_hint(STEEL) is None
    assert messages.inert_cables_hint(STEEL.replace(k=0.0, T0=1.0)) is None          # the pretension acts
    assert messages.inert_cables_hint(STEEL.replace(k=0.0, cables=False)) is None


def test_a_flutter_refusal_says_the_cause_then_what_to_do():
    from cablelink.solver.simulation.events import diverged
    err = diverged(0.27)
    r = messages.student_refusal(err.name, err.reason, STEEL.replace(D=0.01))
    text = r.markdown()
    assert text.startswith("**Not shown: the motion.**") and "D = 0.01 m" in text
    assert "P G q" not in text and "axial_softening" not in text                     # the author's words gone
    assert "larger D" in r.todo and "Eqs." in text
    assert "http://host:8000/doc/conventions.md" in r.markdown("http://host:8000")


def test_the_manoeuvre_beyond_a_tenth_of_L_is_refused_with_its_numbers():
    """Cables off, the paper's manoeuvre bends the steel link 0.37 m (61 % of L): beyond the small-deflection
    model, refused (the simulator's own run gives the number)."""
    from cablelink.server import sim_adapter
    rig = STEEL.replace(cables=False)
    run = sim_adapter.simulate(rig, scenario="tang2021-steel", zeta=0.02, fs=100.0, duration=6.0, frame_fps=30.0)
    peak = clock.run_peak_deflection(run)
    assert peak > 0.1 * rig.L
    text = messages.deflection_refusal(peak, rig.L, "manoeuvre").markdown()
    assert f"{1e3 * peak:.0f} mm" in text and f"{100 * peak / rig.L:.0f} %" in text and "10 %" in text
    with_cables = sim_adapter.simulate(STEEL, scenario="tang2021-steel", zeta=0.02, fs=100.0, duration=6.0,
                                       frame_fps=30.0)
    assert clock.run_peak_deflection(with_cables) < 0.1 * STEEL.L                   # the paper's rig is drawn


def test_a_typed_value_beyond_a_slider_grows_its_range_or_is_refused_with_the_range():
    grown = messages.range_for("k [N/m]", 1e6, 0.0, 20000.0, messages.ALLOWED["w_k"])
    assert grown.take and grown.hi == 1e6 and grown.lo == 0.0
    assert messages.range_for("mp [kg]", 5.0, 0.0, 0.2, messages.ALLOWED["w_mp"]).hi == 5.0
    assert messages.range_for("k [N/m]", 30000.0, 0.0, 20000.0, messages.ALLOWED["w_k"]).hi == 50000.0
    inside = messages.range_for("k [N/m]", 500.0, 0.0, 20000.0, messages.ALLOWED["w_k"])
    assert inside.take and (inside.lo, inside.hi) == (0.0, 20000.0)
    lower = messages.range_for("e [m]", -0.08, -0.05, 0.1, messages.ALLOWED["w_e"])
    assert lower.take and lower.lo == -0.1
    # what the explorer takes is the table's request range (the API's): mp 0 to 10000 kg
    refused = messages.range_for("mp [kg]", 5e4, 0.0, 0.2, messages.ALLOWED["w_mp"])
    assert not refused.take and "0 to 10000." in refused.message and "50000" in refused.message
    assert not messages.range_for("k [N/m]", math.nan, 0.0, 2e4, messages.ALLOWED["w_k"]).take
    assert [messages.nice_ceiling(x) for x in (1.0, 1.5, 3.0, 7.0, 1e6, 0.03)] == [1.0, 2.0, 5.0, 10.0, 1e6, 0.05]


# --------------------------------------------------------------------------- one clock, compare, framing

def test_one_clock_shown_to_the_time_box_and_kept_over_a_change():
    from cablelink.server.scene import figures
    assert figures.shown_time(4.0899) == 4.09
    text = figures.status_text(4.0899, 0.0, (0, 0), ("off", "off"), rate=1.0, playing=False, magnification=1,
                               refusal=None, show="manoeuvre", warning=None)
    assert text.startswith(f"t = {figures.shown_time(4.0899):.2f} s")
    assert clock.kept_time(3.2, 6.0) == 3.2 and clock.kept_time(7.0, 6.0) == 6.0 and clock.kept_time(2.0, None) == 2.0
    span = clock.mode_span(2.7242)                      # whole periods of mode 1, about 10 s
    assert abs(span * 2.7242 - round(span * 2.7242)) < 1e-9 and abs(span - 10.0) < 1 / 2.7242
    assert clock.wrapped_time(span + 0.01, span) == 0.0 and clock.wrapped_time(span, span) == span


def test_the_compared_rig_is_told_by_what_differs():
    assert objects.rig_difference(STEEL.replace(k=1000.0), STEEL.replace(k=5000.0)) == "k = 1000 N/m"
    assert objects.rig_difference(STEEL.replace(cables=False), STEEL) == "cables off"
    assert objects.rig_difference(STEEL, STEEL) == "the same rig"


def test_the_framing_follows_the_bar_the_link_and_the_payload():
    """At D = 0.3 m the bar ran off the left edge: the framed camera now keeps the whole swept outline in view."""
    base = geo.framing_key(STEEL)
    for change in (dict(D=0.3), dict(L=0.9), dict(mp=0.2)):
        rig = STEEL.replace(**change)
        assert geo.framing_key(rig) != base, change
        aspect, fov = 0.84, math.radians(60)                 # the canvas of a 1024x768 window beside the panel
        pose = geo.frame_camera(rig, "top", aspect, fov, math.pi / 2)
        pts = geo.rig_outline(rig, math.pi / 2)
        cam, look = np.asarray(pose.position), np.asarray(pose.look_at)
        forward = (look - cam) / np.linalg.norm(look - cam)
        right = np.cross(forward, [0, 0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        q = np.column_stack([pts, np.zeros(len(pts))]) - cam
        z = q @ forward
        x, y = (q @ right) / (z * math.tan(fov / 2) * aspect), (q @ up) / (z * math.tan(fov / 2))
        assert np.abs(x).max() <= 0.85 + 1e-6 and y.max() <= geo.TOP_FILL + 1e-6 and y.min() >= -0.85 - 1e-6


# --------------------------------------------------------------------------- wrong codes and roles

def test_five_wrong_codes_lock_one_browser_out_for_a_minute():
    now = [0.0]
    guard = teacher.CodeGuard(clock=lambda: now[0])
    for i in range(4):
        assert guard.failed("a") == 0.0 and guard.tries_left("a") == 4 - i
        now[0] += 100.0                                  # a slow guesser (the window is ten minutes)
    now[0] = 400.0
    assert guard.failed("a") == teacher.CODE_LOCKOUT_S == 60.0
    assert guard.locked_for("a") == 60.0 and guard.locked_for("b") == 0.0          # one browser only
    now[0] = 459.0
    assert guard.locked_for("a") == pytest.approx(1.0)
    now[0] = 460.5
    assert guard.locked_for("a") == 0.0 and guard.tries_left("a") == 5
    assert len(guard.attempts) == 5 and guard.attempts[-1].locked
    text = teacher.attempts_text(guard.attempts)
    assert "**5**" in text and "1 lockout of a minute" in text
    guard.failed("b")
    now[0] += teacher.CODE_WINDOW_S + 1                  # an old wrong code is forgotten
    assert guard.tries_left("b") == 5
    assert teacher.attempts_text([]) == ""


def test_roles_are_kept_under_a_browser_key_and_a_lead_is_never_taken_silently():
    book = teacher.RoleBook(size=2)
    book.get("t").role = "teacher"
    assert teacher.restore_lead(book.get("t"), current_teacher_present=False)
    assert not teacher.restore_lead(book.get("t"), current_teacher_present=True)
    assert not teacher.restore_lead(book.get("s"), current_teacher_present=False)
    book.get("s").role = "follower"
    book.get("x")                                           # a third browser: the oldest (the teacher) forgotten
    assert book.get("s").role == "follower"
    assert book.get("t").role is None


# --------------------------------------------------------------------------- one browser's explorer, no browser

@pytest.fixture
def explorer():
    from test_scene_logic import _explorer
    server, e = _explorer()
    yield e
    e.closed = True
    server.stop()


def _event(e, handle):
    """A control event as a browser's own change (viser gives its client; the server's own updates have None)."""
    import types
    return types.SimpleNamespace(client=object(), client_id=7, target=handle)


def test_a_followers_own_change_is_undone_to_the_teachers_value(explorer):
    e = explorer
    e.w_follow.value = True                          # following, with no teacher yet: its settings are kept
    assert e.following and e.w_k.disabled and e.w_scrub.disabled and e.w_compare.disabled
    assert not e.w_buttons.visible and e.w_buttons_locked.visible and e.w_buttons_locked.disabled
    kept = e.control_values()
    e.w_k.value = 500.0                              # the page's number box (viser sets the value, then calls back)
    e.controls.guarded(lambda _e: pytest.fail("a follower's change went through"))(_event(e, e.w_k))
    assert e.control_values() == kept and e.rig.k == kept["w_k"]
    e.w_follow.value = False                         # "explore on my own"
    assert not e.w_k.disabled and not e.w_scrub.disabled and e.w_buttons.visible and not e.w_buttons_locked.visible
    seen = []
    e.controls.guarded(seen.append)(_event(e, e.w_k))
    assert seen                                      # its own change is its own again


def test_inert_cables_compute_the_rig_without_cables_and_say_so(explorer):
    e = explorer
    e.w_k.value = 0.0
    from cablelink.solver.frequencies import natural_frequencies
    off = natural_frequencies(STEEL.replace(cables=False), 3)
    assert e.w_cables.value and not e.rig.cables                 # the box stays ticked, the rig has no cables
    np.testing.assert_allclose(natural_frequencies(e.rig, 3), off, rtol=1e-12)
    assert e.t0_note.content.startswith("**Hint:** k = 0")
    # no refusal of the cables (the flutter paragraph, issue 25): the manoeuvre is the cables-off rig's, which
    # bends the link beyond the small-deflection model and is said so, as with the cables unticked
    assert "flutter" not in e.status.content and "Not shown: the motion" not in e.status.content
    refusal = e.sim_refusal
    e.w_k.value = 3700.0
    e.w_cables.value = False
    assert e.sim_refusal == refusal


def test_a_change_while_paused_keeps_the_time_and_the_time_box_is_the_status(explorer):
    e = explorer
    with e.lock:
        e.t = 2.0
    e.controls.press("step")                                 # paused, one frame on
    from cablelink.server.scene.figures import shown_time
    t = e.t
    assert t == pytest.approx(2.0 + 1 / 30, abs=1e-9) and e.w_scrub.value == shown_time(t) == 2.03
    assert e.status.content.startswith("t = 2.03 s")
    e.w_k.value = 1000.0                              # a new rig at the same instant
    assert e.rig.k == 1000.0 and e.t == t and e.w_scrub.value == 2.03
    assert e.status.content.startswith("t = 2.03 s")


def test_compare_holds_the_previous_rig_translucent(explorer):
    e = explorer
    e.w_compare.value = True
    e.w_k.value = 1000.0
    e.w_k.value = 5000.0
    assert e.compare_run is not None and e.compare_run.result.rig.k == 1000.0
    assert e.ghost_frame.visible and e.ghost_label.text == "previous: k = 1000 N/m"
    e.w_compare.value = False
    assert not e.ghost_frame.visible


def test_the_manoeuvre_beyond_the_model_is_refused_not_drawn(explorer):
    e = explorer
    e.w_cables.value = False                          # the paper's steel link without cables: 0.37 m of tip
    assert e.run is None and e.sim_refusal.startswith("**Not shown: manoeuvre.**")
    assert "small-deflection model only holds up to 10 %" in e.sim_refusal and "Showing mode 1 instead" in e.status.content
    e.w_cables.value = True
    assert e.run is not None and e.sim_refusal is None


def test_a_typed_value_beyond_the_slider_grows_it_and_the_number_box_keeps_its_digits(explorer):
    e = explorer
    e.w_k.value = 1e6
    assert e.w_k.max == 1e6 and e.rig.k == 1e6
    e.w_mp.value = 5.0
    assert e.w_mp.max == 5.0 and e.rig.mp == 5.0
    e.w_mp.value = 5e4           # beyond what the explorer takes (the table's request range): refused with it
    assert e.rig.mp == 5.0 and e.w_mp.value == 5.0 and "0 to 10000." in e.t0_note.content
    e.w_D.value = 0.001
    assert e.rig.D == 0.001 and e.w_D.precision >= 3
