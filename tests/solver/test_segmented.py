"""The segmented link (issue 11: located effects) against what its solver did not compute.

References: the independent FE model of solver/fem.py with the same features (a node at every
station, a hinge as a double slope node), today's single-segment solver in the closed-form limits
(a point mass at the tip is a payload, a hinge at the root is the hub's compliance, a uniform link
cut in two is the uniform link), the FE model's eigenvalue count, and theorems on the spectrum
(adding a mass or a hinge lowers every frequency and interlaces with the old ones).
"""
from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from cablelink.solver.buckling import buckling_pretension
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import analyse, natural_frequencies, natural_frequencies_many, sweep
from cablelink.solver.frequency_equation import BucklingError, groups_of
from cablelink.solver.link_layout import LinkLayout, Segment, Station, layout_of
from cablelink.solver.mode_shapes import mode_shapes
from cablelink.solver.parameters import PAPER_RIG, ParameterError, Rig
from cablelink.solver.segmented import layout_count, layout_groups

from random_rigs import random_rigs


# Stations are drawn in [0.05 L, 0.95 L] and at least 0.05 L apart: the FE model meshes each gap
# with at least one element, and an element much shorter than the others (stiffness ~ EI/h^3) rounds
# the FE's own low modes off by ~ eps EI/(h^3 k_s) (a hinge 7e-4 L from the tip: 5e-7 at every mesh,
# while the exact solver's one- and two-junction paths agree to 1e-15). Stations at 0 and L are
# checked against closed forms below.
def _station(rng, L, avoid=None):
    while True:
        s = rng.uniform(0.05, 0.95) * L
        if avoid is None or abs(s - avoid) > 0.05 * L:
            return s


LOCATED = {
    "point_mass": lambda r, g: r.replace(m_s=g.uniform(0.1, 1.0) * r.rho * r.L,
                                         J_s=float(g.choice([0.0, g.uniform(0, 1e-4)])), s_m=_station(g, r.L)),
    "hinge": lambda r, g: r.replace(k_s=g.uniform(0.3, 100.0) * r.EI / r.L, s_k=_station(g, r.L)),
}


def _mass_and_hinge(r, g):
    r = LOCATED["point_mass"](r, g)
    return r.replace(k_s=g.uniform(0.3, 100.0) * r.EI / r.L, s_k=_station(g, r.L, avoid=r.s_m))


LOCATED["mass_and_hinge"] = _mass_and_hinge
LOCATED["with_hub_and_offset"] = lambda r, g: _mass_and_hinge(
    r.replace(k_hub=g.uniform(0.5, 50.0) * r.EI / r.L, e=g.uniform(-0.05, 0.1)), g)
LOCATED["mass_with_pretension"] = lambda r, g: LOCATED["point_mass"](
    r.replace(T0=g.uniform(0.05, 0.8) * buckling_pretension(r)[0]), g)


@pytest.mark.parametrize("effect", list(LOCATED))
@pytest.mark.parametrize("cables", [False, True])
def test_segmented_solver_agrees_with_fe_to_1e_7(effect, cables):
    # 160 elements, as the single-segment test: over 120 rigs of this generator (all five effects,
    # with and without cables) the FE was within 1e-8 of the exact solver except when a station fell
    # within 1e-3 L of another or of the tip (see _station).
    for rig, rng in random_rigs(zlib.crc32(effect.encode()) % 1000 + cables + 101, 3):
        rig = LOCATED[effect](rig, rng).replace(cables=cables)
        exact = natural_frequencies(rig, 5)
        fe = fe_frequencies(rig, 5, n_elements=160)
        np.testing.assert_allclose(exact, fe, rtol=1e-7, err_msg=str(rig))


def test_general_layout_agrees_with_fe():
    """A band of a third of the stiffness and twice the density (a crack band), a hinge in a
    stiffer, lighter first segment, a mass."""
    rig = PAPER_RIG.replace(m_s=0.01, J_s=2e-5, s_m=0.45, k_s=30.0, s_k=0.1)
    segments = [Segment(0.2, 1.4 * rig.EI, 0.8 * rig.rho), Segment(0.05, rig.EI / 3, 2 * rig.rho),
                Segment(0.35, rig.EI, rig.rho)]
    layout = layout_of(rig, segments=segments)
    for cables in (False, True):
        r = rig.replace(cables=cables)
        np.testing.assert_allclose(natural_frequencies(r, 8, layout=layout),
                                   fe_frequencies(r, 8, n_elements=240, layout=layout), rtol=1e-7)


