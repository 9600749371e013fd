"""A measurement manifest (TOML) read in steps: the table and its keys, the scenario's rig, the ``[params]``,
then each ``[[record]]``: its keys, name, cables, rig, material, and its file or list of frequencies; the
model-error floor last (docs/conventions.md, "Measurement manifest")."""
from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model_floor import check_model_floor
from ..parameters import MATERIALS, ParameterError, Rig, check_number
from ..scenario import _NAME as _SCENARIO_NAME
from ..scenario import load_scenario
from ..timebase import fit_time_base
from .files import read_text
from .keys import RIG_PARAMS, check_params, check_span, list_record, reading_keys, record_options
from .reading import read_record
from .record import DEFAULT_LIST_SE_PCT, Manifest, Record

__all__ = ["MANIFEST_KEYS", "RECORD_KEYS", "FILE_ONLY_KEYS", "ManifestContext", "load_manifest", "parse_manifest",
           "manifest_table", "confined", "scenario_rig", "record_tables", "check_record_keys", "record_name",
           "record_cables", "record_rig", "record_material", "file_record", "parse_record", "manifest_floor"]

#: the keys a manifest's top level may hold (``model_floor_pct``: calibration's relative model-error floor [%],
#: checked by :func:`solver.model_floor.check_model_floor`)
MANIFEST_KEYS = {"title", "source", "scenario", "params", "record", "description", "model_floor_pct"}
#: the keys a ``[[record]]`` may hold
RECORD_KEYS = {"name", "file", "frequencies_hz", "frequencies_se_hz", "damping_ratio", "cables", "params",
               "material", "description", "quantity", "t_start", "t_end", "fmin", "fmax", "max_modes",
               "time_column", "signal_column", "time_unit", "signal_scale", "clip_range"}
#: the keys of a record file only (refused beside ``frequencies_hz``)
FILE_ONLY_KEYS = ("quantity", "t_start", "t_end", "fmin", "fmax", "max_modes", "time_column", "signal_column",
                  "time_unit", "signal_scale", "clip_range")
#: the parameters a record needs when no scenario gives a base rig (without cables, no D and no k)
NEEDED_WITHOUT_SCENARIO = ("EI", "rho", "L", "mp", "Jp")
NEEDED_FOR_CABLES = ("D", "k")


def load_manifest(path, *, confine: bool = True, check_length: bool = True,
                  list_se_pct: float = DEFAULT_LIST_SE_PCT) -> Manifest:
    """The manifest at ``path`` with every record read and checked.

    ``confine`` (default) refuses record and scenario paths outside the
    manifest's folder; pass ``confine=False`` only for trusted local files.
    """
    path = Path(path)
    label = path.name
    text = read_text(path, label)
    return parse_manifest(text, path.parent, label=label, confine=confine, check_length=check_length, path=path,
                          list_se_pct=list_se_pct)


@dataclass(frozen=True)
class ManifestContext:
    """What every record of one manifest is read with."""

    label: str
    base: Path
    confine: bool
    check_length: bool
    list_se_pct: float
    common: dict                      # the manifest's [params] (without cables)
    default_cables: bool | None       # the manifest's [params] cables
    base_rig: Rig | None              # the scenario's rig


def parse_manifest(text: str, base_dir, *, label: str = "manifest.toml", confine: bool = True,
                   check_length: bool = True, path=None, list_se_pct: float = DEFAULT_LIST_SE_PCT) -> Manifest:
    """The manifest in ``text`` (record paths relative to ``base_dir``), every record read and checked: the
    steps below, in order; the first problem is a ParameterError naming its key (``label:record[2].params.EI``)."""
    if not (isinstance(list_se_pct, (int, float)) and 0 < list_se_pct < 100):
        raise ParameterError("list_se_pct", f"must be between 0 and 100 %, got {list_se_pct!r}")
    base = Path(base_dir)
    data = manifest_table(text, label)
    scenario = data.get("scenario")
    base_rig = scenario_rig(scenario, base, label, confine)
    common = check_params(data.get("params", {}), f"{label}:params", allow_cables=True)
    default_cables = common.pop("cables", None)       # [params] cables: every record's unless it says its own
    context = ManifestContext(label, base, confine, check_length, list_se_pct, common, default_cables, base_rig)
    records: list[Record] = []
    for i, table in enumerate(record_tables(data, label), start=1):
        records.append(parse_record(table, i, context, {r.name for r in records}))
    return Manifest(path=Path(path) if path else None, title=str(data.get("title", label)), scenario=scenario,
                    records=tuple(records), params=common, model_floor_pct=manifest_floor(data, label))


