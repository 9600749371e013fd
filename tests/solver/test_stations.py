"""Any number of stations (issue 22, item 3): ``Rig.stations``, each kind defined once (solver/stations.py).

References the exact solver did not compute: the independent FE model (solver/fem.py, with a node at every
station) at two meshes, its error bounded by the difference of the two (Hermite elements converge at h^4, so the
finer mesh's error is about a fifteenth of that difference); the payload of Eq. 35 (a point mass at the tip is
a payload); and the flat fields' own path (the view and the list describe one link).
"""
from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import natural_frequencies, sweep
from cablelink.solver.link_layout import layout_of
from cablelink.solver.parameters import PAPER_RIG, ParameterError, Rig
from cablelink.solver.scenario import load_scenario
from cablelink.solver.stations import STATION_KINDS, Hinge, PointMass, slider_descriptions


def assert_matches_converged_fe(rig, modes=5, n=40):
    """The exact frequencies are the limit of the FE model's: at meshes n and 2n every FE frequency is above the
    exact one by no more than the difference of the two meshes (the finer mesh's error is about 1/15 of it at
    h^4), and where that error is above the FE's roundoff (measured ~1e-9 relative at 40-80 elements) it falls
    at the rate h^4: log2 of the error ratio within 3.7..4.3 (the meshes between stations are not uniform, so
    not quite asymptotic: 3.77-3.86 measured with five stations; an exact frequency off by 1e-8 of itself would
    move the rate of the fifth mode at 80 elements by about 0.1)."""
    exact = natural_frequencies(rig, modes)
    coarse, fine = fe_frequencies(rig, modes, n), fe_frequencies(rig, modes, 2 * n)
    roundoff = 2e-9 * fine
    assert np.all(fine - exact >= -roundoff), (exact, fine)
    assert np.all(fine - exact <= np.abs(coarse - fine) + roundoff), (exact, fine, coarse)
    resolved = fine - exact > 20 * roundoff
    assert resolved.any(), "no mode above the roundoff: the mesh is too fine for a rate"
    rate = np.log2((coarse - exact)[resolved] / (fine - exact)[resolved])
    assert np.all((rate > 3.7) & (rate < 4.3)), rate


@pytest.mark.parametrize("cables", [False, True])
def test_two_point_masses_agree_with_the_fe_model(cables):
    rig = PAPER_RIG.replace(cables=cables, m_s=0.008, J_s=2e-6, s_m=0.15,
                            stations=(PointMass(0.42, m=0.005, J=1e-6),))
    assert_matches_converged_fe(rig)


@pytest.mark.parametrize("cables", [False, True])
def test_three_masses_and_two_hinges_agree_with_the_fe_model(cables):
    rig = PAPER_RIG.replace(cables=cables, m_s=0.006, s_m=0.1, k_s=25.0, s_k=0.5,
                            stations=(PointMass(0.3, m=0.004), Hinge(0.2, k=60.0), PointMass(0.55, m=0.003)))
    assert_matches_converged_fe(rig)


def test_a_point_mass_station_at_the_tip_is_a_payload():
    """Eq. 35's payload (the single-segment solver) against a station at s = L (the segmented solver)."""
    extra = 0.005
    for cables in (False, True):
        payload = natural_frequencies(PAPER_RIG.replace(cables=cables, mp=PAPER_RIG.mp + extra), 6)
        station = natural_frequencies(PAPER_RIG.replace(cables=cables, stations=(PointMass(PAPER_RIG.L, m=extra),)), 6)
        np.testing.assert_allclose(station, payload, rtol=1e-10)


def test_the_flat_fields_and_the_stations_list_are_one_link():
    flat = PAPER_RIG.replace(m_s=0.008, J_s=1e-6, s_m=0.2, k_s=15.0, s_k=0.35)
    listed = PAPER_RIG.replace(stations=(Hinge(0.35, k=15.0), PointMass(0.2, m=0.008, J=1e-6)))
    np.testing.assert_allclose(natural_frequencies(listed, 6), natural_frequencies(flat, 6), rtol=1e-12)
    assert listed.has_located_effects and not PAPER_RIG.replace(stations=(PointMass(0.2),)).has_located_effects


def test_layout_of_holds_the_flat_view_then_the_stations():
    rig = PAPER_RIG.replace(m_s=0.008, s_m=0.15, stations=(PointMass(0.42, m=0.005), Hinge(0.3, k=5.0)))
    got = [(st.s, st.mass, st.hinge) for st in layout_of(rig).stations]
    assert got == [(0.15, 0.008, math.inf), (0.3, 0.0, 5.0), (0.42, 0.005, math.inf)]


