"""Issue 22 item 3 in the page: the paper's manoeuvre with a 10 g point mass at 0.5 L simulated and animated.

The explorer's run (the simulator on the segmented link's modes) against the FE time integration with the
same mass (:func:`solver.fe_transient.fe_simulate`, what the simulator does not compute): the tip within
1 % of its peak; then the drawn link moves and the point mass's marker rides on it.
"""
from __future__ import annotations


import numpy as np
import pytest
from browser_support import open_explorer, solver_freqs
from waiting import wait_until

from cablelink.server.scene.config import RUN_DURATION_S
from cablelink.solver.fe_transient import fe_simulate
from cablelink.solver.simulation import scenario_settings
from cablelink.solver.scenario import load_scenario
from cablelink.solver.stations import PointMass

pytestmark = pytest.mark.browser


def test_manoeuvre_with_a_10_g_point_mass_at_half_the_link_is_animated(servers, browser):
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.tab("Located")
        L = e.rig.L
        e.w_ms.value = 10.0                      # [g]
        e.w_sm.value = 0.5 * L
        pg.page.click(f'[id="{e.w_point._impl.uuid}"]')
        run = wait_until("the manoeuvre's run with the point mass",
                         lambda: e.run if e.run is not None and e.rig.m_s == pytest.approx(0.010) else None)
        assert e.w_show.value == "manoeuvre" and e.sim_refusal is None
        assert e.rig.s_m == pytest.approx(0.5 * L)
        manoeuvre, _ = scenario_settings(load_scenario(e.scenario).tables)
        fe = fe_simulate(e.rig, duration=RUN_DURATION_S, dt=5e-4, n_elements=40, manoeuvre=manoeuvre,
                         zeta=float(e.w_zeta.value))
        tip = run.result.tip_m
        fe_tip = np.interp(run.result.time_s, fe.time_s, fe.tip_m)
        peak = np.max(np.abs(fe.tip_m))
        assert peak > 1e-3 and np.max(np.abs(tip - fe_tip)) < 0.01 * peak
        # animated: the drawn link moves (waited for while the clock plays and wraps: the free vibration's tail
        # barely moves it, the manoeuvre by more than its 1 mm), and the green ball sits on it wherever it is
        seen = []

        def drawn_tip_spread():
            vertices = np.asarray(e.link.vertices).reshape(-1, 4, 3)
            centre = vertices.mean(axis=1)
            ball = np.asarray(e.mass.position, float)
            assert float(ball[1]) == pytest.approx(np.interp(ball[0], centre[:, 0], centre[:, 1]), abs=5e-3)
            seen.append(centre[-1].copy())
            return float(np.ptp(np.array(seen), axis=0).max())

        wait_until("the drawn tip to move by more than 1 mm while playing", drawn_tip_spread, lambda d: d > 1e-3,
                   every=0.1)
        assert e.mass.visible
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()


def test_a_station_added_from_the_page_changes_the_frequencies_and_is_removed(servers, browser):
    """The Located tab's "add a station": a folder of the kind's sliders in the page, the plot the solver's for
    the rig with the station (the FE check of the same is tests/server/test_scene_stations.py), removed again."""
    pg, e = open_explorer(servers, browser, (1280, 720))
    try:
        pg.close_notifications()
        pg.tab("Located")
        assert e.controls.stations.w_station_kind.value == "point_mass"
        pg.button("add the station")
        wait_until("the station's folder", lambda: len(e.controls.stations.entries), lambda n: n == 1)
        pg.wait_text(r"stations\[1\]: point mass")
        entry = e.controls.stations.entries[0]
        sliders = {name: handle for name, (handle, _) in entry.sliders.items()}
        sliders["J"].value, sliders["s"].value, sliders["m"].value = 0.0, 0.42, 5.0        # 5 g at 0.42 m
        wait_until("the rig with the station", lambda: (e.rig.stations, e._recomputing),
                   lambda s: s[0] == (PointMass(s=pytest.approx(0.42), m=pytest.approx(0.005), J=0.0),) and not s[1])
        pg.wait_plot(solver_freqs(stations=[PointMass(s=float(sliders["s"].value), m=1e-3 * float(sliders["m"].value))]))
        assert len(e.objects.station_markers) == 1
        pg.wait_text(r"stations\[1\]: point mass at s = 0\.42 m \(m = 5 g")
        pg.button("remove this station")
        wait_until("the station removed", lambda: (e.rig.stations, e._recomputing), lambda s: s == ((), False))
        pg.wait_plot(solver_freqs())
        assert e.objects.station_markers == [] and "stations[1]" not in pg.text()
        assert pg.errors == [], pg.errors
    finally:
        pg.page.close()
