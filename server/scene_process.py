"""The 3D explorer in a child process, started and stopped by the REST app's lifespan.

Why a process: the viser scene animates every playing browser at 30 fps (about
fifteen websocket messages per client and frame, serialised in Python) and sends
plotly.js to every new browser. In the REST server's process that work holds the
interpreter lock, and a 1 ms frequency query of an engineer's script waited
behind it: p99 of 50-270 ms with twenty animating clients (benchmarks/bench_load.py).
In its own process the scene runs on the other core and the REST p99 is its own.

The child is *supervised* (:class:`SupervisedScene`): whatever ends it (a crash, an
out-of-memory kill, a stray ``kill -9``), a monitor thread logs the cause and starts a
new one on the same port within a second or two, backing off (0.5 s doubling to 30 s)
while it keeps dying young; ``/api/health`` answers ``"degraded"`` with the reason while it
is down. The viser client in a browser reconnects by itself and gets a new explorer.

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
import threading
import time
from multiprocessing.connection import wait as wait_for

from .memory import return_memory_to_os
from .teacher_code import new_teacher_code  # noqa: F401  (its old import path, kept for scripts)

START_TIMEOUT_S = 120.0         # first start imports viser, plotly and scipy (seconds on a cold disk)
STOP_TIMEOUT_S = 5.0
#: restart delays: the first after a death, doubled while the scene keeps dying young, capped
RESTART_DELAY_S = 0.5
RESTART_DELAY_MAX_S = 30.0
#: a scene that ran this long before it died starts again at the first delay
STABLE_AFTER_S = 60.0

log = logging.getLogger("cablelink.scene_process")


class SceneStartError(RuntimeError):
    """The explorer could not start (its message says why, e.g. the port is taken)."""


def _serve(host: str | None, port: int, conn, log_level: int, max_clients: int | None = None,
           teacher_code: str | None = None) -> None:
    """Child's main: run the viser scene until told to stop or the parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return_memory_to_os()               # each browser's set-up allocates ~10 MB blocks: give them back
    logging.basicConfig(level=log_level, format="%(levelname)s: %(name)s: %(message)s")
    try:
        from .scene import ExplorerServer

        scene = ExplorerServer(host=host, port=port, teacher_code=teacher_code,
                               **({} if max_clients is None else {"max_clients": max_clients}))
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

    def __init__(self, host: str | None = "127.0.0.1", port: int = 8080, *, timeout: float = START_TIMEOUT_S,
                 max_clients: int | None = None, teacher_code: str | None = None):
        ctx = multiprocessing.get_context("spawn")     # no fork of a process with uvicorn's threads
        self._conn, child_conn = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(host, port, child_conn, logging.getLogger("cablelink").getEffectiveLevel(),
                                                      max_clients, teacher_code),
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

    @property
    def sentinel(self) -> int:
        """Becomes ready when the child ends (for :func:`multiprocessing.connection.wait`)."""
        return self._proc.sentinel

    def exit_code(self, timeout: float = STOP_TIMEOUT_S) -> int | None:
        """The child's exit code once it has ended (reaped here; negative: the signal that ended it).

        The sentinel is ready as soon as the dying child's descriptors close, a moment before the kernel
        can report its status (a SIGKILLed process with threads): ``join`` then returns with no code yet.
        """
        end = time.monotonic() + timeout
        self._proc.join(timeout)
        while self._proc.exitcode is None and time.monotonic() < end:
            time.sleep(0.01)
            self._proc.join(0)
        return self._proc.exitcode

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


def exit_cause(code: int | None) -> str:
    """``exit code 1`` or ``killed by SIGKILL`` (a negative code is the signal, as multiprocessing gives it)."""
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class SupervisedScene:
    """The explorer's child process, started again after any exit (the same handle: ``port``, ``alive``, :meth:`stop`).

    The first start is synchronous and raises :class:`SceneStartError` (a taken port is an error
    at start, never a silent move). Afterwards a monitor thread waits on the child's sentinel; when
    it ends, the cause is logged, :attr:`reason` says what happened, and a new child is started on
    the same port after :data:`RESTART_DELAY_S`, doubled (up to :data:`RESTART_DELAY_MAX_S`) for each
    death within :data:`STABLE_AFTER_S` of its start. ``port`` is None while no child serves.
    """

    def __init__(self, host: str | None = "127.0.0.1", port: int = 8080, *, timeout: float = START_TIMEOUT_S,
                 max_clients: int | None = None, teacher_code: str | None = None):
        self._host, self._requested_port, self._timeout, self._max_clients = host, port, timeout, max_clients
        # one code for the server's life: a restarted scene keeps the code the teacher was given
        self._teacher_code = teacher_code
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._child: SceneProcess | None = self._start()
        self._started_at = time.monotonic()
        self.restarts = 0
        self.reason: str | None = None
        self._monitor = threading.Thread(target=self._watch, name="cablelink-scene-supervisor", daemon=True)
        self._monitor.start()

    def _start(self) -> SceneProcess:
        return SceneProcess(self._host, self._requested_port, timeout=self._timeout, max_clients=self._max_clients,
                            teacher_code=self._teacher_code)

    @property
    def alive(self) -> bool:
        child = self._child
        return child is not None and child.alive

    @property
    def port(self) -> int | None:
        child = self._child
        return child.port if child is not None and child.alive else None

    @property
    def pid(self) -> int | None:
        child = self._child
        return child.pid if child is not None else None

    def _watch(self) -> None:
        delay = RESTART_DELAY_S
        while not self._stopping.is_set():
            child = self._child
            if child is not None:
                if not wait_for([child.sentinel], timeout=0.5):
                    continue                     # still serving (wake up now and then to see a stop)
                if self._stopping.is_set():
                    return
                lived = time.monotonic() - self._started_at
                cause = exit_cause(child.exit_code())
                child.stop(timeout=0.1)          # closes our end of its pipe
                with self._lock:
                    self._child = None
                delay = RESTART_DELAY_S if lived >= STABLE_AFTER_S else delay
                self.reason = (f"the 3D explorer's process {child.pid} ended ({cause}) after {lived:.0f} s; "
                               f"restarting in {delay:.1f} s")
                log.warning("%s", self.reason)
            if self._stopping.wait(delay):
                return
            try:
                new = self._start()
            except SceneStartError as err:
                delay = min(2 * delay, RESTART_DELAY_MAX_S)
                self.reason = f"the 3D explorer could not be restarted ({err}); next try in {delay:.1f} s"
                log.error("%s", self.reason)
                continue
            if self._stopping.is_set():
                new.stop()
                return
            with self._lock:
                self._child, self._started_at = new, time.monotonic()
            self.restarts += 1
            self.reason = None
            log.warning("3D explorer restarted on port %d (process %d, restart %d)", new.port, new.pid, self.restarts)
            delay = min(2 * delay, RESTART_DELAY_MAX_S)   # if it dies young again, wait longer

    def stop(self, timeout: float = STOP_TIMEOUT_S) -> None:
        """Stop supervising, then stop the child (if any)."""
        self._stopping.set()
        self._monitor.join(timeout + 1.0)
        with self._lock:
            child, self._child = self._child, None
        if child is not None:
            child.stop(timeout)
