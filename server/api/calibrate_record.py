"""POST /api/calibrate/record: calibrate on one record file as an instrument wrote it, the rig from a form.

A class measures a ruler with a phone (phyphox's CSV export) or an Arduino's serial log, and should
not have to write a manifest: the request carries the record, the rig (a scenario and overrides, as
``POST /api/frequencies``' ``params``) and what the record's columns are (``time_column``,
``signal_column``: a header name or a 0-based index; ``time_unit``; ``signal_scale``; ``quantity``).
The endpoint writes the manifest the CLI would take (:func:`record_manifest`), calibrates with it as
``POST /api/calibrate`` does, and answers the calibration, that manifest's text (``manifest_toml``,
offered for download: ``cablelink calibrate manifest.toml`` beside the record gives the same answer)
and the model's frequencies of the rig (``model_frequencies_hz``, to draw the identified modes over).
The record keys are the reader's (docs/conventions.md, "Records"); a key is written only when it is
not the reader's default, so a record in the project's own columns gives a manifest of the first
conventions.
"""
from __future__ import annotations

import json
import math
import re
import tempfile
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, File, Form, HTTPException, UploadFile
from pydantic import ValidationError

from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.parameters import INF_IS_NONE, PARAMETER_NAMES, ParameterError, Rig
from cablelink.solver.records import RECORD_COLUMNS

from ..json_safe import json_safe
from .calibrate import Effects, ModelFloor, _calibrate, _check_effects, _floor_arg, mark_flat_profiles
from .errors import schema_error_words
from .deps import off_process, rig_of
from .limits import MAX_UPLOAD_BYTES, heavy_job
from .schemas import ERRORS, SCENARIO_PATTERN, CalibrateRecordAnswer, RigParams

router = APIRouter(tags=["calibrate"])

#: the modes of the rig's model drawn under the identified ones
MODEL_MODES = 6
#: the name of the manifest the endpoint writes (and offers for download)
MANIFEST_NAME = "manifest.toml"
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")

RecordFile = Annotated[UploadFile, File(description="the record as the instrument wrote it (CSV, UFF 58, LabVIEW .lvm, "
                                                    f"a serial log); at most {MAX_UPLOAD_BYTES} bytes")]
Scenario = Annotated[str, Form(description="a shipped scenario name (GET /api/scenarios); empty: Table 1",
                               examples=["tang2021-steel"])]
Params = Annotated[str, Form(description="the rig's overrides over the scenario, as JSON: the `params` of POST "
                                         "/api/frequencies (material first, cables true or false)",
                             examples=['{"material": "steel", "L": 0.3, "mp": 0.02, "cables": false}'])]
Column = Annotated[str, Form(description="a column: its header name or its 0-based index; empty: the reader's default")]
TimeUnit = Annotated[str, Form(description="unit of the time column: s, ms, us or ns; empty: s")]
SignalScale = Annotated[str, Form(description="factor from the signal column's numbers to SI units; empty: 1")]
Quantity = Annotated[str, Form(description="what the signal measures: displacement, velocity, acceleration, strain; "
                                           "empty: displacement")]


def safe_record_name(name: str | None) -> str:
    """An uploaded file's name as a plain file name (a phone names its export ``Raw Data.csv``): every
    character but letters, digits, ``. _ -`` becomes ``_``, the suffix kept."""
    base = Path((name or "").replace("\\", "/")).name
    safe = _UNSAFE.sub("_", base).lstrip("._-") or "record"
    if safe == MANIFEST_NAME:
        safe = "record-" + safe
    return safe[-128:]


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return json.dumps(str(value))          # a TOML basic string: JSON's escapes are TOML's


def _toml_stations(stations) -> str:
    """Stations as a manifest's inline TOML list of tables (``inf`` for an infinite field, as ``--set`` takes it)."""
    return "[" + ", ".join("{" + ", ".join(f"{k} = {'inf' if v is None else _toml_value(v)}"
                                           for k, v in st.to_dict().items()) + "}" for st in stations) + "]"


def _column(text: str, field: str) -> int | str | None:
    text = text.strip()
    if not text:
        return None
    if text.isdigit():
        return int(text)
    if len(text) > 200:
        raise ParameterError(field, "must be a column's name (at most 200 characters) or its 0-based index")
    return text


def record_keys(time_column: str = "", signal_column: str = "", time_unit: str = "", signal_scale: str = "",
                quantity: str = "") -> dict:
    """The record keys of the form's column choices, only those that are not the reader's defaults
    (columns ``time_s`` and ``tip_m``, seconds, scale 1, displacement)."""
    keys: dict = {}
    tcol, scol = _column(time_column, "time_column"), _column(signal_column, "signal_column")
    if tcol is not None and tcol != RECORD_COLUMNS[0]:
        keys["time_column"] = tcol
    if scol is not None and scol != RECORD_COLUMNS[1]:
        keys["signal_column"] = scol
    unit = time_unit.strip()
    if unit and unit != "s":
        keys["time_unit"] = unit
    scale_text = signal_scale.strip()
    if scale_text:
        try:
            scale = float(scale_text)
        except ValueError:
            raise ParameterError("signal_scale", f"must be a number, got {scale_text!r}") from None
        if not math.isfinite(scale) or scale == 0:
            raise ParameterError("signal_scale", f"must be a finite number other than 0, got {scale_text}")
        if scale != 1:
            keys["signal_scale"] = scale
    q = quantity.strip()
    if q and q != "displacement":
        keys["quantity"] = q
    return keys