def test_fe_converges_at_h4_with_a_mass_and_a_hinge():
    rig = PAPER_RIG.replace(m_s=0.02, J_s=1e-5, s_m=0.25, k_s=40.0, s_k=0.4, k_hub=30.0, e=0.02)
    exact = natural_frequencies(rig, 3)
    ns = np.array([12, 24, 48])
    err = np.array([np.abs(fe_frequencies(rig, 3, n) - exact) / exact for n in ns])
    rates = np.log2(err[:-1] / err[1:])
    assert np.all((rates > 3.8) & (rates < 4.2)), rates


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize("e", [0.0, 0.03])
def test_point_mass_at_the_tip_is_todays_payload(e):
    """At s = L a point mass is rigidly part of the payload: one rigid body of mass mp + m_s, centre
    at mp e/(mp + m_s) beyond the tip, inertia about its centre Jp + J_s + mp e^2 - (mp + m_s) e_c^2."""
    for cables in (False, True):
        rig = PAPER_RIG.replace(e=e, cables=cables)
        m, J = 0.007, 3e-5
        located = natural_frequencies(rig.replace(m_s=m, J_s=J, s_m=rig.L), 8)
        mt = rig.mp + m
        ec = rig.mp * e / mt
        payload = natural_frequencies(rig.replace(mp=mt, e=ec, Jp=rig.Jp + J + rig.mp * e**2 - mt * ec**2), 8)
        np.testing.assert_allclose(located, payload, rtol=1e-11)


def test_hinge_at_the_root_is_todays_hub_compliance():
    for cables in (False, True):
        rig = PAPER_RIG.replace(cables=cables)
        np.testing.assert_allclose(natural_frequencies(rig.replace(k_s=25.0, s_k=0.0), 8),
                                   natural_frequencies(rig.replace(k_hub=25.0), 8), rtol=1e-11)
        # in series with a compliant hub: 1/k = 1/k_hub + 1/k_s
        np.testing.assert_allclose(natural_frequencies(rig.replace(k_hub=60.0, k_s=40.0, s_k=0.0), 8),
                                   natural_frequencies(rig.replace(k_hub=24.0), 8), rtol=1e-11)


def test_stiff_hinge_tends_to_the_intact_link_at_rate_one_over_k():
    rig = PAPER_RIG.replace(s_k=0.21)
    intact = natural_frequencies(rig, 5)
    ks = rig.EI / rig.L * np.array([1e4, 2e4, 4e4])
    shifts = np.array([intact - natural_frequencies(rig.replace(k_s=k), 5) for k in ks])
    assert np.all(shifts > 0)                           # a hinge always softens
    np.testing.assert_allclose(shifts[:-1] / shifts[1:], 2.0, rtol=2e-3)   # first order in 1/k_s
    np.testing.assert_allclose(natural_frequencies(rig.replace(k_s=1e12 * rig.EI / rig.L), 5), intact, rtol=1e-10)


def test_point_mass_at_the_clamped_root_changes_nothing():
    base = natural_frequencies(PAPER_RIG, 8)
    np.testing.assert_allclose(natural_frequencies(PAPER_RIG.replace(m_s=0.05, J_s=1e-3, s_m=0.0), 8), base,
                               rtol=1e-12)
    hub = PAPER_RIG.replace(k_hub=20.0)        # a compliant hub: the translation still does not move
    np.testing.assert_allclose(natural_frequencies(hub.replace(m_s=0.05, s_m=0.0), 8), natural_frequencies(hub, 8),
                               rtol=1e-12)


def test_point_mass_tends_to_zero_at_rate_m():
    rig = PAPER_RIG.replace(s_m=0.37)
    base = natural_frequencies(rig, 5)
    shifts = np.array([base - natural_frequencies(rig.replace(m_s=m), 5) for m in (1e-6, 2e-6)])
    assert np.all(shifts > 0)
    np.testing.assert_allclose(shifts[0] / shifts[1], 0.5, rtol=1e-3)