def manifest_table(text: str, label: str) -> dict:
    """The manifest's TOML as a dict, its top-level keys among :data:`MANIFEST_KEYS`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(label, f"is not valid TOML ({err})") from None
    for key in data:
        if key not in MANIFEST_KEYS:
            raise ParameterError(f"{label}:{key}", f"unknown key (known: {', '.join(sorted(MANIFEST_KEYS))})")
    return data


def confined(base: Path, rel: str, where: str, confine: bool) -> Path:
    """The path ``rel`` of a manifest in ``base``; with ``confine``, refused when it is absolute or leaves
    ``base`` (``..``, a symbolic link out)."""
    p = Path(rel)
    if not confine:
        return p if p.is_absolute() else base / p
    if p.is_absolute() or p.drive or str(rel).startswith(("/", "\\", "~")):
        raise ParameterError(where, f"{rel!r} is an absolute path; record files must lie in the manifest's folder")
    full = (base / p)
    try:
        resolved = full.resolve()
        root = base.resolve()
    except (OSError, RuntimeError) as err:
        raise ParameterError(where, f"{rel!r} cannot be resolved ({err})") from None
    if ".." in p.parts or not resolved.is_relative_to(root):
        raise ParameterError(where, f"{rel!r} leaves the manifest's folder")
    return full


def scenario_rig(scenario, base: Path, label: str, confine: bool) -> Rig | None:
    """The rig of the manifest's ``scenario`` (a shipped name, else a file beside the manifest), None without;
    a problem of the scenario is named under ``label:scenario``."""
    if scenario is None:
        return None
    where = f"{label}:scenario"
    if not isinstance(scenario, str) or not scenario:
        raise ParameterError(where, "must be a scenario name or a path")
    try:
        if not _SCENARIO_NAME.match(scenario):
            return load_scenario(str(confined(base, scenario, where, confine))).rig
        try:
            return load_scenario(scenario, allow_path=False).rig
        except ParameterError:
            if not (base / f"{scenario}").is_file():
                raise
            return load_scenario(str(confined(base, scenario, where, confine))).rig
    except ParameterError as err:
        if err.name.startswith(label):
            raise
        raise ParameterError(where, f"{err.name}: {err.reason}") from None


def record_tables(data: dict, label: str) -> list:
    """The manifest's ``[[record]]`` tables, at least one."""
    recs = data.get("record")
    if not recs:
        raise ParameterError(f"{label}:record", "no [[record]] tables")
    if not isinstance(recs, list):
        raise ParameterError(f"{label}:record", "must be an array of tables ([[record]])")
    return recs


def check_record_keys(r, where: str) -> None:
    """A record is a table whose keys are among :data:`RECORD_KEYS` (a rig parameter belongs in its
    ``[record.params]``)."""
    if not isinstance(r, dict):
        raise ParameterError(where, "must be a table")
    for key in r:
        if key not in RECORD_KEYS:
            if key in RIG_PARAMS:
                raise ParameterError(f"{where}.{key}", "parameters go in [record.params]")
            near = difflib.get_close_matches(key, list(RECORD_KEYS), n=1, cutoff=0.6)
            hint = f"did you mean {near[0]}? " if near else ""
            raise ParameterError(f"{where}.{key}", f"unknown key ({hint}known: {', '.join(sorted(RECORD_KEYS))})")


def record_name(r: dict, where: str, i: int, taken) -> str:
    """The record's ``name`` (default ``record-i``), not one of the names ``taken`` by the records before it."""
    name = r.get("name", f"record-{i}")
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"{where}.name", "must be a non-empty string")
    if name in taken:
        raise ParameterError(f"{where}.name", f"duplicate record name {name!r}")
    return name


