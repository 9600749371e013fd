"""The ``cablelink`` command line (CONVENTIONS.md).

Each command lives in ``server/commands/NAME.py`` with ``add_parser(sub)``
and ``run(args) -> int``. Bad input exits with status 2 and one line that
names the parameter or file and what is wrong, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import signal
import sys

from cablelink.solver.parameters import ParameterError

COMMANDS = ("freq", "sweep", "simulate", "shape", "calibrate", "serve")


class UsageError(Exception):
    """A command-line mistake: reported on one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cablelink", description="Single-link flexible manipulator with two cables (Tang et al. 2021)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"cablelink.server.commands.{name}").add_parser(sub)
    return parser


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
        args = build_parser().parse_args(argv)
        return int(args.run(args) or 0)
    except UsageError as err:
        print(f"cablelink: error: {err}", file=sys.stderr)
    except ParameterError as err:
        print(f"cablelink: error: {err.name}: {err.reason}", file=sys.stderr)
    except OSError as err:
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        print(f"cablelink: error: {where}{err.strerror or err}", file=sys.stderr)
    except ArithmeticError as err:      # extreme numbers that slipped past validation
        print(f"cablelink: error: values out of range ({err})", file=sys.stderr)
    except KeyboardInterrupt:
        print("cablelink: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("cablelink: terminated (SIGTERM); no partial output left", file=sys.stderr)
        return 143
    return 2


if __name__ == "__main__":
    sys.exit(main())