@pytest.mark.parametrize("cut", [0.13, 0.3, 0.55])
def test_uniform_link_cut_into_segments_is_the_uniform_link(cut):
    """Two and three equal segments (the one-junction formula and the global matrix), 60 modes."""
    for rig in (PAPER_RIG, PAPER_RIG.replace(k_hub=8.0, e=0.02, T0=1.0)):
        base = natural_frequencies(rig, 60)
        L = rig.L
        two = LinkLayout(segments=(Segment(cut * L, rig.EI, rig.rho), Segment((1 - cut) * L, rig.EI, rig.rho)))
        three = LinkLayout(segments=(Segment(cut * L / 2, rig.EI, rig.rho), Segment(cut * L / 2, rig.EI, rig.rho),
                                     Segment((1 - cut) * L, rig.EI, rig.rho)))
        np.testing.assert_allclose(natural_frequencies(rig, 60, layout=two), base, rtol=1e-11)
        np.testing.assert_allclose(natural_frequencies(rig, 60, layout=three), base, rtol=1e-11)


def test_one_junction_formula_equals_the_global_matrix_to_the_mode_limit():
    """The rank-one one-junction determinant (no exp(g h) formed) against the LAPACK determinant of
    the global matrix (the same station with a featureless boundary added: two junctions), 200 modes."""
    for rig in (PAPER_RIG.replace(m_s=0.01, J_s=1e-5, s_m=0.31), PAPER_RIG.replace(k_s=15.0, s_k=0.44, cables=False)):
        one = natural_frequencies(rig, 200)
        layout = layout_of(rig, segments=[Segment(0.1, rig.EI, rig.rho), Segment(rig.L - 0.1, rig.EI, rig.rho)])
        two = natural_frequencies(rig, 200, layout=layout)
        np.testing.assert_allclose(one, two, rtol=1e-10)
        assert np.all(np.diff(one) > 0)


# ---------------------------------------------------------------- counting


def test_wittrick_williams_count_across_junctions_matches_fe_count():
    rng = np.random.default_rng(5)
    rig = PAPER_RIG.replace(m_s=0.015, J_s=2e-5, s_m=0.42, k_s=20.0, s_k=0.18, k_hub=40.0, e=0.03)
    segments = [Segment(0.25, 1.2 * rig.EI, rig.rho), Segment(0.06, rig.EI / 2.5, 1.5 * rig.rho),
                Segment(0.29, 1.3 * rig.EI, rig.rho)]
    layout = layout_of(rig, segments=segments)
    fe = fe_frequencies(rig, 14, n_elements=200, layout=layout)
    lam_fe = np.sqrt(2 * np.pi * fe / groups_of(rig).omega_scale[0])
    [(_, LG)] = layout_groups([rig], [layout])
    probes = np.sort(rng.uniform(0.2, lam_fe[-1] * 0.99, 40))
    counts = np.array([layout_count(p, LG)[0] for p in probes])
    assert np.array_equal(counts, np.searchsorted(lam_fe, probes))
    # the vectorised count (many points at once) is the same count
    many = layout_count(probes, LG.take(np.zeros(probes.size, int)))
    assert np.array_equal(many, counts)


# ---------------------------------------------------------------- sweeps and many rigs


@pytest.mark.parametrize("param, values", [
    ("s_m", np.linspace(0.0, 0.6, 9)), ("m_s", [0.0, 0.002, 0.01, 0.05]),
    ("k_s", [0.5, 5.0, 50.0, 500.0]), ("s_k", np.linspace(0.0, 0.6, 7)),
])
def test_sweep_over_located_parameters_equals_single_configurations(param, values):
    rig = PAPER_RIG.replace(m_s=0.007, s_m=0.3, k_s=math.inf) if param in ("s_m", "m_s") else \
        PAPER_RIG.replace(k_s=30.0, s_k=0.2)
    answer = sweep(rig, param, values, 4)
    for cables, table in ((False, answer.without_cables_hz), (True, answer.with_cables_hz)):
        single = np.array([natural_frequencies(rig.replace(**{param: float(v)}), 4, cables=cables) for v in values])
        np.testing.assert_allclose(np.array(table), single, rtol=1e-12)