def record_cables(r: dict, where: str, default_cables: bool | None, base_rig: Rig | None) -> bool:
    """Whether the record's cables are on: its own ``cables``, else the manifest's ``[params]``, else the
    scenario's."""
    if "cables" in r:
        cables = r["cables"]
    elif default_cables is not None:
        cables = default_cables
    elif base_rig is None:
        raise ParameterError(f"{where}.cables", "missing (cables = true or false, in the record or in "
                                                "[params]) and no scenario to take it from")
    else:
        cables = base_rig.cables
    if not isinstance(cables, bool):
        raise ParameterError(f"{where}.cables", f"must be true or false, got {cables!r}")
    return cables


def record_rig(r: dict, where: str, common: dict, cables: bool, base_rig: Rig | None) -> Rig:
    """The record's rig: its ``[record.params]`` over the manifest's ``[params]`` over the scenario's rig;
    without a scenario every needed parameter must be given."""
    values = {**common, **check_params(r.get("params", {}), f"{where}.params")}
    if base_rig is None:
        needed = NEEDED_WITHOUT_SCENARIO + (NEEDED_FOR_CABLES if cables else ())
        missing = [n for n in needed if n not in values]
        if missing:
            raise ParameterError(f"{where}.params.{missing[0]}",
                                 f"missing: no scenario and not given in [params] or [record.params] "
                                 f"(missing: {', '.join(missing)})")
    try:
        return Rig.from_dict({**values, "cables": cables}, base=base_rig or Rig())
    except ParameterError as err:
        raise ParameterError(f"{where}.params.{err.name}", err.reason) from None


def record_material(r: dict, where: str) -> str | None:
    """The record's ``material`` (one of the library's), None when it gives none."""
    material = r.get("material")
    if material is not None and material not in MATERIALS:
        raise ParameterError(f"{where}.material", f"unknown material {material!r} (known: {', '.join(MATERIALS)})")
    return material


def file_record(r: dict, where: str, name: str, rig: Rig, material: str | None, i: int, context: ManifestContext) -> Record:
    """A record of a file: read by its keys (:func:`~.reading.read_record`), its window and band checked
    against its samples, and (``check_length``) at least two cycles of the model's lowest frequency long."""
    rel = r["file"]
    if not isinstance(rel, str) or not rel:
        raise ParameterError(f"{where}.file", "must be a file name")
    fp = confined(context.base, rel, f"{where}.file", context.confine)
    t, y, reading = read_record(fp, rel, where, **reading_keys(r, where))
    opts = record_options(r, where, t)
    if context.check_length:
        lo = opts["t_start"] if opts["t_start"] is not None else t[0]
        hi = opts["t_end"] if opts["t_end"] is not None else t[-1]
        check_span(np.array([lo, hi]), rig, rel)
    return Record(name=name, rig=rig, source=rel, time_s=t, tip_m=y, material=material, index=i,
                  time_base=fit_time_base(t), reading=reading, **opts)


def parse_record(r, i: int, context: ManifestContext, taken) -> Record:
    """The ``i``-th ``[[record]]`` (1-based) of the manifest, its name not among those ``taken``."""
    where = f"{context.label}:record[{i}]"
    check_record_keys(r, where)
    name = record_name(r, where, i, taken)
    cables = record_cables(r, where, context.default_cables, context.base_rig)
    rig = record_rig(r, where, context.common, cables, context.base_rig)
    material = record_material(r, where)
    if ("file" in r) == ("frequencies_hz" in r):
        raise ParameterError(where, "needs exactly one of file or frequencies_hz")
    if "file" in r:
        return file_record(r, where, name, rig, material, i, context)
    for key in FILE_ONLY_KEYS:
        if key in r:
            raise ParameterError(f"{where}.{key}", "applies to a record file only, not to frequencies_hz")
    return list_record(r, where, name, rig, material, i, context.list_se_pct)


def manifest_floor(data: dict, label: str) -> float | None:
    """The manifest's ``model_floor_pct`` [%] checked, None when it gives none."""
    if "model_floor_pct" not in data:
        return None
    where = f"{label}:model_floor_pct"
    return check_model_floor(check_number(where, data["model_floor_pct"]), where)
