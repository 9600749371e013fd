"""The explorer's further stations in the page (issue 22 item 3, what the last session left), through Chromium.

Values typed into a station's number box (grown or refused with its field's rule), the first point mass's J_s
box, and a scenario change that removes the added stations with a notice. Each frequency plot is compared with
the solver's answer for the same rig built here (:func:`browser_support.solver_freqs`; the FE checks of the same
rigs are tests/server/test_scene_stations_ui.py).
"""
from __future__ import annotations

import pytest
from browser_support import open_explorer, solver_freqs
from test_browser_class import number_box, type_into
from waiting import wait_until

from cablelink.solver.stations import PointMass

pytestmark = pytest.mark.browser


def test_a_typed_station_mass_grows_its_slider_and_one_past_its_rule_is_refused_in_the_page(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        pg.tab("Located")
        pg.button("add the station")
        entry = wait_until("the station's folder", lambda: e.controls.stations.entries, lambda en: len(en) == 1)[0]
        m, s, J = (entry.sliders[name][0] for name in ("m", "s", "J"))
        type_into(pg, m, "200")                                      # [g]: beyond the slider's 49.2 g
        wait_until("the 200 g station", lambda: (e.rig.stations, e._recomputing),
                   lambda st: len(st[0]) == 1 and st[0][0].m == pytest.approx(0.2) and not st[1])
        assert m.max == 200.0
        pg.wait_plot(solver_freqs(stations=[PointMass(s=float(s.value), m=0.2, J=float(J.value))]))
        pg.wait_text(r"stations\[1\]: point mass at s = 0\.30 m \(m = 200 g")
        type_into(pg, m, "20000000")                                 # 2e7 g: past the rule's 1e4 kg
        pg.wait_text(r"stations\[1\]\.m \[g\]: 2e\+07 is outside what the explorer takes, 0 to 1e\+07\.")
        wait_until("the refused value set back in the page's box", lambda: number_box(pg, m).input_value(),
                   lambda v: float(v) == 200.0)
        assert e.rig.stations[0].m == pytest.approx(0.2)
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_the_first_point_mass_takes_its_rotary_inertia_from_the_page(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        pg.tab("Located")
        type_into(pg, e.w_Js, "0.0003")
        pg.page.click(f'[id="{e.w_point._impl.uuid}"]')
        wait_until("the point mass with J", lambda: (e.rig.J_s, e._recomputing),
                   lambda st: st[0] == pytest.approx(3e-4) and not st[1])
        pg.wait_plot(solver_freqs(m_s=1e-3 * float(e.w_ms.value), J_s=3e-4, s_m=float(e.w_sm.value)))
        assert pg.freq_plot() != solver_freqs(m_s=1e-3 * float(e.w_ms.value), s_m=float(e.w_sm.value))
        pg.wait_text(r"point mass 7\.0 g, J = 0\.0003 kg m\^2 at s = ")
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_a_scenario_change_removes_the_added_station_and_says_so_in_the_page(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        pg.tab("Located")
        pg.button("add the station")
        wait_until("the station in the rig", lambda: (e.rig.stations, e._recomputing),
                   lambda st: len(st[0]) == 1 and not st[1])
        pg.tab("Rig")
        pg.page.click(f'[id="{e.w_scenario._impl.uuid}"]')
        pg.page.get_by_role("option", name="tang2021-copper").click()
        pg.wait_plot(solver_freqs("tang2021-copper"))
        assert e.rig.stations == () and e.controls.stations.entries == []
        notice = (r"Scenario tang2021-copper: it declares no further station, so the one added \(stations\[1\] point "
                  r"mass\) was removed\. Add it again with \"add the station\"\.")
        pg.wait_text(notice)                                          # the notification, seen from any tab
        pg.tab("Located")
        assert "stations[1]: point mass" not in pg.text()
        wait_until("the notice in the Located tab", lambda: pg.text().count("it declares no further station"),
                   lambda n: n >= 1)
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()
