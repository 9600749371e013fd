"""The explorer's framing (server/scene/objects.py, frame_view) when framings overlap, without a browser.

Each camera message with a new aspect starts a framing in its own thread; under load two overlap. The
framing the explorer remembers must be the one it sent last: the browser's camera at any other looks moved
by the user, and is never framed for its aspect again (the browser test's "camera never settled").
"""
from __future__ import annotations

import socket
import threading
import types

import numpy as np


def test_overlapping_framings_remember_the_one_sent_last():
    import viser

    from cablelink.server.scene import ClientExplorer

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    camera = types.SimpleNamespace(aspect=0.4, fov=1.0, on_update=lambda _f: None)
    client = types.SimpleNamespace(gui=server.gui, scene=server.scene, atomic=server.atomic, camera=camera,
                                   client_id=1, add_notification=lambda *a, **k: None)
    e = ClientExplorer(client, None)
    e.playing = False
    try:
        sent, first_sending, first_release = [], threading.Event(), threading.Event()

        def set_camera(position, look_at, up):      # the first framing held while it sends its pose
            if not sent and not first_sending.is_set():
                first_sending.set()
                first_release.wait(10)
            sent.append(np.asarray(position, float))

        e.set_camera = set_camera
        first = threading.Thread(target=e.frame_view)
        first.start()
        assert first_sending.wait(10), "the first framing never sent its pose"
        camera.aspect = 2.0                          # the canvas laid out: a framing for it, farther away
        second = threading.Thread(target=e.frame_view)
        second.start()
        second.join(1.0)                             # without the lock it sends now, before the first
        first_release.set()
        first.join(10)
        second.join(10)
        assert len(sent) == 2
        aspect, position = e.objects.framed
        assert aspect == 2.0 and np.allclose(position, sent[-1]), (
            f"remembered the framing for aspect {aspect} at {position}, sent last {sent[-1]}")
    finally:
        e.closed = True
        server.stop()
