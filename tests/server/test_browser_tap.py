"""The explorer's tap view (issue 21 item 4) in Debian's Chromium: the page's "tap the rig" button rings the link,
and its backbone (frequency against amplitude, a point a cycle) appears in the page as the ringing decays
through the cables' slack transition.

What the page shows is compared with what the explorer did not compute: the equivalent-linearised cables'
frequency at the page's own amplitudes (solver/cable_averaging.py: harmonic balance and the exact frequency
solver) and the frequency solver's linear frequency once both cables stay taut. The test waits on states
(the explorer's recompute idle, the page's note naming the cycles), never on a clock.
"""
from __future__ import annotations

import re

import pytest
from browser_support import BUDGET_S, open_explorer, shot, wait_until

pytestmark = pytest.mark.browser

#: the page's note once the decay has crossed the slack amplitude: the first cycle (a cable slack each half
#: cycle) and the latest one (both taut)
CROSSED = re.compile(r"first cycle: ([0-9.]+) Hz at ([0-9.]+) mm \(a cable slack each half cycle\) · "
                     r"cycle (\d+): ([0-9.]+) Hz at ([0-9.]+) mm \(both cables taut\) · slack amplitude ([0-9.]+) mm")


def test_tap_rings_the_link_and_draws_its_backbone_through_the_slack_transition(servers, browser):
    from cablelink.solver.cable_averaging import amplitude_frequencies, slack_amplitude
    from cablelink.solver.frequencies import analyse

    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        # the lesson's rig: T0 = 0.5 N (the slack amplitude 0.82 mm), light damping, a 2 mm ring, played fast.
        # Set on the explorer's own controls, each waited for (its callback recomputes)
        for name, value in (("w_T0", 0.5), ("w_zeta", 0.01), ("w_amp", 2.0), ("w_speed", 2.0)):
            getattr(e, name).value = value
        wait_until("the explorer's rig at T0 = 0.5 N, zeta 0.01, its recompute idle",
                   lambda: (e.rig.T0, float(e.w_zeta.value), e._recomputing), lambda s: s == (0.5, 0.01, False))
        pg.page.get_by_text("tap the rig (backbone)", exact=True).click()     # the Lesson tab's folder, closed
        pg.button("tap the rig")
        wait_until("the tapped run's backbone (the free vibration of this rig)",
                   lambda: (e.run_show, e.tap.points is not None, e.tap.taps),
                   lambda s: s == ("free vibration", True, 1))
        assert e.run.result.rig.T0 == 0.5 and e.playing
        text = wait_until("the page's backbone note past the slack transition (both cables taut)", pg.text,
                          lambda t: CROSSED.search(t), 2 * BUDGET_S, every=0.2)
        m = CROSSED.search(text)
        f_first, A_first, n, f_now, A_now, slack_mm = (float(g) for g in m.groups())
        rig = e.run.result.rig
        assert slack_mm == pytest.approx(1e3 * slack_amplitude(rig), abs=0.006)
        assert A_first > 1e3 * slack_amplitude(rig) > A_now
        # the cycles' frequencies (the simulator, read cycle by cycle) are the averaged cables' at their amplitudes
        for f, A in ((f_first, A_first), (f_now, A_now)):
            assert f == pytest.approx(amplitude_frequencies(rig, [1e-3 * A], modes=1)[0], rel=0.01)
        linear = analyse(rig, 1).to_json()["with_cables_hz"][0]
        assert f_now == pytest.approx(linear, rel=0.003)             # both taut: the linear rig's frequency
        assert f_first < 0.97 * linear                               # a cable slack each half cycle: softer
        # the figure in the page: the model's curve and the n cycles drawn so far (plotly's data)
        fig = wait_until("the backbone figure in the page with the cycles seen",
                         lambda: [p for p in pg.plots() if len(p) == 2 and len(p[0]) == 24 and len(p[1]) >= n],
                         every=0.2)
        cycles = [float(v) for v in fig[0][1]]
        assert cycles[0] == pytest.approx(f_first, abs=6e-4) and max(cycles) > min(cycles) + 0.03 * linear
        # the README's picture: paused at the last cycle, the panel scrolled to the backbone figure
        pg.button("pause")
        wait_until("the explorer paused by the page's button", lambda: e.playing, lambda playing: not playing)
        with e.lock:
            e.t = float(e.tap.points["t_s"][-1])
        e.draw(e.t, force_status=True)
        pg.wait_drawn(e)
        pg.page.evaluate("() => Array.from(document.querySelectorAll('.js-plotly-plot')).filter(d => d.layout && "
                         "String(d.layout.title && d.layout.title.text).startsWith('tap'))[0].scrollIntoView("
                         "{block: 'end'})")
        shot(pg.page, "tap.png")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()
