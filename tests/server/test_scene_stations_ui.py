"""The explorer's further stations as a teacher uses them (issue 22 item 3, what the last session left), no browser.

A real explorer driven from Python: a value typed into a further station's slider grows the slider or, beyond
what its field's rule takes (solver/stations.py ``FieldRule``: the API's request range, the link for ``s``), is
refused with that range, as the rig's own sliders do; the first point mass's rotary inertia J_s has its slider;
a scenario's stations replace the ones added, said in the Located tab and a notification. Every frequency the
page shows is compared with the independent FE model (solver/fem.py) of the same rig built here, not by the
controls.
"""
from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest
from test_scene_stations import settled, shown_frequencies

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.scenario import load_scenario, scenario_dir
from cablelink.solver.stations import Hinge, PointMass


def assert_shown_is_fe(e, rig):
    """The Lesson tab's f1..f3 (4 digits) against the FE model of ``rig`` within the page's rounding and the
    mesh's own error (its change from 80 to 160 elements)."""
    fine, coarse = fe_frequencies(rig, 3, n_elements=160), fe_frequencies(rig, 3, n_elements=80)
    shown = np.array(shown_frequencies(e))
    tolerance = 5e-4 + np.abs(coarse - fine) / fine
    assert np.all(np.abs(shown - fine) / fine <= tolerance), (shown, fine)


def same_stations(a, b) -> bool:
    """The stations ``a`` are ``b``, their numbers to 1e-12 (a logarithmic slider's log10 and back is not exact)."""
    def numbers(st):
        return {k: v for k, v in st.to_dict().items() if k != "kind"}
    return [st.kind for st in a] == [st.kind for st in b] and \
        all(numbers(x) == pytest.approx(numbers(y), rel=1e-12) for x, y in zip(a, b))


def recorded_notifications(e) -> list:
    seen: list = []
    e.client.add_notification = lambda title, body, **kw: seen.append((title, body, kw.get("color")))
    return seen


# --------------------------------------------------------------------------- 1. typed values of a station


def test_a_typed_mass_beyond_the_slider_grows_it_and_beyond_the_rule_is_refused_with_the_rules_range(make_explorer):
    e = make_explorer()
    seen = recorded_notifications(e)
    base = e.base
    entry = e.controls.stations.add("point_mass")
    m, _ = entry.sliders["m"]
    entry.sliders["s"][0].value = 0.5 * base.L
    hi = float(m.max)
    assert hi == pytest.approx(1e3 * 0.5 * base.rho * base.L, rel=1e-12)       # the rule's slider, in grams
    m.value = 200.0                                  # 200 g: beyond the slider, within the field's request range
    rig = settled(e, "the 200 g station", lambda r: len(r.stations) == 1 and r.stations[0].m == pytest.approx(0.2)) \
        and e.rig
    assert m.max == 200.0 and m.value == 200.0       # the slider grown to hold it (a round number), not clamped
    independent = base.replace(stations=(PointMass(s=0.5 * base.L, m=0.2, J=float(entry.sliders["J"][0].value)),))
    assert rig.stations == independent.stations
    assert_shown_is_fe(e, independent)
    assert np.max(np.abs(np.array(shown_frequencies(e)) - fe_frequencies(base, 3)) / fe_frequencies(base, 3)) > 0.05
    # beyond what the field takes: its request range (1e4 kg, as the API's), in grams, from the kind's rule
    r_lo, r_hi = PointMass.rule("m").request_range
    m.value = 2e3 * r_hi
    assert m.value == 200.0 and e.rig == rig         # the last value back, the rig unchanged
    note = e.controls.stations.note.content
    assert note == f"**stations[1].m [g]**: {2e3 * r_hi:g} is outside what the explorer takes, " \
                   f"{1e3 * r_lo:g} to {1e3 * r_hi:g}. Type a value in that range."
    assert seen[-1] == ("Value refused", note.replace("**", ""), "red")
    m.value = 100.0                                  # a value taken again: the refusal cleared
    settled(e, "the 100 g station", lambda r: r.stations[0].m == pytest.approx(0.1))
    assert e.controls.stations.note.content == ""


