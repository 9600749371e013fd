"""Issue 25 in headless Chromium: what a class sees in the 3D explorer.

Read from the page, not from the server's own numbers: the controls' disabled state and a forced edit of a
number box (the page's DOM), the time box's value beside the status line's text, the y axis's tick texts at
their pixel positions (plotly's axis converts the pixel back to a value), the live plot's box in the viewport,
the frequency plot's data against the solver run here with the cables off, the hint's text.
"""
from __future__ import annotations

import re
import time

import pytest
from browser_support import TEACHER_CODE, Page, in_view, solver_freqs
from browser_support import open_explorer as _open_explorer

pytestmark = pytest.mark.browser

LESSON_SLIDERS = ("w_k", "w_T0", "w_mp", "w_scrub", "w_speed")


def open_explorer(servers, browser, size):
    """An explorer's page with patient timeouts: the machine these run on is shared (a load of 20 on 2 cores
    makes a page's answer take seconds)."""
    pg, e = _open_explorer(servers, browser, size)
    pg.page.set_default_timeout(120_000)
    return pg, e


def wait_until(condition, timeout=60.0, what="the condition"):
    end = time.time() + timeout
    while time.time() < end:
        if condition():
            return
        time.sleep(0.1)
    raise AssertionError(f"{what} never held")


def number_box(pg: Page, handle):
    """The number box beside a slider (the slider's row in viser's DOM)."""
    return pg.page.locator(f'[id="{handle._impl.uuid}"]').locator("xpath=..").locator(".mantine-NumberInput-input")


def type_into(pg: Page, handle, text: str):
    box = number_box(pg, handle)
    box.fill(text)
    box.press("Enter")


def time_box(pg: Page, e) -> float:
    return float(number_box(pg, e.w_scrub).input_value())


def status_time(pg: Page) -> float:
    m = re.search(r"t = (-?[0-9.]+) s", pg.text())
    assert m, pg.text()
    return float(m.group(1))


def lead(pg: Page, e, hub, code=TEACHER_CODE):
    pg.tab("Class")
    pg.page.locator(".mantine-TextInput-input:visible").first.fill(code)
    pg.page.keyboard.press("Enter")
    time.sleep(0.3)
    pg.button("lead the class")