def form_rig(scenario: str, params: str) -> tuple[str | None, Rig, dict]:
    """The form's scenario (None: Table 1), its rig and the overrides that differ from the scenario's rig
    (the manifest's ``[params]``; ``material`` resolved into ``EI``). Errors name ``scenario`` or the parameter."""
    name = scenario.strip() or None
    if name is not None and not re.match(SCENARIO_PATTERN, name):
        raise ParameterError("scenario", f"must be a shipped scenario name, got {name!r}")
    try:
        overrides = RigParams.model_validate_json(params.strip() or "{}").overrides()
    except ValidationError as err:
        e = err.errors()[0]
        if isinstance((e.get("ctx") or {}).get("error"), ParameterError):     # a station's request range
            raise e["ctx"]["error"] from None
        field = next((p for p in reversed(e.get("loc", ())) if isinstance(p, str)), "params")
        raise ParameterError(field, schema_error_words(["params", *e.get("loc", ())], field, e)[1]) from None
    base = rig_of(name, {})
    rig = rig_of(name, overrides)
    changed = {n: getattr(rig, n) for n in PARAMETER_NAMES
               if n != "cables" and getattr(rig, n) != getattr(base, n)}
    if rig.stations != base.stations:       # the further stations (docs/conventions.md, "Stations")
        changed["stations"] = rig.stations
    return name, rig, changed


def record_manifest(scenario: str | None, rig: Rig, changed: dict, file_name: str, keys: dict) -> str:
    """The manifest of one record (docs/conventions.md, "Measurement manifest"): the scenario, the parameters
    that differ from it, the record with its cables and column keys. A TOML text the CLI takes."""
    lines = ["# written by cablelink's calibration page (POST /api/calibrate/record): the record and its rig",
             f"title = {_toml_value('calibration of ' + file_name)}"]
    if scenario is not None:
        lines.append(f"scenario = {_toml_value(scenario)}")
    if changed:
        lines.append("")
        lines.append("[params]")
        for n, v in changed.items():
            if n == "stations":
                lines.append(f"stations = {_toml_stations(v)}")
                continue
            lines.append(f"{n} = {'inf' if n in INF_IS_NONE and math.isinf(v) else _toml_value(float(v))}")
    lines += ["", "[[record]]", f"name = {_toml_value(Path(file_name).stem or 'record')}",
              f"file = {_toml_value(file_name)}", f"cables = {_toml_value(bool(rig.cables))}"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


def _renamed(err: ParameterError, keys: dict) -> ParameterError:
    """A reader's error on a key this endpoint wrote, named by the form's field (``time_unit``, ...)."""
    for key in keys:
        if err.name.endswith("." + key) or err.name == key:
            return ParameterError(key, err.reason)
    if err.name.startswith(MANIFEST_NAME):
        return ParameterError("record", f"{err.name}: {err.reason}")
    return err


def compute(folder: Path, effects: str, model_floor_pct: str | None, rig: Rig, keys: dict) -> dict:
    """The calibration of the written manifest (in a worker process), the model's frequencies beside it."""
    try:
        answer = _calibrate(folder / MANIFEST_NAME, effects, model_floor_pct=model_floor_pct)
    except ParameterError as err:
        raise _renamed(err, keys) from None
    answer["model_frequencies_hz"] = natural_frequencies(rig, MODEL_MODES).tolist()
    return json_safe(mark_flat_profiles(answer))


@router.post("/calibrate/record", operation_id="calibrate_record", response_model=CalibrateRecordAnswer,
             responses={**ERRORS, 413: {"description": "upload too large"}},
             summary="Calibrate on one record file with the rig and its columns from a form (no manifest to write)")
async def calibrate_record(record: RecordFile, scenario: Scenario = "", params: Params = "{}",
                           time_column: Column = "", signal_column: Column = "", time_unit: TimeUnit = "",
                           signal_scale: SignalScale = "", quantity: Quantity = "", effects: Effects = "auto",
                           model_floor_pct: ModelFloor = "") -> dict:
    """The `cablelink calibrate` JSON of the manifest this request makes (`manifest_toml`, the same answer from
    the CLI), and `model_frequencies_hz`: the rig's first modes, with the cables as the form says."""
    _check_effects(effects)
    floor = _floor_arg(model_floor_pct)
    name, rig, changed = form_rig(scenario, params)
    keys = record_keys(time_column, signal_column, time_unit, signal_scale, quantity)
    file_name = safe_record_name(record.filename)
    manifest = record_manifest(name, rig, changed, file_name, keys)
    data = await record.read()
    if len(data) > MAX_UPLOAD_BYTES:
        raise HTTPException(status_code=413, detail=f"uploads larger than {MAX_UPLOAD_BYTES} bytes")
    if not data.strip():
        raise ParameterError("record", "is empty")
    with heavy_job(), tempfile.TemporaryDirectory(prefix="cablelink-upload-") as tmp:
        folder = Path(tmp)
        (folder / file_name).write_bytes(data)
        (folder / MANIFEST_NAME).write_text(manifest)
        answer = await off_process(compute, folder, effects, None if floor is None else model_floor_pct, rig, keys)
    return {**answer, "manifest_toml": manifest, "record_file": file_name}
