"""Issue 12 in the 3D explorer: the shaper picker, without a browser.

A real :class:`server.scene.ClientExplorer` is built on a viser server with no browser connected
(its GUI and scene are the server's, its camera a stand-in), and the picker is set as a browser
would set it. What it draws and writes is compared with what the explorer did not compute: the
simulator's runs asked of ``server.sim_adapter`` again here, a fresh computation.
"""
from __future__ import annotations

import math
import re
import time
import types

import numpy as np
import pytest
from waiting import BUDGET_S, wait_until


@pytest.fixture
def explorer(viser_server):
    from cablelink.server import scene
    scene._shaped_pair.cache_clear()            # nothing computed by another test
    scene._sensitivity_curve.cache_clear()
    camera = types.SimpleNamespace(aspect=1.3, fov=1.0, on_update=lambda _f: None)
    client = types.SimpleNamespace(gui=viser_server.gui, scene=viser_server.scene, atomic=viser_server.atomic,
                                   camera=camera, client_id=1, add_notification=lambda *a, **k: None)
    e = scene.ClientExplorer(client, None)
    e.playing = False                           # no animation thread here: frames drawn by the tests
    yield e
    e.closed = True
    settle(e)


def settle(e, timeout=BUDGET_S):
    """Until the explorer's recompute and its shaping worker are both idle."""
    time.sleep(0.02)

    def busy():
        with e.lock:
            return {"recomputing": e._recomputing, "shaping": e.picker.busy}
    wait_until("the explorer's recompute and shaping worker idle", busy, lambda b: not any(b.values()), timeout,
               every=0.02)


def pair_for(e, kind="zvd", modes=2, tolerance_pct=None):
    """The shaped and unshaped runs of the explorer's rig, computed afresh (not the explorer's cached pair)."""
    from cablelink.server import scene, sim_adapter
    return sim_adapter.shaped_runs(e.rig, scenario=e.scenario, shaper=kind, shaper_modes=modes,
                                   shaper_tolerance_pct=tolerance_pct, zeta=float(e.w_zeta.value), fs=scene.RUN_FS,
                                   duration=scene.RUN_DURATION_S, frame_fps=scene.FPS)


def centreline(handle) -> np.ndarray:
    """(stations, 2) centre of the drawn prism: the mean of each station's four corners."""
    return np.asarray(handle.vertices, float).reshape(-1, 4, 3).mean(axis=1)[:, :2]


def hub_angle(handle) -> float:
    w, _, _, z = (float(c) for c in handle.wxyz)
    return 2 * math.atan2(z, w)


def test_translucent_link_is_the_unshaped_run_and_the_solid_one_the_shaped(explorer):
    e = explorer
    e.w_shaper.value = "ZVD"
    settle(e)
    assert e.ghost_frame.visible and e.ghost_run is not None
    truth = pair_for(e)
    s = np.linspace(0.0, e.rig.L, 31)
    M = e.magnification
    assert M >= 1 and e.max_deflection == pytest.approx(float(np.max(np.abs(truth.unshaped.frame_v))), rel=1e-12)
    frames = truth.unshaped.frame_t
    end = truth.shaper["duration_s"] + 1.0                  # the shaped move's end
    checked = 0
    for i in np.linspace(1, frames.size - 1, 12).astype(int):
        e.draw(float(frames[i]), force_status=True)
        ghost, link = centreline(e.ghost_link), centreline(e.link)
        v_un = np.interp(s, truth.unshaped.frame_s, truth.unshaped.frame_v[i])
        v_sh = np.interp(s, truth.shaped.frame_s, truth.shaped.frame_v[i])
        assert ghost[:, 0] == pytest.approx(s, abs=1e-6)
        assert np.max(np.abs(ghost[:, 1] - M * v_un)) <= 1e-6 * max(1.0, M * np.max(np.abs(v_un)))
        assert np.max(np.abs(link[:, 1] - M * v_sh)) <= 1e-6 * max(1.0, M * np.max(np.abs(v_sh)))
        assert hub_angle(e.ghost_frame) == pytest.approx(truth.unshaped.frame_theta[i], abs=1e-9)
        assert hub_angle(e.frame) == pytest.approx(truth.shaped.frame_theta[i], abs=1e-9)
        if frames[i] > end:                                 # after both moves: the ghost vibrates, the link hardly
            checked += 1
            assert np.max(np.abs(v_un)) > 5 * np.max(np.abs(v_sh)) or np.max(np.abs(v_un)) < 1e-6
    assert checked >= 3
    # the payload rides the ghost's drawn tip
    tip = centreline(e.ghost_link)[-1]
    assert np.hypot(*(np.asarray(e.ghost_payload.position[:2]) - tip)) < 0.2 * e.rig.L