def test_natural_frequencies_many_mixes_plain_and_located_rigs():
    rigs = [PAPER_RIG, PAPER_RIG.replace(m_s=0.01, s_m=0.2), PAPER_RIG.replace(k_s=10.0, s_k=0.5),
            PAPER_RIG.replace(m_s=0.01, s_m=0.2, k_s=10.0, s_k=0.5, cables=False), PAPER_RIG.replace(m_s=0.02, s_m=0.6)]
    many = natural_frequencies_many(rigs, 5)
    single = np.array([natural_frequencies(r, 5) for r in rigs])
    np.testing.assert_allclose(many, single, rtol=1e-12)
    assert np.array_equal(many[0], natural_frequencies_many([PAPER_RIG], 5)[0])


def test_rig_without_located_effects_keeps_the_fast_path_bit_identical():
    from cablelink.solver.frequency_equation import eigenvalues_scalar, scalar_groups
    for rig in (PAPER_RIG, PAPER_RIG.replace(k_hub=9.0, e=0.01, T0=1.0, s_m=0.3, s_k=0.2)):
        *groups, omega_scale = scalar_groups(rig)
        direct = np.array([lam * lam * omega_scale / (2 * math.pi) for lam in eigenvalues_scalar(*groups, 5)])
        assert np.array_equal(natural_frequencies(rig, 5), direct)


# ---------------------------------------------------------------- pretension


def test_point_mass_with_pretension_keeps_the_uniform_buckling_load():
    rig = PAPER_RIG.replace(m_s=0.02, s_m=0.3)
    T0_cr, _ = buckling_pretension(rig)
    assert T0_cr == buckling_pretension(PAPER_RIG)[0]      # masses do not enter the static problem
    with pytest.raises(BucklingError) as err:
        natural_frequencies(rig.replace(T0=1.01 * T0_cr), 3)
    assert err.value.name == "T0"
    loaded = rig.replace(T0=0.6 * T0_cr)
    np.testing.assert_allclose(natural_frequencies(loaded, 5), fe_frequencies(loaded, 5, 160), rtol=1e-7)


def test_buckling_pretension_of_a_hinged_link_against_the_fe_static_stiffness():
    """Just below the segmented link's T0_cr the FE stiffness (cables' spring and compression at that
    T0) is positive definite, just above it has one negative eigenvalue; a hinge at the root is the
    hub compliance's buckling load; a stiff hinge tends to the intact link's."""
    from cablelink.solver.buckling import buckling_pretension_layout
    from cablelink.solver.fem import assemble
    rig = PAPER_RIG.replace(k_s=5.0, s_k=0.2)
    T0_cr, P_cr = analyse(rig, 3).buckling_T0_N, analyse(rig, 3).buckling_load_N
    assert T0_cr < buckling_pretension(PAPER_RIG)[0]        # a hinge softens the static problem too
    for factor, negatives in ((0.999, 0), (1.001, 1)):
        K = assemble(rig.replace(T0=factor * T0_cr), 160).K
        assert np.count_nonzero(np.linalg.eigvalsh(K) < 0) == negatives
    assert buckling_pretension_layout(PAPER_RIG.replace(k_s=7.0, s_k=0.0))[0] == pytest.approx(
        buckling_pretension(PAPER_RIG.replace(k_hub=7.0))[0], rel=1e-12)
    assert buckling_pretension_layout(PAPER_RIG.replace(k_s=1e12, s_k=0.3))[0] == pytest.approx(
        buckling_pretension(PAPER_RIG)[0], rel=1e-9)
    assert P_cr == pytest.approx(2 * T0_cr * rig.L / math.hypot(rig.D, rig.L), rel=1e-14)


def test_hinge_with_pretension_agrees_with_fe_and_refuses_past_buckling():
    rig = PAPER_RIG.replace(k_s=12.0, s_k=0.35, m_s=0.01, s_m=0.2)
    T0_cr = analyse(rig, 3).buckling_T0_N
    loaded = rig.replace(T0=0.6 * T0_cr)
    np.testing.assert_allclose(natural_frequencies(loaded, 5), fe_frequencies(loaded, 5, 160), rtol=1e-7)
    with pytest.raises(BucklingError) as err:
        natural_frequencies(rig.replace(T0=1.001 * T0_cr), 3)
    assert err.value.name == "T0"
    with pytest.raises(BucklingError) as err:                # the sweep names its parameter
        sweep(rig, "T0", [0.0, 0.5 * T0_cr, 1.2 * T0_cr], 3)
    assert err.value.name == "T0"


