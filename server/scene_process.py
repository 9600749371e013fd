"""The 3D explorer in a child process, started and stopped by the REST app's lifespan.

Why a process: the viser scene animates every playing browser at 30 fps (about
fifteen websocket messages per client and frame, serialised in Python) and sends
plotly.js to every new browser. In the REST server's process that work holds the
interpreter lock, and a 1 ms frequency query of an engineer's script waited
behind it: p99 of 50-270 ms with twenty animating clients (benchmarks/bench_load.py).
In its own process the scene runs on the other core and the REST p99 is its own.

The protocol is one pipe. The child answers ``("ok", port)`` once the viser
server listens (or ``("error", message)``, e.g. the port is taken), then waits;
``"stop"`` or the pipe's end (the parent died, even by SIGKILL) stops it. The child
ignores SIGINT: Ctrl-C reaches uvicorn in the parent, whose shutdown stops the
child, so the scene never dies before the API has finished its requests.
"""
from __future__ import annotations

import logging
import multiprocessing
import signal

from .memory import return_memory_to_os

START_TIMEOUT_S = 120.0         # first start imports viser, plotly and scipy (seconds on a cold disk)
STOP_TIMEOUT_S = 5.0


class SceneStartError(RuntimeError):
    """The explorer could not start (its message says why, e.g. the port is taken)."""


def _serve(host: str | None, port: int, conn, log_level: int) -> None:
    """Child's main: run the viser scene until told to stop or the parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return_memory_to_os()               # each browser's set-up allocates ~10 MB blocks: give them back
    logging.basicConfig(level=log_level, format="%(levelname)s: %(name)s: %(message)s")
    try:
        from .scene import ExplorerServer

        scene = ExplorerServer(host=host, port=port)
    except Exception as exc:            # reported to the parent, which fails loudly with it
        conn.send(("error", str(exc) or type(exc).__name__))
        conn.close()
        return
    conn.send(("ok", scene.port))
    try:
        while True:
            if conn.recv() == "stop":
                break
    except (EOFError, OSError):         # the parent is gone: nobody will ever stop us
        pass
    finally:
        scene.stop()
        conn.close()


class SceneProcess:
    """Handle of the explorer's child process: ``port``, ``alive``, :meth:`stop`.

    Raises :class:`SceneStartError` if the scene does not start (the child's own
    message, e.g. "viser port 8080 is taken ...").
    """

    def __init__(self, host: str | None = "127.0.0.1", port: int = 8080, *, timeout: float = START_TIMEOUT_S):
        ctx = multiprocessing.get_context("spawn")     # no fork of a process with uvicorn's threads
        self._conn, child_conn = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(host, port, child_conn, logging.getLogger("cablelink").getEffectiveLevel()),
                                 name="cablelink-scene", daemon=True)
        self._proc.start()
        child_conn.close()
        try:
            if not self._conn.poll(timeout):
                raise SceneStartError(f"the 3D explorer did not start within {timeout:.0f} s")
            status, value = self._conn.recv()
        except (EOFError, OSError):
            status, value = "error", f"the 3D explorer's process ended at start (exit code {self._proc.exitcode})"
        except SceneStartError:
            self._kill()
            raise
        if status != "ok":
            self._kill()
            raise SceneStartError(value)
        self.port: int = value
        self.pid: int = self._proc.pid

    @property
    def alive(self) -> bool:
        return self._proc.is_alive()

    def stop(self, timeout: float = STOP_TIMEOUT_S) -> None:
        """Ask the child to stop; terminate it if it has not within ``timeout`` seconds."""
        try:
            self._conn.send("stop")
        except (BrokenPipeError, OSError):
            pass
        self._proc.join(timeout)
        self._kill()
        self._conn.close()

    def _kill(self) -> None:
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(STOP_TIMEOUT_S)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