def test_a_station_beyond_the_link_is_refused_with_the_link_and_a_log_field_grows_in_decades(make_explorer):
    e = make_explorer()
    base = e.base
    stations = e.controls.stations
    entry = stations.add("hinge")
    s, _ = entry.sliders["s"]
    k, k_spec = entry.sliders["k"]
    s.value = 0.25 * base.L
    settled(e, "the hinge at 0.25 L", lambda r: r.stations and r.stations[0].s == pytest.approx(0.25 * base.L))
    s.value = 1.5 * base.L                          # within the API's 0..100 m, but not within this link
    assert s.value == pytest.approx(0.25 * base.L)
    assert stations.note.content.startswith(f"**stations[1].s [m]**: {1.5 * base.L:g} is outside what the explorer "
                                            f"takes, 0 to {base.L:g}.")
    # the hinge's stiffness is log10 [N m/rad]: beyond the slider's top, within 1e12, the slider grows
    assert k.label == "log10 k [N m/rad]" and k_spec.log
    top = float(k.max)
    k.value = top + 2.0
    want = 10.0 ** (top + 2.0)
    rig = settled(e, "the stiff hinge", lambda r: r.stations[0].k == pytest.approx(want, rel=1e-9)) and e.rig
    assert k.max >= top + 2.0 and stations.note.content == ""
    assert_shown_is_fe(e, base.replace(stations=(Hinge(s=0.25 * base.L, k=want),)))
    k.value = math.log10(Hinge.rule("k").request_range[1]) + 1.0       # 1e13 N m/rad: past the rule's 1e12
    assert k.value == pytest.approx(top + 2.0) and e.rig == rig
    assert "is outside what the explorer takes, -6 to 12." in stations.note.content
    # a band typed past the link's end: within its field's range, refused by the rig, said in the Located tab
    band = stations.add("band")
    band.sliders["s"][0].value = 0.5 * base.L
    rig = settled(e, "the band", lambda r: len(r.stations) == 2) and e.rig
    band.sliders["length"][0].value = 0.8 * base.L
    assert band.sliders["length"][0].value == pytest.approx(0.8 * base.L)      # taken by the slider ...
    assert e.rig == rig and e.located_note.content.startswith("**Not shown: stations[2].length.**")   # ... not the rig
    assert e.rig_note.content == ""


def test_the_refused_range_is_the_field_rules(make_explorer, monkeypatch):
    """A request range changed in solver/stations.py (monkeypatched) changes what a station's slider takes."""
    fields = tuple(dataclasses.replace(f, request_range=(0.0, 0.3)) if f.name == "m" else f for f in PointMass.FIELDS)
    monkeypatch.setattr(PointMass, "FIELDS", fields)
    e = make_explorer()
    entry = e.controls.stations.add("point_mass")
    m, _ = entry.sliders["m"]
    m.value = 250.0                                  # 0.25 kg: within the changed rule
    settled(e, "the 250 g station", lambda r: r.stations and r.stations[0].m == pytest.approx(0.25))
    m.value = 350.0                                  # 0.35 kg: past it
    assert m.value == 250.0 and "0 to 300." in e.controls.stations.note.content


# --------------------------------------------------------------------------- 2. the first point mass's J


def test_the_first_point_mass_has_its_rotary_inertia_slider(make_explorer):
    e = make_explorer()
    base = e.base
    assert e.w_Js.label == "J_s [kg m^2]"
    assert (e.w_Js.min, e.w_Js.max) == pytest.approx((0.0, 0.01 * base.rho * base.L**3), rel=1e-12)
    e.w_ms.value, e.w_sm.value, e.w_Js.value = 8.0, 0.3, 3e-4
    e.w_point.value = True
    rig = settled(e, "the point mass with J", lambda r: r.J_s == pytest.approx(3e-4)) and e.rig
    assert (rig.m_s, rig.s_m) == (pytest.approx(0.008), pytest.approx(0.3))
    assert "J = 0.0003 kg m^2" in e.located_note.content
    independent = base.replace(m_s=0.008, J_s=3e-4, s_m=0.3)
    assert_shown_is_fe(e, independent)
    without = fe_frequencies(base.replace(m_s=0.008, s_m=0.3), 3, n_elements=160)
    assert abs(shown_frequencies(e)[2] / without[2] - 1) > 0.05          # J matters at the page's 4 digits
    # typed beyond its slider: grown; beyond its rule (the flat view's, the point mass's J: 1e4 kg m^2), refused
    e.w_Js.value = 0.05
    settled(e, "J_s = 0.05", lambda r: r.J_s == pytest.approx(0.05))
    assert e.w_Js.max >= 0.05
    e.w_Js.value = 2 * PointMass.rule("J").request_range[1]
    assert e.rig.J_s == pytest.approx(0.05) and e.w_Js.value == pytest.approx(0.05)
    assert "**J_s [kg m^2]**: 20000 is outside what the explorer takes, 0 to 10000." in e.located_note.content
    # unticked: no point mass at all, its J included
    e.w_point.value = False
    settled(e, "no point mass", lambda r: r.m_s == 0 and r.J_s == 0)
    assert not e.mass.visible


# --------------------------------------------------------------------------- 3. a scenario's stations

WITH_STATIONS = """title = "steel with a clamp, a sensor and a crack (a test's)"
source = "tests/server/test_scene_stations_ui.py"

[rig]
EI = 0.1775
rho = 0.164
L = 0.6
mp = 0.01
Jp = 3.537e-3
D = 0.1
k = 3700.0
Jm = 1e-4
cables = true
m_s = 0.006
J_s = 1e-4
s_m = 0.2

[[rig.stations]]
kind = "point_mass"
s = 0.45
m = 0.012

[[rig.stations]]
kind = "hinge"
s = 0.3
k = 20.0
"""


