"""The ``cablelink`` command line (CONVENTIONS.md).

Each command lives in ``server/commands/NAME.py`` with ``add_arguments(parser)``
and ``run(args) -> int``; its one-line help is in :data:`COMMANDS`. Only the
command that runs is imported (``cablelink --help`` imports none), so a
command pays only for its own imports. Bad input (a ParameterError, a usage mistake, a file that cannot be
read or written) exits with status 2 and one line that names the parameter or file and what is wrong, never
a traceback; any other exception is a bug: exit status 1, one line saying so, the traceback only with
``CABLELINK_DEBUG=1``.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import traceback

from cablelink.solver.errors import ParameterError, refusal     # (not solver.parameters: --help loads no numpy)

#: each command's one-line help (``cablelink --help``), in the order listed
COMMANDS = {
    "freq": "natural frequencies with and without cables (Eq. 35)",
    "sweep": "frequencies and chi over a range of one parameter",
    "simulate": "time simulation: manoeuvre, free vibration, cable tensions (Figs. 8-11)",
    "shape": "input shapers (ZV, ZVD, EI) from the model: design, residual vibration, robustness",
    "calibrate": "identify measured records and trace the residual to the missing effect",
    "serve": "REST API + static pages (--port) and the 3D explorer (--viser-port)",
}


#: set to 1 (any value but 0), an internal error prints its traceback to standard error after its one line
DEBUG_VARIABLE = "CABLELINK_DEBUG"


class UsageError(Exception):
    """A command-line mistake: reported on one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise UsageError(message)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or with ``only`` the options of that command alone (the others
    by name and help: their modules are not imported; ``only=""`` imports none)."""
    parser = _Parser(prog="cablelink", description="Single-link flexible manipulator with two cables (Tang et al. 2021)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, summary in COMMANDS.items():
        p = sub.add_parser(name, help=summary)
        if only is None or name == only:
            importlib.import_module(f"cablelink.server.commands.{name}").add_arguments(p)
    return parser


def command_of(argv: list[str]) -> str:
    """The command ``argv`` names (its first word that is not an option), "" if none: the one
    module :func:`main` imports. The top-level parser has no option taking a value, so the first
    such word is the command."""
    return next((a for a in argv if not a.startswith("-")), "")


#: commands whose linear algebra is many small matrices run with one BLAS thread unless the user set one:
#: OpenBLAS's threads only contend there. Measured 2026-12-16 on the 2 cores (medians): while other work
#: kept them busy (load 3.5-5), the bare numpy import took 0.165 s with its threads against 0.100 s with
#: one, ``simulate --modes 40`` 1.7 s against 0.34 s; on the quiet machine (load 1.1) both were equal.
#: ``calibrate`` keeps the threads (busy: 7.6 s with them against 10.9 s; quiet: 5.96 against 5.82 s),
#: and so does ``serve``, whose processes live long
ONE_BLAS_THREAD = ("freq", "sweep", "simulate", "shape")
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def pin_blas_threads(command: str) -> bool:
    """One BLAS thread for ``command`` if it is in :data:`ONE_BLAS_THREAD`, numpy is not loaded yet (the
    variables are read when it loads) and the user set none of :data:`BLAS_THREAD_VARIABLES`."""
    if command not in ONE_BLAS_THREAD or "numpy" in sys.modules or any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        return False
    for name in BLAS_THREAD_VARIABLES:
        os.environ[name] = "1"
    return True


class Terminated(BaseException):
    """SIGTERM (``docker stop``, a job scheduler): unwound like Ctrl-C, so temporary files are removed."""


def _terminate(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:      # (uvicorn, under `serve`, installs its own)
        try:
            signal.signal(signal.SIGTERM, _terminate)
        except ValueError:              # not the main thread (a test calling main): leave it
            pass
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        command = command_of(argv)
        pin_blas_threads(command)
        args = build_parser(only=command).parse_args(argv)
        return int(args.run(args) or 0)
    except UsageError as err:
        print(f"cablelink: error: {err}", file=sys.stderr)
    except ParameterError as err:
        print(f"cablelink: error: {refusal(err)}", file=sys.stderr)
    except OSError as err:
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        print(f"cablelink: error: {where}{err.strerror or err}", file=sys.stderr)
    except KeyboardInterrupt:
        print("cablelink: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("cablelink: terminated (SIGTERM); no partial output left", file=sys.stderr)
        return 143
    except Exception as err:            # not the input's fault: a bug, said as one (exit 1), never as bad input
        print(f"cablelink: internal error: {type(err).__name__}: {err} (a bug, not your input; "
              f"{DEBUG_VARIABLE}=1 shows the traceback)", file=sys.stderr)
        if os.environ.get(DEBUG_VARIABLE, "") not in ("", "0"):
            traceback.print_exc(file=sys.stderr)
        return 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