def test_a_follower_cannot_change_any_shared_value_and_roles_survive_a_reload(servers, browser):
    hub = servers["scene"]
    a_pg, a = open_explorer(servers, browser, (1024, 768))
    b_pg, b = open_explorer(servers, browser, (1024, 768))
    pages = [a_pg, b_pg]
    try:
        wait_until(lambda: a.browser_key and b.browser_key, what="the page script's browser keys")
        assert a.browser_key != b.browser_key and re.fullmatch(r"[0-9a-f]{32}", a.browser_key)
        lead(a_pg, a, hub)
        wait_until(lambda: hub.teacher is a, what="the teacher's lead")
        a.w_k.value = 5500.0
        b_pg.tab("Class")
        b_pg.page.click(f'[id="{b.w_follow._impl.uuid}"]')
        wait_until(lambda: b.following and b.rig.k == 5500.0, what="the follower's copy of the teacher")
        b_pg.wait_text("following the teacher", timeout=60)
        b_pg.tab("Lesson")
        time.sleep(0.5)
        # every slider and its number box, the checkboxes and the dropdowns of the Lesson tab: locked in the page
        for name in LESSON_SLIDERS:
            w = getattr(b, name)
            box = number_box(b_pg, w)
            assert box.is_disabled(), f"{name}'s number box is editable while following"
            track = b_pg.page.locator(f'[id="{w._impl.uuid}"] .mantine-Slider-trackContainer')
            assert track.get_attribute("data-disabled") is not None, name
        assert b_pg.page.locator(f'[id="{b.w_cables._impl.uuid}"]').is_disabled()
        assert b_pg.page.get_by_role("button", name="step", exact=True).count() == 0      # play/pause/step gone
        assert b_pg.page.get_by_role("button", name="play, pause, step: the teacher's").is_disabled()
        # a forced edit (the box's value set and an input event sent, as a tampered page would): undone
        b_pg.page.evaluate("""(id) => {
            const box = document.getElementById(id).parentElement.querySelector('.mantine-NumberInput-input');
            box.disabled = false;
            Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(box, '500');
            box.dispatchEvent(new Event('input', {bubbles: true}));
        }""", b.w_k._impl.uuid)
        time.sleep(1.5)
        assert b.rig.k == 5500.0 and b.w_k.value == 5500.0
        assert b_pg.freq_plot() == solver_freqs(k=5500.0)
        # the follower reloads: it follows again (its key in the page's storage)
        b_pg.page.reload()
        wait_until(lambda: any(e.browser_key == b.browser_key and e.following and not e.closed
                               for e in hub.clients.values() if e is not b), 60, "the follower's role after a reload")
        b2 = next(e for e in hub.clients.values() if e.browser_key == b.browser_key and not e.closed and e is not b)
        wait_until(lambda: b2.rig.k == 5500.0, what="the teacher's rig after the reload")
        b_pg.wait_text("following the teacher", timeout=60)
        # the visible switch unlocks
        b_pg.page.get_by_role("button", name="explore on my own").click()
        wait_until(lambda: not b2.following, what="explore on my own")
        wait_until(lambda: not number_box(b_pg, b2.w_k).is_disabled(), what="the number box unlocked")
        # the teacher reloads: the lead and its settings come back with its key
        a_key = a.browser_key
        a_pg.page.reload()
        wait_until(lambda: hub.teacher is not None and hub.teacher is not a and hub.teacher.browser_key == a_key,
                   60, "the teacher's lead after a reload")
        assert hub.teacher.rig.k == 5500.0
        a_pg.wait_text("You lead the class", timeout=60)
        assert a_pg.errors == [] and b_pg.errors == [], (a_pg.errors, b_pg.errors)
    finally:
        if hub.teacher is not None:
            hub.release_teacher(hub.teacher)
        for pg in pages:
            pg.page.close()


def test_five_wrong_codes_lock_a_browser_out_and_the_teacher_sees_them(servers, browser):
    hub = servers["scene"]
    a_pg, a = open_explorer(servers, browser, (1024, 768))
    c_pg, c = open_explorer(servers, browser, (1024, 768))
    try:
        lead(a_pg, a, hub)
        wait_until(lambda: hub.teacher is a, what="the teacher's lead")
        wait_until(lambda: c.browser_key, what="the guesser's key")
        before = len(hub.code_guard.attempts)
        for i in range(5):
            lead(c_pg, c, hub, code=f"00000{i}")
            wait_until(lambda: len(hub.code_guard.attempts) == before + i + 1, what=f"wrong code {i + 1} counted")
        assert hub.code_guard.attempts[-1].locked and hub.code_guard.attempts[-1].browser == c.browser_key[:6], \
            (list(hub.code_guard.attempts), hub.code_guard._wrong, c.browser_key, a.browser_key)
        try:
            c_pg.wait_text(r"Locked out for \d+ s", timeout=60)
        except AssertionError:
            raise AssertionError(c_pg.text()) from None
        lead(c_pg, c, hub)                          # even the right code, during the lockout
        time.sleep(1.0)
        assert hub.teacher is a
        a_pg.wait_text(r"Wrong teacher codes tried: \*?\*?5|Wrong teacher codes tried: 5", timeout=60)
        assert "lockout" in a_pg.text()
    finally:
        if hub.teacher is not None:
            hub.release_teacher(hub.teacher)
        a_pg.page.close()
        c_pg.page.close()


