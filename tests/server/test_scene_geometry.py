"""The explorer's pure geometry and model choices (server/scene_geometry.py), without a browser.

Checked against what that code does not compute: the paper's EI rule written out (EI = 0.1775 N m^2
x E/207 GPa), the exact solver for the FE-drawn mode shapes, a box's moment of inertia, a pinhole
camera's projection, and the teacher code's rule (the served /doc/ files are the repository's bytes).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.server import scene_geometry as geo
from cablelink.solver.scenario import load_scenario

STEEL = load_scenario("tang2021-steel").rig
COPPER = load_scenario("tang2021-copper").rig


# ----------------------------------------------------------------------------- material, applied once

@pytest.mark.parametrize("scenario", ["tang2021-steel", "tang2021-copper", "tang2021-aluminium"])
@pytest.mark.parametrize("material, E", [("steel", 207e9), ("copper", 110e9), ("aluminium", 69e9)])
def test_material_scaling_is_the_papers_rule_applied_once(scenario, material, E):
    base = load_scenario(scenario).rig
    rig = geo.material_rig(base, material, 0.0, 0.0, scale_rho=False)
    assert rig.EI == pytest.approx(0.1775 * E / 207e9, rel=1e-12)      # Table 3's rule, whatever the base
    assert rig.rho == base.rho                                          # the paper keeps rho


def test_scenario_material_is_recognised():
    assert geo.scenario_material(COPPER)[0] == "copper"
    assert geo.scenario_material(STEEL)[0] == "steel"
    odd = STEEL.replace(EI=0.123)
    name, E, _ = geo.scenario_material(odd)
    assert name == "custom" and E == pytest.approx(0.123 / 0.1775 * 207e9)
    # a custom E equal to the scenario's own changes nothing
    assert geo.material_rig(odd, "custom", E, 7850.0, scale_rho=True).EI == pytest.approx(0.123, rel=1e-12)


def test_rho_scales_with_density_when_asked():
    rig = geo.material_rig(STEEL, "aluminium", 0.0, 0.0, scale_rho=True)
    assert rig.rho == pytest.approx(STEEL.rho * 2700.0 / 7850.0, rel=1e-12)


# ----------------------------------------------------------------------------- FE-drawn mode shapes

def test_fe_mode_shapes_match_the_exact_ones_on_a_plain_rig():
    from cablelink.solver.mode_shapes import mode_shapes
    exact = mode_shapes(STEEL, 5)
    fe = geo.FEModeShapes(STEEL, 5, 24)
    # a consistent-mass FE model converges from above as h^4: 1.1e-3 on mode 5 at 10 elements
    # (reference-figures.md), so (10/24)^4 of that, 3.3e-5, at 24; mode 1 is at 1e-7
    rel = fe.frequencies_hz / exact.frequencies_hz - 1
    assert np.all(rel > -1e-9) and rel[4] < 1.1e-3 * (10 / 24) ** 4 * 1.2 and rel[0] < 1e-6, rel
    s = np.linspace(0.0, STEEL.L, 61)
    e = exact(s)
    e = e * np.sign(e[:, -1:])
    err = np.abs(fe(s) - e).max(axis=1) / np.abs(e).max(axis=1)
    assert err.max() < 1e-3, err                    # Hermite cubics on 24 elements


@pytest.mark.parametrize("located", [dict(m_s=0.007, s_m=0.3), dict(k_s=5.0, s_k=0.2),
                                     dict(m_s=0.01, s_m=0.45, k_s=20.0, s_k=0.1)])
def test_fe_mode_shapes_of_located_effects_match_the_exact_segmented_solver(located):
    from cablelink.solver.frequencies import natural_frequencies
    rig = STEEL.replace(**located)
    fe = geo.FEModeShapes(rig, 5, 24)
    exact = natural_frequencies(rig, 5)
    assert fe.frequencies_hz == pytest.approx(exact, rel=1e-4)          # 24 elements: drawing accuracy
    s = np.linspace(0, rig.L, 200)
    v = fe(s)
    assert np.all(v[:, -1] > 0)                                     # signed: the tip deflects positively
    # mass-normalised: the kinetic-energy integral of mode 1 (distributed + tip + located mass) is 1
    m1 = v[0]
    slope_L = fe(rig.L, 1)[0, 0]
    energy = (np.trapezoid(rig.rho * m1**2, s) + rig.mp * (m1[-1] + rig.e * slope_L) ** 2
              + rig.Jp * slope_L**2 + rig.m_s * np.interp(rig.s_m, s, m1) ** 2)
    assert energy == pytest.approx(1.0, rel=1e-5)       # the trapezoid rule's h^2 error on 200 points: ~1e-6


def test_a_hinge_shows_as_a_kink_in_the_drawn_shape():
    rig = STEEL.replace(k_s=2.0, s_k=0.3)
    fe = geo.FEModeShapes(rig, 3, 24)
    d = 1e-3
    left, right = fe(0.3 - d, 1)[0, 0], fe(0.3 + d, 1)[0, 0]
    intact = geo.FEModeShapes(STEEL, 3, 24)
    jump_intact = abs(intact(0.3 + d, 1)[0, 0] - intact(0.3 - d, 1)[0, 0])
    assert abs(right - left) > 20 * jump_intact


# ----------------------------------------------------------------------------- magnification

@pytest.mark.parametrize("v", [3.25e-3, 1e-4, 2.7e-2, 5e-6])
def test_auto_magnification_draws_a_clear_fraction_of_L(v):
    M = geo.auto_magnification(v, 0.6)
    assert M >= 1.0
    drawn = M * v
    assert drawn <= 0.15 * 0.6 * (1 + 1e-9)
    assert drawn >= 0.4 * 0.15 * 0.6 or M == 1000.0               # a 1-2-5 step loses at most x2.5
    assert float(f"{M:g}") == M and str(int(M))[0] in "125"


def test_auto_magnification_of_a_large_deflection_is_to_scale():
    assert geo.auto_magnification(0.45, 0.6) == 1.0
    assert geo.auto_magnification(0.0, 0.6) == 1.0


def test_small_deflection_warning_beyond_a_tenth_of_L():
    assert geo.deflection_warning(0.059, 0.6) is None
    text = geo.deflection_warning(0.453, 0.6)
    assert "453 mm" in text and "76 %" in text and "small-deflection" in text


# ----------------------------------------------------------------------------- drawn shapes

def test_payload_drawn_size_follows_its_mass_as_a_cube_of_water():
    """Issue 25: the block followed Jp, not mp. Now a cube of water of the payload's mass: 100 g is 1e-4 m^3, a
    46.4 mm cube; eight times the mass, twice the side; Jp changes nothing drawn."""
    rig = STEEL.replace(mp=0.1, Jp=2e-4)
    drawn, (a, b, c) = geo.payload_sizes(rig)
    assert a == b == c == pytest.approx(0.1 ** (1 / 3) / 10, rel=1e-12)          # (1e-4 m^3)^(1/3) = 46.4 mm
    assert geo.PAYLOAD_DRAWN_DENSITY * a * b * c == pytest.approx(rig.mp, rel=1e-12)
    assert geo.payload_sizes(rig.replace(mp=0.8))[0][0] == pytest.approx(2 * drawn[0], rel=1e-12)
    assert geo.payload_sizes(rig.replace(Jp=1e-2))[0] == drawn
    light = geo.payload_sizes(rig.replace(mp=1e-4))[0]
    assert min(light) == pytest.approx(geo.PAYLOAD_MIN_DRAWN * rig.L)              # still seen
    assert geo.payload_label(rig) == "payload 100 g (water cube)"
    assert "drawn" in geo.payload_label(rig.replace(mp=1e-4)) and geo.payload_label(rig.replace(mp=0)) == "no payload"


def test_link_prism_has_the_drawn_thickness_around_the_curve():
    s = np.linspace(0, 0.6, 31)
    v = 0.05 * np.sin(np.pi * s / 0.6)
    verts = geo.link_prism(s, v, 0.01, 0.02).reshape(31, 4, 3)
    centre = verts.mean(axis=1)
    assert np.allclose(centre[:, 0], s, atol=1e-6) and np.allclose(centre[:, 1], v, atol=1e-6)
    width = np.linalg.norm(verts[:, 0, :2] - verts[:, 1, :2], axis=1)
    assert np.allclose(width, 0.01, rtol=1e-5)
    faces = geo.link_prism_faces(31)
    assert faces.max() == 4 * 31 - 1 and faces.shape == (30 * 8 + 4, 3)


def test_taut_cable_straight_slack_cable_sags():
    anchor, tip = np.array([0.0, 0.1, 0.0]), np.array([0.6, 0.0, 0.0])
    taut = geo.cable_polyline(anchor, tip, True)
    pts = np.concatenate([taut[:, 0], taut[-1:, 1]])
    d = np.cross(pts - anchor, tip - anchor)
    assert np.abs(d).max() < 1e-6                                     # on the straight line
    slack = geo.cable_polyline(anchor, tip, False)
    mid = slack[len(slack) // 2, 0]
    off = np.linalg.norm(np.cross(mid - anchor, tip - anchor)) / np.linalg.norm(tip - anchor)
    assert off == pytest.approx(geo.SLACK_SAG * np.linalg.norm(tip - anchor), rel=0.1)
    assert mid[2] < 0 and mid[1] > (anchor + 0.5 * (tip - anchor))[1]   # down and away from the link


def test_tension_colours_are_ordered_and_never_the_slack_grey():
    cs = [geo.tension_color(T, 2.0).astype(int) for T in np.linspace(0, 2, 9)]
    assert tuple(cs[0]) == geo.TENSION_SCALE[0] and tuple(cs[-1]) == geo.TENSION_SCALE[-1]
    assert all(c.max() - c.min() > 100 for c in cs)                   # saturated; the grey has max - min = 0
    assert np.all(np.diff([c[1] for c in cs]) <= 0)                   # darker (less green) with tension
    assert not geo.is_taut(STEEL, 0.0) and geo.is_taut(STEEL, 1e-3) and not geo.is_taut(STEEL.replace(cables=False), 1.0)


# ----------------------------------------------------------------------------- camera

def _project(pose: geo.CameraPose, aspect: float, fov: float, pts: np.ndarray) -> np.ndarray:
    """A pinhole camera, written out: screen coordinates in [-1, 1] (x right, y up)."""
    pos, at, up = (np.array(x, float) for x in (pose.position, pose.look_at, pose.up))
    f = (at - pos) / np.linalg.norm(at - pos)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    p = np.column_stack([pts, np.zeros(len(pts))]) - pos
    z = p @ f
    t = math.tan(fov / 2)
    return np.column_stack([(p @ r) / (z * t * aspect), (p @ u) / (z * t)])


@pytest.mark.parametrize("aspect", [636 / 768, 896 / 720, 1.6])
@pytest.mark.parametrize("view", ["top", "oblique"])
def test_framed_camera_fits_the_swept_rig_and_it_fills_a_third(aspect, view):
    fov = math.radians(75)
    pose = geo.frame_camera(STEEL, view, aspect, fov, theta_max=math.pi / 2)
    swept = _project(pose, aspect, fov, geo.rig_outline(STEEL, math.pi / 2))
    assert np.abs(swept).max() <= 1.0                                   # all of the manoeuvre in view
    rest = _project(pose, aspect, fov, geo.rig_outline(STEEL, 0.0))
    assert (rest[:, 0].max() - rest[:, 0].min()) / 2 >= 1 / 3           # the rig at rest: a third of the width


# ----------------------------------------------------------------------------- the figure

def test_figure_shows_which_configuration_the_rig_has():
    from cablelink.solver.frequencies import analyse
    answer = analyse(STEEL, 5).to_json()
    on, off = geo.frequency_figure(answer, True), geo.frequency_figure(answer, False)
    assert on.to_json() != off.to_json()
    assert on.dict["data"][1]["line"]["width"] > on.dict["data"][0]["line"]["width"]
    assert off.dict["data"][0]["line"]["width"] > off.dict["data"][1]["line"]["width"]
    assert on.dict["data"][1]["y"] == [round(v, 6) for v in answer["with_cables_hz"]]
    assert len(on.to_json()) < 5000                                     # a slider step's whole figure
    assert geo.PLOTLY_CONFIG["showSendToCloud"] is False and "sendDataToCloud" in geo.PLOTLY_CONFIG["modeBarButtonsToRemove"]


def test_tension_labels_never_read_taut_zero():
    from cablelink.server.scene import newtons
    for T in (0.0004, 0.003, 0.04, 0.099):
        assert not newtons(T).startswith("0.0")
    assert newtons(1.234) == "1.23 N" and newtons(0.05) == "50 mN"


# ----------------------------------------------------------------------------- teacher code, docs route

def test_teacher_code_refused_when_wrong_and_take_over_announced():
    import socket
    import types

    from cablelink.server.scene import ExplorerServer
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    hub = ExplorerServer(host="127.0.0.1", port=port, teacher_code="4711")
    events = []

    def fake(name):
        e = types.SimpleNamespace(closed=False, following=False, playing=True, t=0.0, name=name)
        e.lost_lead = lambda: events.append((name, "lost"))
        e.got_lead = lambda took_over: events.append((name, "got", took_over))
        e.notify = lambda title, body, color="blue": events.append((name, title))
        e.control_values = lambda: {}
        return e

    try:
        a, b, f = fake("a"), fake("b"), fake("f")
        f.following = True
        f.apply_controls = lambda values: None
        f.follow_clock = lambda playing, t: events.append(("f", "clock", playing, t))
        hub.clients.update({1: a, 2: b, 3: f})
        assert not hub.claim_teacher(b, "4712") and hub.teacher is None and hub.refused_codes == 1
        assert not hub.claim_teacher(b, "") and hub.refused_codes == 2
        assert hub.claim_teacher(a, " 4711 ") and hub.teacher is a
        assert ("a", "got", False) in events
        events.clear()
        assert hub.claim_teacher(b, "4711") and hub.teacher is b
        assert ("a", "lost") in events and ("b", "got", True) in events       # the take-over is never silent
        assert ("f", "New teacher") in events
        hub.clients.clear()
    finally:
        hub.stop()


def test_bad_teacher_code_is_a_usage_error(capsys):
    from cablelink.server.cli import main
    assert main(["serve", "--teacher-code", "  "]) == 2
    assert "--teacher-code" in capsys.readouterr().err


def test_project_docs_are_served_read_only():
    from fastapi.testclient import TestClient

    from cablelink.server.app import DOCS_DIR, create_app
    with TestClient(create_app(viser_port=None)) as client:
        r = client.get("/doc/conventions.md")
        assert r.status_code == 200 and r.content == (DOCS_DIR / "conventions.md").read_bytes()
        assert r.headers["content-type"].startswith("text/plain")
        assert client.get("/doc/classroom.md").status_code == 200
        for bad in ("/doc/..%2FREADME.md", "/doc/screenshots", "/doc/faults.md", "/doc/%2Fetc%2Fpasswd"):
            assert client.get(bad).status_code == 404, bad
        index = client.get("/").text
        assert "not yet available" not in index and 'href="/doc/conventions.md"' in index
