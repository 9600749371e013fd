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
