"""The explorer's further stations (issue 22 item 3 in the explorer), without a browser.

A real explorer (its handles driven from Python): a second point mass added beside the first, its
frequencies against the independent FE model (solver/fem.py) with both masses, its marker drawn on the
drawn link; every kind's folder built from its kind's slider descriptions; removed; copied to a follower.
"""
from __future__ import annotations

import re

import numpy as np
import pytest
from waiting import wait_until

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.stations import STATION_KINDS, PointMass, slider_descriptions


def settled(e, what, predicate):
    """Until the explorer's rig satisfies ``predicate`` and its recompute is idle."""
    return wait_until(what, lambda: (predicate(e.rig), e._recomputing), lambda s: s == (True, False))


def shown_frequencies(e) -> list[float]:
    """The Lesson tab's f1 .. f3 with the cables, as the page writes them (4 significant digits)."""
    m = re.search(r"\*\*cables ([0-9., ]+)\*\*", e.lesson_freq_md.content)
    assert m, e.lesson_freq_md.content
    return [float(v) for v in m.group(1).split(", ")]


def test_a_second_point_mass_is_added_computed_against_the_fe_model_drawn_and_removed(make_explorer):
    e = make_explorer()
    L = e.base.L
    e.w_ms.value, e.w_sm.value = 8.0, 0.25 * L            # the first point mass: 8 g at 0.25 L
    e.w_point.value = True
    settled(e, "the first point mass", lambda r: r.m_s == pytest.approx(0.008))
    stations = e.controls.stations
    entry = stations.add("point_mass")
    sliders = {name: handle for name, (handle, _) in entry.sliders.items()}
    assert set(sliders) == {d["field"] for d in slider_descriptions() if d["kind"] == "point_mass"}
    sliders["J"].value = 0.0
    sliders["s"].value = 0.7 * L
    sliders["m"].value = 5.0                              # [g]: 5 g at 0.7 L
    rig = settled(e, "the second point mass", lambda r: len(r.stations) == 1 and r.stations[0].m == pytest.approx(0.005)
                  and r.stations[0].s == pytest.approx(0.7 * L)) and e.rig
    assert rig.stations == (PointMass(s=pytest.approx(0.7 * L), m=pytest.approx(0.005), J=0.0),)
    assert "stations[1]: point mass at s = 0.42 m (m = 5 g" in e.located_note.content
    # the frequencies shown: the FE model with both masses (what the explorer did not compute), within the
    # page's 4 digits and the FE mesh's own error (its change from 80 to 160 elements)
    fine, coarse = fe_frequencies(rig, 3, n_elements=160), fe_frequencies(rig, 3, n_elements=80)
    plain = fe_frequencies(rig.replace(stations=()), 3, n_elements=160)
    assert np.max(np.abs(plain - fine) / fine) > 1e-2          # the second mass matters at this resolution
    shown = np.array(shown_frequencies(e))
    tolerance = 5e-4 + np.abs(coarse - fine) / fine
    assert np.all(np.abs(shown - fine) / fine <= tolerance), (shown, fine)
    # drawn: its marker (a second green ball) sits on the drawn link where the link is at 0.7 L
    e.w_show.value = "mode 1"
    settled(e, "mode 1 shown", lambda r: e.clock.shown_mode() == 0)
    e.draw(0.1 / e.shapes.frequencies_hz[0], force_status=True)
    (st, marker), = e.objects.station_markers
    assert st.kind == "point_mass" and marker.visible
    centre = np.asarray(e.link.vertices).reshape(-1, 4, 3).mean(axis=1)
    x, y, _ = (float(v) for v in marker.position)
    assert x == pytest.approx(0.7 * L, abs=1e-12)
    assert abs(np.interp(x, centre[:, 0], centre[:, 1])) > 1e-3            # the link is bent there
    assert y == pytest.approx(np.interp(x, centre[:, 0], centre[:, 1]), abs=2e-3)
    first = np.asarray(e.mass.position, float)
    assert e.mass.visible and first[0] == pytest.approx(0.25 * L)
    # removed: the rig has no further station, its marker gone
    stations.remove(entry)
    settled(e, "the station removed", lambda r: r.stations == ())
    assert e.objects.station_markers == [] and stations.entries == []


def test_every_kind_gets_its_folder_of_sliders_from_its_rules_and_the_rig_carries_it(make_explorer):
    e = make_explorer()
    stations = e.controls.stations
    assert tuple(stations.w_station_kind.options) == tuple(STATION_KINDS)
    for kind in STATION_KINDS:
        stations.w_station_kind.value = kind
        entry = stations.add(kind)
        fields = [d["field"] for d in slider_descriptions() if d["kind"] == kind]
        assert list(entry.sliders) == fields
        for name, (handle, spec) in entry.sliders.items():
            assert (handle.min, handle.max, handle.label) == (spec.low, spec.high, spec.label)
    settled(e, "a station of every kind", lambda r: [st.kind for st in r.stations] == list(STATION_KINDS))
    assert [en.folder.label for en in stations.entries] == [f"stations[{i}]: {k.replace('_', ' ')}"
                                                            for i, k in enumerate(STATION_KINDS, start=1)]
    assert len(e.objects.station_markers) == len(STATION_KINDS)
    stations.remove(stations.entries[0])                   # the others renamed by their place in the list
    settled(e, "the first station removed", lambda r: len(r.stations) == len(STATION_KINDS) - 1)
    assert stations.entries[0].folder.label.startswith("stations[1]: ")


def test_a_follower_copies_the_teachers_stations_and_cannot_change_them(make_explorer):
    teacher, follower = make_explorer(), make_explorer()
    entry = teacher.controls.stations.add("hinge")
    entry.sliders["k"][0].value = 1.0                     # log10: 10 N m/rad
    settled(teacher, "the teacher's hinge", lambda r: len(r.stations) == 1 and r.stations[0].k == pytest.approx(10.0))
    follower.w_follow.value = True
    follower.roles.apply_controls(teacher.control_values())
    settled(follower, "the follower's copy", lambda r: r.stations == teacher.rig.stations)
    copied = follower.controls.stations.entries[0]
    assert copied.sliders["k"][0].disabled and copied.remove_button.disabled
    assert follower.controls.stations.w_add_station.disabled
    follower.w_follow.value = False                      # exploring on its own: the station's inputs unlocked
    assert not copied.sliders["k"][0].disabled and not copied.remove_button.disabled
    assert not follower.controls.stations.w_add_station.disabled
    follower.w_follow.value = True
    assert copied.sliders["k"][0].disabled and copied.remove_button.disabled
