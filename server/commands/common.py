"""Options and output shared by the commands: --scenario, --set, --json, tables."""
from __future__ import annotations

import os
import sys
import tempfile
import tomllib
from pathlib import Path

from cablelink.solver.parameter_table import PARAMETERS, RULES, rule_text
from cablelink.solver.errors import check_known
from cablelink.solver.parameters import MATERIALS, OVERRIDE_NAMES, ParameterError, Rig
from cablelink.solver.scenario import rig_from

from ..json_safe import json_text

#: the names ``--set`` takes: the rig's parameters, ``material`` and ``stations`` (as the API's ``params``)
SETTABLE = OVERRIDE_NAMES
#: how ``--set stations=...`` is written (docs/conventions.md, "Stations")
STATIONS_EXAMPLE = '[{kind = "point_mass", s = 0.15, m = 0.008}, {kind = "hinge", s = 0.3, k = 5.0}]'


def add_rig_options(parser):
    parser.add_argument("--scenario", "-s", metavar="S", help="scenario name (scenarios/) or TOML path")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter (docs/conventions.md): "
                             + "; ".join(f"{r.label} {rule_text(r, brief=True)}" for r in PARAMETERS)
                             + f"; material ({', '.join(MATERIALS)})"
                             + f"; stations, further located effects as a TOML list of tables: stations='{STATIONS_EXAMPLE}'")


def add_json_option(parser):
    parser.add_argument("--json", metavar="PATH", help="write the JSON answer to PATH ('-' for standard output)")


def parse_value(name: str, text: str):
    if name in RULES and RULES[name].kind is bool:
        low = text.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ParameterError(name, f"must be true or false, got {text!r}")
    if name == "material":
        return text.strip()
    if name == "stations":
        return parse_stations(text)
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(name, f"must be a number, got {text!r}") from None
    return value


def parse_stations(text: str) -> list:
    """``--set stations=TEXT``: a TOML inline list of tables, as a scenario's ``stations = [...]`` is written
    (``[]`` none), read by :mod:`tomllib`; a ParameterError naming ``--set stations`` when it is not one. Each
    station's kind and fields are the rig's to check (``stations[i].field``)."""
    try:
        value = tomllib.loads(f"stations = {text}")["stations"]
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("--set stations", f"must be a TOML list of tables, e.g. {STATIONS_EXAMPLE}; "
                                               f"got {text!r} ({err})") from None
    if not isinstance(value, list):
        raise ParameterError("--set stations", f"must be a TOML list of tables, e.g. {STATIONS_EXAMPLE}; got {text!r}")
    return value


def parse_sets(sets: list[str]) -> dict:
    out = {}
    for item in sets:
        if "=" not in item:
            raise ParameterError("--set", f"expected NAME=VALUE, got {item!r}")
        name, text = (s.strip() for s in item.split("=", 1))
        check_known([name], SETTABLE)
        out[name] = parse_value(name, text)
    return out


def rig_of(args) -> Rig:
    return rig_from(args.scenario, parse_sets(args.sets))


def write_atomic(path: str | os.PathLike, text: str):
    """Write ``text`` to a temporary file beside ``path`` and rename it: no partial file on a crash."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.", suffix=".tmp")
    try:
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
        except OSError as err:          # a full disk: name the file the user asked for
            raise OSError(err.errno, err.strerror or str(err), str(path)) from None
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)     # mkstemp makes 0600; an output file is the user's usual mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def emit_json(args, answer: dict) -> bool:
    """Write the answer where --json says; True if it went to standard output."""
    if not args.json:
        return False
    text = json_text(answer)
    if args.json == "-":
        sys.stdout.write(text + "\n")
        return True
    write_atomic(args.json, text + "\n")
    return False


def print_hints(hints: list[dict]) -> None:
    """The answer's hints (docs/conventions.md, "Hints and refusals") on standard error, one line each:
    the cause, what to do; so a piped table or JSON stays as it is."""
    for h in hints:
        print(f"cablelink: note: {h['cause']} {h['what_to_do']} (the equations: docs/conventions.md, "
              f"\"Hints and refusals\")", file=sys.stderr)


def table(headers: list[str], rows: list[list], fmt: str = "{:.6g}") -> str:
    cells = [[h for h in headers]] + [[c if isinstance(c, str) else fmt.format(c) for c in r] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