def test_explicit_layout_with_pretension_is_checked_against_its_own_buckling_load():
    rig = PAPER_RIG.replace(T0=4.0)                           # below the uniform link's 5.005 N
    soft = LinkLayout(segments=(Segment(0.3, rig.EI, rig.rho), Segment(0.3, rig.EI / 3, rig.rho)))
    with pytest.raises(BucklingError):
        natural_frequencies(rig, 3, layout=soft)
    stiff = LinkLayout(segments=(Segment(0.3, 1.5 * rig.EI, rig.rho), Segment(0.3, 1.5 * rig.EI, rig.rho)))
    np.testing.assert_allclose(natural_frequencies(rig, 5, layout=stiff),
                               fe_frequencies(rig, 5, 160, layout=stiff), rtol=1e-7)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("field, value, words", [
    ("s_m", 0.7, "within the link"), ("s_m", -0.01, "within the link"), ("s_k", 0.61, "within the link"),
    ("m_s", -0.001, ">= 0"), ("J_s", -1e-6, ">= 0"), ("k_s", -5.0, "> 0"), ("k_s", 0.0, "> 0"),
    ("m_s", float("nan"), "NaN"), ("s_m", float("inf"), "finite"),
])
def test_bad_located_input_is_one_clear_parameter_error(field, value, words):
    with pytest.raises(ParameterError) as err:
        PAPER_RIG.replace(**{field: value})
    assert err.value.name == field and words in err.value.reason


def test_station_outside_the_link_message_of_the_interface():
    with pytest.raises(ParameterError) as err:
        PAPER_RIG.replace(s_m=0.7)
    assert str(err.value) == "s_m: must be within the link, 0 <= s_m <= L = 0.6 m, got 0.7"


def test_layout_station_outside_the_link_is_refused():
    with pytest.raises(ParameterError) as err:
        LinkLayout(segments=(Segment(0.6, 0.1775, 0.164),), stations=(Station(0.8, mass=0.01),))
    assert err.value.name == "station.s"


def test_k_s_none_round_trips_as_the_intact_link():
    rig = PAPER_RIG.replace(m_s=0.003, s_m=0.2)
    d = rig.to_dict()
    assert d["k_s"] is None and d["m_s"] == 0.003
    assert Rig.from_dict(d) == rig
    assert Rig.from_dict({"k_s": 12.0, "s_k": 0.1}).to_dict()["k_s"] == 12.0


# ---------------------------------------------------------------- mode shapes


@pytest.mark.parametrize("located", [
    dict(m_s=0.02, J_s=1e-4, s_m=0.3), dict(k_s=20.0, s_k=0.2),
    dict(k_s=20.0, s_k=0.2, m_s=0.01, J_s=2e-5, s_m=0.45, k_hub=40.0, e=0.02),
    dict(m_s=0.01, J_s=1e-4, s_m=0.6, k_s=10.0, s_k=0.6),          # hinge and mass at the tip
])
def test_mode_shapes_of_the_segmented_link_are_the_fe_eigenvectors(located):
    """Mass-normalised (the point mass's and the payload's shares included) against the FE
    eigenvectors normalised by the FE mass matrix, at every node."""
    from scipy.linalg import eigh

    from cablelink.solver.fem import assemble
    rig = PAPER_RIG.replace(**located)
    shapes = mode_shapes(rig, 5)
    np.testing.assert_allclose(shapes.frequencies_hz, natural_frequencies(rig, 5), rtol=1e-14)
    model = assemble(rig, 200)
    mu, phi = eigh(model.M, model.K)
    phi = phi[:, np.argsort(mu)[::-1][:5]]
    phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, model.M @ phi))
    rows = [i for i, d in enumerate(model.dofs) if d % 2 == 0 and d < 2 * (model.n_elements + 1)]
    fe = phi[rows].T
    exact = shapes(model.nodes[model.dofs[rows] // 2])
    fe *= np.sign(np.sum(fe * exact, axis=1))[:, None]
    err = np.max(np.abs(fe - exact), axis=1) / np.max(np.abs(exact), axis=1)
    assert np.all(err < 1e-6), err


def test_mode_shape_slope_jumps_by_the_hinge_moment():
    """psi'(s+) - psi'(s-) = EI psi''(s)/k_s at a hinge; the deflection is continuous."""
    rig = PAPER_RIG.replace(k_s=15.0, s_k=0.25)
    shapes = mode_shapes(rig, 4)
    d = 1e-9
    jump = shapes(rig.s_k + d, 1)[:, 0] - shapes(rig.s_k - d, 1)[:, 0]
    moment = rig.EI * shapes(rig.s_k - d, 2)[:, 0]
    np.testing.assert_allclose(jump, moment / rig.k_s, rtol=1e-6)
    np.testing.assert_allclose(shapes(rig.s_k + d)[:, 0], shapes(rig.s_k - d)[:, 0], rtol=1e-6)


# ---------------------------------------------------------------- properties (theorems)


stations = st.floats(0.02, 0.98)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frac=stations, mass=st.floats(1e-4, 0.2), cables=st.booleans())
def test_a_point_mass_lowers_every_frequency_and_interlaces(frac, mass, cables):
    """Rayleigh: adding a point mass (rank one in the mass operator) lowers each frequency but not
    below the next lower one of the link without it: f_(n-1) <= f_n(mass) <= f_n."""
    rig = PAPER_RIG.replace(cables=cables)
    base = natural_frequencies(rig, 6)
    heavy = natural_frequencies(rig.replace(m_s=mass, s_m=frac * rig.L), 6)
    assume(np.all(np.abs(heavy / base - 1) > 1e-9))      # a station at a node of a mode leaves it unchanged
    assert np.all(heavy < base)
    assert np.all(heavy[1:] > base[:-1])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frac=stations, stiffness=st.floats(0.1, 1e3), cables=st.booleans())
