"""The time simulator on the segmented link's modes: point masses, rotary inertias, hinges (issue 22 item 3).

Checked against what the modal simulator does not compute: the FE time integration
(:func:`solver.fe_transient.fe_simulate`, Hermite elements of :mod:`solver.fem` with a node at every
station, Newmark) with the same stations, on the paper's manoeuvre (0 -> 90 deg in 1 s, then free
vibration, both cables); the FE model's rigid-body inertia; and the convergence in the modes kept.
Each case is one the stations change: the uniform link's run is far from the FE run with them.
The issue's 10 g at 0.5 L and the hinge run in the quick lane (an FE run is about 2 s at load 12 on
the 2 cores); the rotary inertia, the end stations and the band are marked slow (``make test``).
"""
from __future__ import annotations

import numpy as np
import pytest

from cablelink.solver.fe_transient import fe_simulate
from cablelink.solver.fem import assemble
from cablelink.solver.link_layout import Segment, layout_of
from cablelink.solver.parameters import Rig
from cablelink.solver.simulation import ModalModel, simulate

STEEL = Rig()
L = STEEL.L
#: the paper's manoeuvre (1 s) and 3 s of free vibration; the FE run's own step and mesh
DURATION, FS, ZETA = 4.0, 2000.0, 0.02
FE_DT, FE_ELEMENTS = 5e-4, 40
#: issue 22: the tip deflection within 1 % of its peak
TOLERANCE = 0.01

POINT_MASS = STEEL.replace(m_s=0.010, s_m=0.5 * L)                   # the 10 g at 0.5 L
POINT_MASS_INERTIA = STEEL.replace(m_s=0.010, J_s=3e-4, s_m=0.5 * L)  # its rotary inertia ~ Jp/10
HINGE = STEEL.replace(k_s=0.05, s_k=0.3 * L)                         # a loose joint at 0.3 L
#: a clamp: a band from 0.2 L to 0.4 L twice as stiff and three times as heavy, and 5 g at 0.75 L
BAND_RIG = STEEL.replace(m_s=0.005, s_m=0.75 * L)
BAND = (Segment(0.2 * L, STEEL.EI, STEEL.rho), Segment(0.2 * L, 2 * STEEL.EI, 3 * STEEL.rho),
        Segment(0.6 * L, STEEL.EI, STEEL.rho))


def fe_run(rig, **kw):
    return fe_simulate(rig, duration=DURATION, dt=FE_DT, n_elements=FE_ELEMENTS, zeta=ZETA, **kw)


def modal_run(rig, **kw):
    return simulate(rig, duration=DURATION, fs=FS, zeta=ZETA, **kw)


def relative_error(modal, fe) -> float:
    """The largest |modal - FE| over the run, as a fraction of the FE run's peak |value|."""
    return float(np.max(np.abs(modal - fe)) / np.max(np.abs(fe)))


@pytest.mark.parametrize("rig", [POINT_MASS, pytest.param(POINT_MASS_INERTIA, marks=pytest.mark.slow)],
                         ids=["10g-at-half-L", "with-rotary-inertia"])
def test_point_mass_manoeuvre_tip_within_one_percent_of_the_fe_integration(rig):
    fe = fe_run(rig)
    mo = modal_run(rig)
    assert np.allclose(mo.time_s, fe.time_s)
    peak_tip = np.max(np.abs(fe.tip_m))
    peak_T = max(fe.tension1_N.max(), fe.tension2_N.max())
    assert peak_tip > 1e-3 and peak_T > 1.0 and fe.tension1_N.max() > 1.0 and fe.tension2_N.max() > 1.0
    assert relative_error(mo.tip_m, fe.tip_m) < TOLERANCE
    assert np.max(np.abs(mo.tension1_N - fe.tension1_N)) < 2 * TOLERANCE * peak_T
    assert np.max(np.abs(mo.tension2_N - fe.tension2_N)) < 2 * TOLERANCE * peak_T
    # the mass matters: the uniform link's run is far outside the tolerance of this one's
    assert relative_error(modal_run(STEEL).tip_m, fe.tip_m) > 10 * TOLERANCE


def test_hinge_manoeuvre_tip_and_mid_link_within_one_percent_of_the_fe_integration():
    """The cables hold the tip, so the hinge shows most along the link: v(L/2, t) is compared too."""
    fe = fe_run(HINGE, keep_states=True)
    mesh = assemble(HINGE.replace(cables=False), FE_ELEMENTS)       # fe_simulate's mesh (a node at s_k)
    node = int(np.argmin(np.abs(mesh.nodes - 0.5 * L)))
    assert abs(mesh.nodes[node] - 0.5 * L) < 1e-12
    mid_fe = fe.u[:, int(np.flatnonzero(mesh.dofs == 2 * node)[0])]
    mo = modal_run(HINGE)
    mid_modal = mo.q @ mo.model.shapes(0.5 * L)[:, 0]
    assert relative_error(mo.tip_m, fe.tip_m) < TOLERANCE
    assert relative_error(mid_modal, mid_fe) < TOLERANCE
    intact = modal_run(STEEL)
    assert relative_error(intact.q @ intact.model.shapes(0.5 * L)[:, 0], mid_fe) > 1.5 * TOLERANCE