def test_the_time_box_is_the_status_after_pause_step_and_a_change(servers, browser):
    pg, e = open_explorer(servers, browser, (1024, 768))
    try:
        pg.close_notifications()
        time.sleep(2.0)
        pg.button("pause")
        wait_until(lambda: not e.playing, what="pause")
        time.sleep(1.0)
        assert time_box(pg, e) == status_time(pg) and time_box(pg, e) > 0
        before = status_time(pg)
        pg.button("step")
        pg.button("step")
        wait_until(lambda: status_time(pg) != before, what="the step")
        time.sleep(1.0)
        assert time_box(pg, e) == status_time(pg) == pytest.approx(before + 2 / 30, abs=0.011)
        stepped = status_time(pg)
        type_into(pg, e.w_k, "1000")                # a new rig while paused: the same instant
        wait_until(lambda: e.rig.k == 1000.0, what="k = 1000")
        time.sleep(1.5)
        assert status_time(pg) == time_box(pg, e) == stepped
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_the_y_axis_tick_texts_are_the_values_they_stand_for(servers, browser):
    """Each tick text of the log axis against the value plotly's axis gives its pixel (copper, 50 g: 0.5 Hz is the
    lowest frequency, labelled "0.5" where plotly's own ticks read "5")."""
    pg, e = open_explorer(servers, browser, (1024, 768))
    try:
        e.w_material.value = "copper"
        e.w_mp.value = 0.05
        wait_until(lambda: pg.freq_plot() == solver_freqs(EI=e.rig.EI, mp=0.05), 30, "copper with 50 g")
        time.sleep(1.0)
        ticks = pg.page.evaluate("""() => {
            const gd = document.querySelector('.js-plotly-plot');
            const ax = gd._fullLayout.yaxis, top = gd.getBoundingClientRect().top;
            return Array.from(gd.querySelectorAll('.yaxislayer-above .ytick text')).map(t => {
                const r = t.getBoundingClientRect();
                return [t.textContent, ax.p2l(r.top + r.height / 2 - top - ax._offset)];
            });
        }""")
        texts = [t for t, _ in ticks]
        assert "0.5" in texts and "20" in texts and "50" in texts, texts
        for text, log_value in ticks:
            # a tick's text centre lies within a few pixels of its tick: 4 % of a value on this axis
            assert float(text) == pytest.approx(10 ** log_value, rel=0.04), (text, 10 ** log_value)
        sizes = pg.page.evaluate("() => Array.from(document.querySelectorAll('.js-plotly-plot .ytick text'))"
                                 ".map(t => parseFloat(getComputedStyle(t).fontSize))")
        assert min(sizes) >= 12
    finally:
        pg.page.close()


def test_the_live_plot_is_in_view_at_1024x768_with_the_sliders(servers, browser):
    pg, e = open_explorer(servers, browser, (1024, 768))
    try:
        pg.close_notifications()
        assert in_view(pg.page, pg.page.locator(".uplot").first), "the live tip/tension plot is below the fold"
        assert in_view(pg.page, pg.page.locator(f'[id="{e.w_k._impl.uuid}"]')), "the k slider is not in view"
        assert pg.page.evaluate("() => document.scrollingElement.scrollTop") == 0
        # f1..f3 as numbers in the Lesson tab (Table 2 of the paper, with and without cables)
        assert re.search(r"no cables 1\.045, 3\.124, 13\.11; cables 2\.724, 6\.935, 14\.38", pg.text())
    finally:
        pg.page.close()


def test_k_zero_with_cables_on_gives_the_cables_off_frequencies_and_a_hint(servers, browser):
    pg, e = open_explorer(servers, browser, (1024, 768))
    try:
        type_into(pg, e.w_k, "0")
        off = solver_freqs(cables=False)[0]
        wait_until(lambda: pg.freq_plot() is not None and pg.freq_plot()[0] == off and pg.freq_plot()[1] == off,
                   30, "the cables-off frequencies")
        pg.wait_text("k = 0: a cable without stiffness pulls nothing", timeout=60)   # the solver's hint (the API's too)
        assert "flutter" not in pg.text() and e.w_cables.value
        # typed values beyond a slider: taken (the range grows), and a fine D kept
        type_into(pg, e.w_k, "1000000")
        wait_until(lambda: e.rig.k == 1e6 and e.w_k.max >= 1e6, 30, "k = 1e6 taken")
        pg.tab("Rig")
        type_into(pg, e.w_D, "0.001")
        wait_until(lambda: e.rig.D == 0.001, 30, "D = 0.001 taken")
        pg.page.mouse.click(5, 5)                   # the box loses focus: never clamped back afterwards
        time.sleep(1.0)
        assert e.rig.k == 1e6 and e.rig.D == 0.001
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()