def test_a_sweep_keeps_the_stations():
    rig = PAPER_RIG.replace(stations=(PointMass(0.3, m=0.01),))
    swept = sweep(rig, "mp", [0.005, 0.02], modes=3)
    for i, mp in enumerate((0.005, 0.02)):
        np.testing.assert_allclose(swept.with_cables_hz[i], natural_frequencies(rig.replace(mp=mp), 3), rtol=1e-9)


def test_json_round_trip_and_flat_json_unchanged():
    rig = PAPER_RIG.replace(stations=(PointMass(0.42, m=0.005), Hinge(0.3)))
    d = rig.to_dict()
    assert d["stations"] == [{"kind": "point_mass", "s": 0.42, "m": 0.005, "J": 0.0},
                             {"kind": "hinge", "s": 0.3, "k": None}]
    assert Rig.from_dict(d) == rig
    assert "stations" not in PAPER_RIG.to_dict()        # the JSON of a rig without stations is today's


@pytest.mark.parametrize("stations, name, words", [
    ([{"kind": "point_mass", "s": 0.3, "m": -1.0}], "stations[1].m", ">= 0"),
    ([{"kind": "point_mass", "s": 0.7, "m": 0.01}], "stations[1].s", "within the link"),
    ([{"kind": "hinge", "s": 0.3, "k": 0.0}], "stations[1].k", "> 0"),
    ([{"kind": "hinge", "s": 0.3, "k": 1e-20}], "stations[1].k", "at least"),
    ([{"kind": "point_mass", "s": 0.1}, {"kind": "spring", "s": 0.3}], "stations[2].kind", "unknown station kind"),
    ([{"kind": "point_mass", "s": 0.3, "mass": 0.01}], "stations[1].mass", "unknown field"),
    ([{"kind": "point_mass", "m": 0.01}], "stations[1].s", "missing"),
    ([{"kind": "point_mass", "s": float("nan"), "m": 0.01}], "stations[1].s", "NaN"),
    ("point_mass", "stations", "list"),
])
def test_bad_stations_are_one_parameter_error_naming_the_field(stations, name, words):
    with pytest.raises(ParameterError) as err:
        Rig.from_dict({"stations": stations})
    assert err.value.name == name and words in err.value.reason, err.value


def test_scenario_and_manifest_read_a_stations_list(tmp_path):
    scenario = tmp_path / "two-masses.toml"
    scenario.write_text(textwrap.dedent("""
        title = "two point masses"
        [rig]
        m_s = 0.008
        s_m = 0.15
        [[rig.stations]]
        kind = "point_mass"
        s = 0.42
        m = 0.005
    """))
    rig = load_scenario(str(scenario)).rig
    assert rig.stations == (PointMass(0.42, m=0.005),) and rig.m_s == 0.008

    from cablelink.solver.records import load_manifest

    manifest = tmp_path / "m.toml"
    manifest.write_text(textwrap.dedent("""
        title = "stations in params"
        [params]
        cables = false
        EI = 0.1775
        rho = 0.164
        L = 0.6
        mp = 0.01
        Jp = 3.537e-3
        stations = [{kind = "hinge", s = 0.3, k = 12.0}]
        [[record]]
        name = "a"
        frequencies_hz = [2.0, 10.0]
    """))
    [rec] = load_manifest(manifest).records
    assert rec.rig.stations == (Hinge(0.3, k=12.0),)
    manifest.write_text(manifest.read_text().replace('kind = "hinge"', 'kind = "crack"'))
    with pytest.raises(ParameterError) as err:
        load_manifest(manifest)
    assert err.value.name.endswith("params.stations[1].kind"), err.value


def test_every_kind_describes_its_fields_and_sliders():
    for cls in STATION_KINDS.values():
        assert cls.FIELDS[0].name == "s" and all(r.unit and r.meaning for r in cls.FIELDS)
        assert {f.name for f in dataclasses.fields(cls)} == {r.name for r in cls.FIELDS}
    rows = slider_descriptions()
    assert {(r["kind"], r["field"]) for r in rows} >= {("point_mass", "m"), ("hinge", "k"), ("point_mass", "s")}


