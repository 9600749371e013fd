"""The browser tests' fixtures (``servers``: the REST app and the viser scene on 127.0.0.1; ``browser``: Debian's
Chromium through playwright), one per test module, from tests/browser_support.py."""
import pytest

from browser_support import browser, servers  # noqa: F401


@pytest.fixture(scope="module")
def viser_server():
    """A viser server on a free port of 127.0.0.1, one per test module, for explorers built without a browser."""
    import socket

    import viser
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def make_explorer():
    """``make()`` -> an explorer on its own viser server (tests/server/test_scene_logic.py's ``_explorer``), every
    one closed and its server stopped after the test."""
    from test_scene_logic import _explorer
    made = []

    def make():
        server, e = _explorer()
        made.append((server, e))
        return e
    yield make
    for server, e in made:
        e.closed = True
        server.stop()
