"""The explorer's tap view (server/scene/tap.py), without a browser: what a tap computes and what the clock reveals.

A real :class:`server.scene.ClientExplorer` on a viser server with no browser connected (its camera a stand-in),
no animation thread: the tests move its clock. What it draws is compared with what it did not compute: the
slack amplitude written out by hand, the equivalent-linearised cables at the cycles' amplitudes.
"""
from __future__ import annotations

import math
import re
import types

import pytest
from waiting import wait_until

from cablelink.server.scene.tap import TAP_INTRO


@pytest.fixture
def explorer(viser_server):
    from cablelink.server import scene
    camera = types.SimpleNamespace(aspect=1.3, fov=1.0, on_update=lambda _f: None)
    client = types.SimpleNamespace(gui=viser_server.gui, scene=viser_server.scene, atomic=viser_server.atomic,
                                   camera=camera, client_id=1, add_notification=lambda *a, **k: None)
    e = scene.ClientExplorer(client, None)
    e.playing = False
    yield e
    e.closed = True


def tapped(e):
    """The lesson's rig (T0 = 0.5 N, zeta 0.01, 2 mm) tapped, until its backbone is computed."""
    for name, value in (("w_T0", 0.5), ("w_zeta", 0.01), ("w_amp", 2.0)):
        getattr(e, name).value = value
    wait_until("the rig at T0 = 0.5 N, its recompute idle", lambda: (e.rig.T0, e._recomputing),
               lambda s: s == (0.5, False))
    e.tap.tap()
    wait_until("the tap's backbone", lambda: (e.run_show, e.tap.points is not None, e._recomputing),
               lambda s: s == ("free vibration", True, False))
    return e.tap.points


def test_the_clock_reveals_the_cycles_it_has_passed_with_their_regime(explorer):
    from cablelink.solver.cable_averaging import amplitude_frequencies
    e = explorer
    points = tapped(e)
    assert e.playing and e.t == 0.0 and e.tap.shown == 0          # from t = 0: no cycle seen yet
    slack = 0.5 * math.hypot(0.6, 0.1) / (3700.0 * 0.1)            # T0 l0 / (k D) of the paper's rig [m]
    assert e.tap.slack_m == pytest.approx(slack, rel=1e-12)
    A, f, ends = points["amplitude_m"], points["frequency_hz"], points["t_s"]
    assert A[0] > slack > A[-1] and len(ends) >= 10
    for a, v in zip(A, f):       # the averaged cables at each cycle's amplitude (the solver test asks the same)
        assert v == pytest.approx(amplitude_frequencies(e.rig, [a], modes=1)[0], rel=0.01)
    for n in range(1, len(ends) + 1):      # just after the n-th cycle's end: n points drawn, the n-th one named
        e.draw(ends[n - 1] + 1e-6, force_status=True)
        assert e.tap.shown == n
        assert len(e.tap.fig.figure.dict["data"][1]["x"]) == n
        note = e.tap.note.content
        regime = "both cables taut" if A[n - 1] < slack else "a cable slack each half cycle"
        named = re.search(r"(first cycle|cycle \d+): \*\*([0-9.]+) Hz\*\* at ([0-9.]+) mm \(([a-z ]+)\) · slack", note)
        assert named and float(named.group(2)) == pytest.approx(f[n - 1], abs=6e-4), note
        assert named.group(4) == regime, note
    e.draw(0.0, force_status=True)                   # the clock wrapped: the decay drawn again from its start
    assert e.tap.shown == 0 and e.tap.fig.figure.dict["data"][1]["x"] == []


def test_another_show_ends_the_tap_and_a_follower_cannot_tap(explorer):
    e = explorer
    tapped(e)
    assert e.tap.fig.visible
    e.w_show.value = "mode 1"
    wait_until("the mode shown, the tap ended", lambda: (e.tap.active, e._recomputing), lambda s: s == (False, False))
    assert not e.tap.fig.visible and e.tap.points is None
    taps = e.tap.taps
    e.w_follow.value = True                  # following (no teacher yet): the button is the teacher's, said so
    assert e.tap.w_tap.disabled and "the tap is the teacher's" in e.tap.note.content
    e.tap.tap()
    assert e.tap.taps == taps and e.w_show.value == "mode 1"
    e.w_follow.value = False
    assert not e.tap.w_tap.disabled and e.tap.note.content == TAP_INTRO


def test_a_follower_sees_the_teachers_tap_and_its_backbone(explorer, viser_server):
    from test_scene_logic import _explorer
    teacher = explorer
    server, follower = _explorer()
    try:
        follower.w_follow.value = True
        points = tapped(teacher)
        follower.roles.apply_controls(teacher.control_values())      # what the hub sends a follower
        wait_until("the follower's backbone", lambda: (follower.run_show, follower.tap.points is not None,
                                                        follower._recomputing), lambda s: s == ("free vibration", True, False))
        assert follower.tap.active and follower.tap.run is not teacher.tap.run        # its own run of the same rig
        got = follower.tap.points
        assert len(got["t_s"]) == len(points["t_s"])
        assert got["frequency_hz"] == pytest.approx(points["frequency_hz"], rel=1e-9)
        follower.draw(points["t_s"][2] + 1e-6, force_status=True)          # the teacher's clock, three cycles on
        assert follower.tap.shown == 3 and follower.tap.fig.visible
        teacher.w_show.value = "mode 1"                                    # the teacher's tap ended: the follower's
        wait_until("the teacher's tap ended", lambda: (teacher.tap.active, teacher._recomputing),
                   lambda s: s == (False, False))
        follower.roles.apply_controls(teacher.control_values())
        wait_until("the follower's tap ended", lambda: (follower.tap.active, follower._recomputing),
                   lambda s: s == (False, False))
        assert not follower.tap.fig.visible and "the tap is the teacher's" in follower.tap.note.content
    finally:
        follower.closed = True
        server.stop()