def test_the_time_simulator_takes_a_station_of_the_list_as_the_flat_point_mass():
    """A point mass in ``stations`` reaches the simulator through ``layout_of`` as the flat ``m_s, s_m`` do (whose
    run is checked against the FE time integration in tests/solver/test_simulation_stations.py): the same tip
    history to 1e-9 of its peak (round-off only), and both differ from the link without it."""
    from cablelink.solver.simulation import simulate

    listed = simulate(PAPER_RIG.replace(stations=(PointMass(0.3, m=0.01),)), duration=0.5, fs=200.0)
    flat = simulate(PAPER_RIG.replace(m_s=0.01, s_m=0.3), duration=0.5, fs=200.0)
    bare = simulate(PAPER_RIG, duration=0.5, fs=200.0)
    peak = float(np.max(np.abs(flat.tip_m)))
    assert np.max(np.abs(listed.tip_m - flat.tip_m)) < 1e-9 * peak
    assert np.max(np.abs(bare.tip_m - flat.tip_m)) > 1e-3 * peak


@pytest.mark.parametrize("spring", [40.0, 1e3, 1e5])
def test_a_spring_to_ground_raises_the_buckling_load_past_the_clamped_pinned_bound(spring):
    """The generic junction's spring (solver.link_layout.Station.spring, what a spring-to-ground kind adds):
    just below the segmented link's buckling pretension the FE stiffness (cables' spring and compression at
    that T0) is positive definite, just above it has one negative eigenvalue; the load is above the uniform
    link's (which the clamped-pinned bound of the count and the search were derived for)."""
    from cablelink.solver.buckling import buckling_pretension, buckling_pretension_layout
    from cablelink.solver.fem import assemble
    from cablelink.solver.link_layout import LinkLayout, Segment, Station

    layout = LinkLayout(segments=(Segment(PAPER_RIG.L, PAPER_RIG.EI, PAPER_RIG.rho),),
                        stations=(Station(0.35, spring=spring),))
    T0_cr, _ = buckling_pretension_layout(PAPER_RIG, layout)
    assert T0_cr > buckling_pretension(PAPER_RIG)[0]
    for factor, negatives in ((0.999, 0), (1.001, 1)):
        K = assemble(PAPER_RIG.replace(T0=factor * T0_cr), 160, layout=layout).K
        assert np.count_nonzero(np.linalg.eigvalsh(K) < 0) == negatives
    below = PAPER_RIG.replace(T0=0.99 * T0_cr)
    np.testing.assert_allclose(natural_frequencies(below, 3, layout=layout),
                               fe_frequencies(below, 3, n_elements=160, layout=layout), rtol=1e-6)


def test_a_band_over_the_whole_link_is_the_link_of_those_EI_and_rho():
    """Eq. 35's single segment of EI x 1.7 and rho x 0.6 against a band from 0 to L (segmented solver)."""
    from cablelink.solver.stations import Band

    for cables in (False, True):
        rig = PAPER_RIG.replace(cables=cables)
        scaled = natural_frequencies(rig.replace(EI=1.7 * rig.EI, rho=0.6 * rig.rho), 6)
        banded = natural_frequencies(rig.replace(stations=(Band(0.0, length=rig.L, EI_factor=1.7, rho_factor=0.6),)), 6)
        np.testing.assert_allclose(banded, scaled, rtol=1e-10)


@pytest.mark.parametrize("cables", [False, True])
def test_bands_with_a_mass_and_a_hinge_agree_with_the_fe_model(cables):
    """Two overlapping bands (a sleeve, a weakened stretch: they multiply) beside a point mass and a hinge."""
    from cablelink.solver.stations import Band

    rig = PAPER_RIG.replace(cables=cables, m_s=0.006, s_m=0.1, k_s=30.0, s_k=0.5,
                            stations=(Band(0.2, length=0.15, EI_factor=2.5, rho_factor=1.5),
                                      Band(0.3, length=0.12, EI_factor=0.4)))
    assert [round(seg.EI / rig.EI, 12) for seg in layout_of(rig).segments] == [1.0, 2.5, 1.0, 0.4, 1.0]
    assert_matches_converged_fe(rig)


def test_a_band_beyond_the_tip_is_refused_by_its_length():
    with pytest.raises(ParameterError) as err:
        Rig.from_dict({"stations": [{"kind": "band", "s": 0.5, "length": 0.2, "EI_factor": 2.0}]})
    assert err.value.name == "stations[1].length" and "beyond the link's end" in err.value.reason
