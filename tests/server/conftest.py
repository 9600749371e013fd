"""The browser tests' fixtures (``servers``: the REST app and the viser scene on 127.0.0.1; ``browser``: Debian's
Chromium through playwright), one per test module, from tests/browser_support.py."""
from browser_support import browser, servers  # noqa: F401