@pytest.fixture
def scenarios(tmp_path, monkeypatch):
    """The shipped scenarios and ``with-stations`` (a first point mass with J and two further stations)."""
    for path in scenario_dir().glob("*.toml"):
        shutil.copy(path, tmp_path / path.name)
    (tmp_path / "with-stations.toml").write_text(WITH_STATIONS)
    monkeypatch.setenv("CABLELINK_SCENARIOS", str(tmp_path))
    return tmp_path


def test_a_scenario_brings_its_stations_and_one_without_removes_the_added_saying_so(make_explorer, scenarios):
    e = make_explorer()
    seen = recorded_notifications(e)
    stations = e.controls.stations
    assert "with-stations" in e.w_scenario.options
    stations.add("point_mass")
    stations.add("hinge")
    e.w_point.value = True
    settled(e, "two added stations", lambda r: len(r.stations) == 2)
    # a scenario that declares none: the added ones removed, and said (the Located tab, a notification)
    e.w_scenario.value = "tang2021-copper"
    rig = settled(e, "the copper rig", lambda r: r.stations == () and r.m_s == 0 and e.scenario == "tang2021-copper") \
        and e.rig
    assert stations.entries == []
    note = stations.note.content
    assert note == ("**Scenario tang2021-copper**: it declares no further station, so the 2 added (stations[1] point "
                    "mass, stations[2] hinge) were removed; it has no point mass, so its box is unticked (the sliders "
                    'keep their values). Add them again with "add the station".')
    assert seen[-1] == ("Located effects from the scenario", note.replace("**", ""), "blue")
    assert_shown_is_fe(e, load_scenario("tang2021-copper").rig)
    assert not rig.has_located_effects
    # a scenario that declares stations brings its own, the first point mass's J on its slider
    e.w_scenario.value = "with-stations"
    declared = load_scenario("with-stations").rig
    rig = settled(e, "the scenario's stations", lambda r: same_stations(r.stations, declared.stations)) and e.rig
    assert [en.kind for en in stations.entries] == ["point_mass", "hinge"]
    assert (rig.m_s, rig.J_s, rig.s_m) == (pytest.approx(0.006), pytest.approx(1e-4), pytest.approx(0.2))
    assert e.w_point.value and e.w_Js.value == pytest.approx(1e-4)
    assert stations.note.content == ("**Scenario with-stations**: it brings its own 2 further stations (stations[1] "
                                     "point mass, stations[2] hinge).")
    assert_shown_is_fe(e, declared)
    # and back to one without: its two removed, said; a scenario change that removes nothing says nothing
    e.w_scenario.value = "tang2021-steel"
    settled(e, "steel again", lambda r: r.stations == () and e.scenario == "tang2021-steel")
    assert stations.note.content.startswith("**Scenario tang2021-steel**: it declares no further station, so the 2 "
                                            "added (stations[1] point mass, stations[2] hinge) were removed; it has no "
                                            "point mass")
    count = len(seen)
    e.w_scenario.value = "tang2021-aluminium"
    settled(e, "aluminium", lambda r: e.scenario == "tang2021-aluminium")
    assert stations.note.content == "" and len(seen) == count


def test_a_scenario_with_stations_over_added_ones_says_it_replaced_them(make_explorer, scenarios):
    e = make_explorer()
    e.controls.stations.add("band")
    settled(e, "a band", lambda r: len(r.stations) == 1)
    e.w_scenario.value = "with-stations"
    settled(e, "the scenario's stations", lambda r: len(r.stations) == 2)
    assert e.controls.stations.note.content == (
        "**Scenario with-stations**: it brings its own 2 further stations (stations[1] point mass, stations[2] "
        'hinge) in place of the one added. Add it again with "add the station".')


def test_a_scenario_point_mass_of_rotary_inertia_alone_is_shown_ticked_and_read_back():
    """Pure: a scenario's first point mass with J_s and no mass (a flywheel-like clamp) ticks the point mass box,
    its J on the slider, and the controls' rig is the scenario's (scenario_settings then rig_from_values)."""
    from cablelink.server.scene import controls

    scenario = load_scenario("tang2021-steel").rig.replace(m_s=0.0, J_s=2e-4, s_m=0.35)
    wide = {name: (-1e9, 1e9) for name in controls.CLAMPED}
    values = controls.scenario_settings(scenario, wide)
    assert values["w_point"] is True and values["w_Js"] == pytest.approx(2e-4) and values["w_sm"] == 0.35
    unset = dict(w_consistent=False, w_ks=1.0, w_sk=0.2, w_khub=2.0)
    back = controls.rig_from_values(scenario, unset | values)
    assert (back.m_s, back.J_s, back.s_m) == (0.0, pytest.approx(2e-4, rel=1e-12), 0.35)
