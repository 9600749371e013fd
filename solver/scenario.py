"""Scenario files ``scenarios/NAME.toml`` (CONVENTIONS.md).

A scenario has a ``title``, a ``source`` and a ``[rig]`` table of parameters;
optional tables (``[manoeuvre]``, ``[damping]``, ...) belong to the simulator.
Names are looked up in the folder named by ``CABLELINK_SCENARIOS`` or the
project's ``scenarios/``; a name is letters, digits, ``-`` and ``_`` only, so
it can never walk out of that folder.
"""
from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from .parameters import ParameterError, Rig

__all__ = ["Scenario", "load_scenario", "scenario_names", "scenario_dir", "rig_from"]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")


_SHIPPED = Path(__file__).resolve().parent.parent / "scenarios"


def scenario_dir() -> Path:
    env = os.environ.get("CABLELINK_SCENARIOS")
    return Path(env) if env else _SHIPPED


@dataclass(frozen=True)
class Scenario:
    name: str
    title: str
    source: str
    rig: Rig
    tables: dict = field(default_factory=dict)   # every other table of the file (simulator, ...)
    path: Path | None = None


def scenario_names() -> list[str]:
    """Names of the shipped scenarios that have a ``[rig]`` table."""
    names = []
    for p in sorted(scenario_dir().glob("*.toml")):
        try:
            if "rig" in tomllib.loads(p.read_text()):
                names.append(p.stem)
        except (OSError, tomllib.TOMLDecodeError):
            continue
    return names


def _resolve(name_or_path: str, allow_path: bool) -> Path:
    if _NAME.match(name_or_path):
        p = scenario_dir() / f"{name_or_path}.toml"
        if p.is_file():
            return p
        if not allow_path:
            raise ParameterError("scenario", f"unknown scenario {name_or_path!r} (known: {', '.join(scenario_names())})")
    if allow_path:
        p = Path(name_or_path)
        if p.is_file():
            return p
    known = ", ".join(scenario_names())
    raise ParameterError("scenario", f"unknown scenario {name_or_path!r} (known: {known})")


def load_scenario(name_or_path: str, *, allow_path: bool = True) -> Scenario:
    """The scenario of that name, or (``allow_path``) of that TOML file."""
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ParameterError("scenario", "must be a non-empty name")
    path = _resolve(name_or_path, allow_path)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError as err:
        raise ParameterError("scenario", f"{path}: cannot be read ({err.strerror})") from None
    return _parse(path, stamp)


@lru_cache(maxsize=256)
def _parse(path: Path, stamp: int) -> Scenario:
    """A scenario file parsed once per modification (the API reads one on every request).
    The answer is shared: treat its ``tables`` as read-only."""
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("scenario", f"{path}: not valid TOML ({err})") from None
    except OSError as err:
        raise ParameterError("scenario", f"{path}: cannot be read ({err.strerror})") from None
    if "rig" not in data or not isinstance(data["rig"], dict):
        raise ParameterError("scenario", f"{path}: has no [rig] table")
    try:
        rig = Rig.from_dict(data["rig"])
    except ParameterError as err:
        raise ParameterError(err.name, f"{path} [rig]: {err.reason}") from None
    tables = {k: v for k, v in data.items() if k not in ("title", "source", "rig")}
    return Scenario(name=path.stem, title=str(data.get("title", path.stem)), source=str(data.get("source", "")),
                    rig=rig, tables=tables, path=path)


def rig_from(scenario: str | None = None, overrides: dict | None = None, *, allow_path: bool = True) -> Rig:
    """Table 1 (or the scenario's rig) with ``overrides`` applied.

    ``overrides`` may hold ``material`` (steel, copper, aluminium): EI scaled
    by E/E_steel as in the paper, applied before the other overrides.
    """
    from .parameters import with_material

    rig = load_scenario(scenario, allow_path=allow_path).rig if scenario else Rig()
    overrides = dict(overrides or {})
    material = overrides.pop("material", None)
    if material is not None:
        rig = with_material(rig, material)
    return Rig.from_dict(overrides, base=rig)