def _numbers(row: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", row)]


def test_residual_text_and_sensitivity_figure_are_the_adapters_answer(explorer):
    from cablelink.server import sim_adapter
    e = explorer
    e.w_shaper.value = "ZVD"
    settle(e)
    truth = pair_for(e)
    text = e.residual_md.content
    assert e.residual_md.visible
    res = truth.residual
    for name, key in (("peak", "tip_peak"), ("rms", "tip_rms")):
        row = next(line for line in text.splitlines() if line.startswith(f"| {name} |"))
        shaped_mm, unshaped_mm, ratio_pct = _numbers(row)
        assert shaped_mm == pytest.approx(1e3 * res["shaped"][f"{key}_m"], rel=5e-4)
        assert unshaped_mm == pytest.approx(1e3 * res["unshaped"][f"{key}_m"], rel=5e-4)
        assert ratio_pct == pytest.approx(100 * res["ratio"][key], rel=5e-4)
        assert ratio_pct == pytest.approx(100 * shaped_mm / unshaped_mm, rel=2e-3)
        assert ratio_pct < 10.0                             # a two-mode ZVD on the paper's rig
    assert f"{truth.time_penalty_s:.4g} s" in text
    # the sensitivity figure: the simulator's curve at three of its design errors, asked afresh
    assert e.sens_fig.visible
    fig = e.sens_fig.figure.dict
    x, y = np.asarray(fig["data"][0]["x"]), np.asarray(fig["data"][0]["y"])
    assert x.size == 61 and x[0] == pytest.approx(-30.0) and x[-1] == pytest.approx(30.0)
    curve = sim_adapter.shaped_sensitivity(e.rig, scenario=e.scenario, shaper="zvd", shaper_modes=2,
                                           zeta=float(e.w_zeta.value), deltas=np.array([-0.3, 0.0, 0.3]))
    for d, want in zip((-30.0, 0.0, 30.0), curve["residual_pct"]):
        assert y[int(np.argmin(np.abs(x - d)))] == pytest.approx(want, rel=1e-5)
    assert y[30] < 0.3 * min(y[0], y[-1])                    # the design point is the curve's low


def test_bad_combinations_are_said_beside_the_picker_and_the_unshaped_run_comes_back(explorer):
    e = explorer
    e.w_shaper.value = "ZVD"
    e.w_shaper_modes.value = 6                              # the model has 8 modes, a shaper at most 4
    settle(e)
    assert "**Not shown: modes shaped.**" in e.shaper_note.content and "1 to 4" in e.shaper_note.content
    assert e.shaped is None and not e.ghost_frame.visible and not e.residual_md.visible
    plain = pair_for(e, modes=1).unshaped                   # the main link animates the unshaped move again
    assert np.array_equal(e.run.frame_theta, plain.frame_theta) and np.array_equal(e.run.frame_v, plain.frame_v)
    e.w_shaper_modes.value = 2
    settle(e)
    assert e.shaped is not None and e.ghost_frame.visible
    # a shaper longer than the simulated time: a soft custom link without cables (0.07 Hz)
    e.w_cables.value = False
    e.w_material.value = "custom"
    e.w_E.value = 1.0
    settle(e)
    assert "**Not shown: the shaped move.**" in e.shaper_note.content and "6 s" in e.shaper_note.content
    assert e.shaped is None and not e.ghost_frame.visible
    # a point mass on the link: simulated on the segmented link's modes and shaped too (no longer refused);
    # then a show that is not the manoeuvre
    e.w_material.value = "steel"
    e.w_cables.value = True
    e.w_point.value = True
    settle(e)
    assert e.shaped is not None and e.ghost_frame.visible and "Not shown" not in e.shaper_note.content
    e.w_point.value = False
    e.w_show.value = "free vibration"
    settle(e)
    assert "show = manoeuvre" in e.shaper_note.content and not e.ghost_frame.visible
    e.w_show.value = "manoeuvre"
    settle(e)
    assert e.shaped is not None and e.ghost_frame.visible and "Not shown" not in e.shaper_note.content
    e.w_shaper.value = "none"
    settle(e)
    assert e.shaped is None and not e.ghost_frame.visible and not e.sens_fig.visible


def test_picker_is_cheap_coalesced_and_off_the_callback(explorer):
    e = explorer
    for k in (3000.0, 3300.0, 3700.0):                      # no shaper: no shaping at all
        e.w_k.value = k
    settle(e)
    assert e.shapings == 0 and e.ghost_run is None
    e.w_shaper.value = "ZV"
    assert e.picker.busy and e.shaped is None             # the callback returned before the runs were made
    for modes in (1, 2, 3, 4, 1, 2, 3, 4, 1, 2, 3, 4, 3):    # a flood of changes
        e.w_shaper_modes.value = modes
    settle(e)
    assert e.shapings < 8
    assert e.shaped is not None and e.shaped.shaper["modes"] == 3 and e.shaped.shaper["kind"] == "zv"
    assert e.run is e.shaped.shaped and e.ghost_run is e.shaped.unshaped
    assert e.run.result.options["manoeuvre"]["shaper"]["modes"] == 3
    # EI: its tolerance control appears and is used
    e.w_shaper.value = "EI"
    e.w_shaper_tol.value = 10.0
    settle(e)
    assert e.w_shaper_tol.visible and e.shaped.shaper["tolerance_pct"] == pytest.approx(10.0)
    # reset all: no shaper, the unshaped run animated again
    e.reset_all()
    settle(e)
    assert e.w_shaper.value == "none" and not e.w_shaper_tol.visible and e.w_shaper_modes.value == 2
    assert e.shaped is None and e.ghost_run is None and not e.ghost_frame.visible
    assert e.run is not None and e.run.frame_theta[-1] == pytest.approx(math.pi / 2, rel=1e-6)
    assert "shaper" not in e.run.result.options["manoeuvre"]


def test_every_picker_control_has_a_hint_and_follows_the_teacher(explorer):
    from cablelink.server.scene import ClientExplorer
    e = explorer
    for w in (e.w_shaper, e.w_shaper_modes, e.w_shaper_tol):
        assert w.hint and len(w.hint) > 20
    assert {"w_shaper", "w_shaper_modes", "w_shaper_tol"} <= set(ClientExplorer.SHARED)


def test_browsers_asking_the_same_pair_at_once_compute_it_once():
    """A class following its teacher: thirty browsers ask for the same pair at the same moment."""
    import threading

    from cablelink.server.scene import OnceEach
    from cablelink.solver.parameters import ParameterError

    started, release = threading.Event(), threading.Event()

    def slow(a, b):
        started.set()
        release.wait(10)
        if a < 0:
            raise ParameterError("shaper_modes", "must be from 1 to 4")
        return {"sum": a + b}

    once = OnceEach(slow, size=2)
    answers = []
    threads = [threading.Thread(target=lambda: answers.append(once(1, 2))) for _ in range(30)]
    for t in threads:
        t.start()
    assert started.wait(10)
    time.sleep(0.2)
    release.set()
    for t in threads:
        t.join(10)
    assert once.calls == 1 and len(answers) == 30 and all(a is answers[0] for a in answers)
    assert once(1, 2) is answers[0] and once.calls == 1
    with pytest.raises(ParameterError):                     # an error reaches the caller and is not kept
        once(-1, 0)
    with pytest.raises(ParameterError):
        once(-1, 0)
    assert once.calls == 3
    once(2, 2), once(3, 3)                                   # the last two kept: (1, 2) computed again
    once(1, 2)
    assert once.calls == 6