@pytest.mark.parametrize("changes", [
    dict(m_s=0.010, J_s=1e-4, s_m=L),                           # at the tip: beside the payload
    dict(m_s=0.010, J_s=1e-4, s_m=0.4 * L, k_s=0.5, s_k=0.4 * L),   # at a hinge: turns with the outboard slope
    dict(k_s=0.5, s_k=0.0),                                     # a hinge at the hub: in series with k_hub
    dict(m_s=0.010, s_m=0.5 * L, k_hub=30.0, e=0.02)], ids=["tip", "at-hinge", "hinge-at-hub", "hub-spring-offset"])
@pytest.mark.slow
def test_stations_at_the_ends_and_together_within_one_percent_of_the_fe_integration(changes):
    rig = STEEL.replace(**changes)
    fe = fe_run(rig)
    assert relative_error(modal_run(rig).tip_m, fe.tip_m) < TOLERANCE


@pytest.mark.slow
def test_a_band_of_other_ei_and_rho_with_a_point_mass_within_one_percent_of_the_fe_integration():
    """A layout given beside the rig (``layout_of(rig, segments=...)``): rho(s) in the forcing, the quadrature
    by segments, the band's own wavenumber."""
    layout = layout_of(BAND_RIG, segments=BAND)
    fe = fe_run(BAND_RIG, layout=layout)
    mo = modal_run(BAND_RIG, model=ModalModel(BAND_RIG, 8, zeta=ZETA, layout=layout))
    assert relative_error(mo.tip_m, fe.tip_m) < TOLERANCE
    assert relative_error(modal_run(BAND_RIG).tip_m, fe.tip_m) > 10 * TOLERANCE     # the band matters


def test_modal_convergence_with_a_point_mass_and_a_hinge():
    """The modes kept: the error against 14 modes falls with the modes and is below 1e-3 of the peak at 8."""
    rig = POINT_MASS_INERTIA.replace(k_s=0.5, s_k=0.25 * L)
    ref = simulate(rig, duration=3.0, modes=14, max_step=2e-3)
    err = {m: relative_error(simulate(rig, duration=3.0, modes=m, max_step=2e-3).tip_m, ref.tip_m) for m in (2, 4, 8)}
    assert err[8] < err[4] < err[2]
    assert err[8] < 1e-3


def test_modes_are_mass_normalised_with_the_stations_inertia_terms():
    """The couplings' station terms (mass, rotary inertia at the outboard slope) and the quadrature by pieces
    rebuild the identity from the segmented solver's own normalisation (a different quadrature)."""
    for rig, layout in ((POINT_MASS_INERTIA, None), (HINGE, None), (POINT_MASS_INERTIA.replace(k_s=0.5, s_k=0.5 * L), None),
                        (BAND_RIG, layout_of(BAND_RIG, segments=BAND))):
        model = ModalModel(rig, 10, layout=layout)
        assert np.max(np.abs(model.modal_mass() - np.eye(10))) < 1e-9


@pytest.mark.parametrize("rig, segments", [
    (POINT_MASS_INERTIA.replace(k_hub=50.0), None),
    (POINT_MASS_INERTIA.replace(k_hub=50.0, k_s=0.5, s_k=0.25 * L, e=0.02), None),
    (BAND_RIG.replace(k_hub=50.0), BAND)], ids=["mass", "mass-hinge-offset", "band"])
def test_rigid_inertia_is_the_fe_mass_matrix_on_the_rigid_rotation(rig, segments):
    """The torque drive's rigid inertia: r^T M r of the FE mass matrix, r the rigid rotation (deflection s,
    slope 1 on every slope DOF; a finite hub spring keeps the hub's slope DOF), exact for Hermite cubics."""
    layout = layout_of(rig, segments=segments)
    fe = assemble(rig, 12, layout=layout)
    rotation = np.ones(int(fe.dofs.max()) + 1)
    rotation[0:2 * (fe.n_elements + 1):2] = fe.nodes
    r = rotation[fe.dofs]
    assert ModalModel(rig, 4, layout=layout).rigid_inertia == pytest.approx(float(r @ fe.M @ r), rel=1e-12)



def test_a_model_with_a_band_keeps_it_when_the_cables_are_inert():
    """k = 0 without pretension: simulate() rebuilds the model without cables, with the model's own layout."""
    rig = BAND_RIG.replace(k=0.0)
    layout = layout_of(rig, segments=BAND)
    res = simulate(rig, duration=0.5, model=ModalModel(rig, 6, layout=layout))
    assert res.options["cables_inert"] and res.model.layout == layout
    plain = simulate(rig, duration=0.5)
    assert abs(res.modal_frequencies_hz[0] / plain.modal_frequencies_hz[0] - 1) > 0.01     # the band's modes
