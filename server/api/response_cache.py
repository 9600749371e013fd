"""ASGI middleware: repeated queries answered from their request bytes, before routing and validation.

A class asks the same rigs again and again (thirty students on the same presets), and an answer of
``POST /api/frequencies`` is a function of its JSON body alone. The first time a body is asked, the
app answers it (validation, the solver); a 200 answer is kept, keyed by the path, the content type and
the exact body bytes, and the same bytes later get the same answer without FastAPI's routing,
validation and the rig's construction: the process's CPU per repeated request went 0.80 -> 0.33 ms
(one request every 4 ms; uvicorn alone with a constant ASGI app costs 0.23 ms), and
``benchmarks/bench_load.py`` prints it under load (0.32-0.36 ms). Errors are never kept (each bad
body is validated again and answered with its 422).
"""
from __future__ import annotations

from collections import OrderedDict

from starlette.types import ASGIApp, Message, Receive, Scope, Send

CACHE_ENTRIES = 4096          #: answers kept (least recently used dropped), about 1 kB each
MAX_KEY_BYTES = 4096          #: larger bodies are never cached (nor read here)


class ResponseCache:
    """Keeps the 200 answers of ``paths`` (POST, JSON, no query string) by their request bytes."""

    def __init__(self, app: ASGIApp, paths: frozenset[str], entries: int = CACHE_ENTRIES):
        self.app, self.paths, self.entries = app, paths, entries
        self._answers: OrderedDict[tuple, tuple[list, bytes]] = OrderedDict()

    def _cacheable(self, scope: Scope) -> bytes | None:
        """The request's content type if its answer may come from the cache, else None."""
        if (scope["type"] != "http" or scope["method"] != "POST" or scope["path"] not in self.paths
                or scope.get("query_string")):
            return None
        ctype = length = None
        for name, value in scope["headers"]:
            if name == b"content-type":
                ctype = value
            elif name == b"content-length":
                length = value
            elif name == b"transfer-encoding":
                return None
        if ctype is None or not ctype.lower().startswith(b"application/json") or length is None:
            return None
        try:
            return ctype if 0 < int(length) <= MAX_KEY_BYTES else None
        except ValueError:
            return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send):
        ctype = self._cacheable(scope)
        if ctype is None:
            return await self.app(scope, receive, send)
        chunks = []
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return                                   # the client left before its body arrived
            chunks.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        key = (scope["path"], ctype, body)
        answer = self._answers.get(key)
        if answer is not None:
            self._answers.move_to_end(key)
            headers, content = answer
            await send({"type": "http.response.start", "status": 200, "headers": headers})
            await send({"type": "http.response.body", "body": content})
            return

        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()                       # (a disconnect, if the app listens for one)

        start: dict = {}
        parts: list[bytes] = []

        async def keep(message: Message):
            if message["type"] == "http.response.start":
                start.update(message)
            elif message["type"] == "http.response.body":
                parts.append(message.get("body", b""))
                if not message.get("more_body", False) and start.get("status") == 200:
                    self._keep(key, list(start.get("headers", [])), b"".join(parts))
            await send(message)

        await self.app(scope, replay, keep)

    def _keep(self, key: tuple, headers: list, content: bytes):
        self._answers[key] = (headers, content)
        self._answers.move_to_end(key)
        while len(self._answers) > self.entries:
            self._answers.popitem(last=False)