def test_a_hinge_lowers_every_frequency_and_interlaces(frac, stiffness, cables):
    """A hinge is a rank-one loss of stiffness: f_(n-1) <= f_n(hinge) <= f_n."""
    rig = PAPER_RIG.replace(cables=cables)
    base = natural_frequencies(rig, 6)
    soft = natural_frequencies(rig.replace(k_s=stiffness, s_k=frac * rig.L), 6)
    assume(np.all(np.abs(soft / base - 1) > 1e-9))       # a hinge at a zero of a mode's curvature
    assert np.all(soft < base)
    assert np.all(soft[1:] > base[:-1])


def test_layout_of_one_stiffer_lighter_segment_is_the_rig_with_those_values():
    """omega scales as sqrt(EI/rho): a layout of one segment 4 EI, rho/2 against Rig(EI=4 EI, rho=rho/2)
    (its roots lie above the reference link's bound: the bound must scale with the segments)."""
    rig = PAPER_RIG.replace(k_hub=30.0)
    layout = LinkLayout(segments=(Segment(rig.L, 4 * rig.EI, rig.rho / 2),))
    np.testing.assert_allclose(natural_frequencies(rig, 10, layout=layout),
                               natural_frequencies(rig.replace(EI=4 * rig.EI, rho=rig.rho / 2), 10), rtol=1e-11)


def test_fe_model_refuses_stations_too_close_to_mesh():
    with pytest.raises(ParameterError) as err:
        fe_frequencies(PAPER_RIG.replace(m_s=0.01, s_m=PAPER_RIG.L - 1e-6), 5, 100)
    assert err.value.name == "layout" and "closer than" in err.value.reason
    # at one point (a mass on the hinge) is one node: accepted
    fe_frequencies(PAPER_RIG.replace(m_s=0.01, s_m=0.3, k_s=10.0, s_k=0.3), 5, 100)


@pytest.mark.parametrize("gap", [1e-9, 1e-6, 1e-4, 1e-3])
def test_station_next_to_an_end_or_another_station_is_continuous(gap):
    """A piece shorter than the count's sub-element limit (rigid in the count only) keeps the roots
    continuous: a mass gap L from the tip and a mass gap L beside a hinge tend to the coincident
    stations at rate gap (first order in the station's position)."""
    L = PAPER_RIG.L
    at_tip = natural_frequencies(PAPER_RIG.replace(m_s=0.01, J_s=1e-5, s_m=L), 6)
    near = natural_frequencies(PAPER_RIG.replace(m_s=0.01, J_s=1e-5, s_m=L * (1 - gap)), 6)
    np.testing.assert_allclose(near, at_tip, rtol=2 * gap)
    joint = PAPER_RIG.replace(m_s=0.01, s_m=0.3, k_s=8.0, s_k=0.3)
    np.testing.assert_allclose(natural_frequencies(joint.replace(s_m=0.3 + gap * L), 6),
                               natural_frequencies(joint, 6), rtol=2 * gap)
