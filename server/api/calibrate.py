"""POST /api/calibrate: upload a measurement manifest and its records, get the calibration (issue 4).

The files are written into a fresh temporary directory that is always
removed; a file name with a path separator (or ``..``) is refused, so the
manifest's records can only be the uploaded files.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, File, Form, HTTPException, UploadFile
from fastapi.responses import HTMLResponse

from cablelink.solver.calibration import DEFAULT_MODEL_FLOOR_PCT, calibrate_manifest, check_model_floor
from cablelink.solver.calibration.located import flat_profiles
from cablelink.solver.parameters import ParameterError

from ..reports.calibration import calibration_html

from ..json_safe import json_safe
from .deps import off_process
from .limits import MAX_UPLOAD_BYTES, MAX_UPLOAD_FILES, heavy_job
from .schemas import ERRORS, PAGE_ERRORS, CalibrateAnswer

router = APIRouter(tags=["calibrate"])

_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$")
_EFFECTS = re.compile(r"^[A-Za-z0-9_,]{1,200}$")

Manifest = Annotated[UploadFile, File(description="the measurement manifest (TOML, CONVENTIONS.md)")]
Records = Annotated[list[UploadFile], File(description=f"the record files it names (CSV or UFF 58); at most {MAX_UPLOAD_FILES}, "
                                                       f"{MAX_UPLOAD_BYTES} bytes in all")]
Effects = Annotated[str, Form(description="auto, none, or effect names separated by commas", examples=["auto"])]
ModelFloor = Annotated[str, Form(description="relative model-error floor added to every frequency's standard error [%], "
                                             f"0 <= floor < 100; empty: the manifest's model_floor_pct, else "
                                             f"{DEFAULT_MODEL_FLOOR_PCT}", examples=[""])]


def _check_name(name: str | None, field: str) -> str:
    name = name or ""
    if "/" in name or "\\" in name or name in (".", "..") or not _SAFE_NAME.match(name):
        raise ParameterError(field, f"file name {name!r} is not a plain name (letters, digits, . _ -; no path separators)")
    return name


async def _save(tmp: Path, manifest: UploadFile, records: list[UploadFile]) -> Path:
    if len(records) > MAX_UPLOAD_FILES:
        raise ParameterError("records", f"{len(records)} files is over the limit {MAX_UPLOAD_FILES}")
    total = 0
    paths = []
    for field, up in [("manifest", manifest)] + [("records", r) for r in records]:
        name = _check_name(up.filename, field)
        data = await up.read()
        total += len(data)
        if total > MAX_UPLOAD_BYTES:
            raise HTTPException(status_code=413, detail=f"uploads larger than {MAX_UPLOAD_BYTES} bytes")
        path = tmp / name
        if path.exists():
            raise ParameterError(field, f"file name {name!r} is uploaded twice")
        path.write_bytes(data)
        paths.append(path)
    return paths[0]


def _effects_arg(effects: str):
    names = [e.strip() for e in effects.split(",") if e.strip()]
    if not names or names == ["auto"]:
        return "auto"
    return names[0] if len(names) == 1 else names


def _floor_arg(model_floor_pct: str | None):
    text = (model_floor_pct or "").strip()
    return None if not text else check_model_floor(text, "model_floor_pct")


def _calibrate(manifest_path: Path, effects: str, return_records: bool = False, model_floor_pct: str | None = None):
    """The manifest's records are confined to the upload folder."""
    try:
        return calibrate_manifest(str(manifest_path), _effects_arg(effects), confine=True, return_records=return_records,
                                  model_floor_pct=_floor_arg(model_floor_pct))
    except ParameterError as err:
        if err.name.lstrip("-") == "effects":
            raise ParameterError("effects", err.reason) from None
        raise


def mark_flat_profiles(answer: dict) -> dict:
    """The API's answer: each located candidate's ``profile`` gains ``flat`` (true when the data do not locate
    the effect: no station is a minimum; :func:`solver.calibration.located.flat_profiles`)."""
    flat = flat_profiles(answer)
    for c in answer.get("candidates", []):
        if c.get("profile"):
            c["profile"]["flat"] = flat[str(c.get("effect"))]
    return answer


def compute(manifest_path: Path, effects: str, model_floor_pct: str | None = None) -> dict:
    return json_safe(mark_flat_profiles(_calibrate(manifest_path, effects, model_floor_pct=model_floor_pct)))


def report_html(manifest_path: Path, effects: str, model_floor_pct: str | None = None) -> str:
    answer, records = _calibrate(manifest_path, effects, return_records=True, model_floor_pct=model_floor_pct)
    return calibration_html(answer, records)


def _check_effects(effects: str):
    if not _EFFECTS.match(effects):
        raise ParameterError("effects", f"must be auto, none or effect names separated by commas, got {effects!r}")


@router.post("/calibrate", operation_id="calibrate", response_model=CalibrateAnswer,
             responses={**ERRORS, 413: {"description": "uploads too large"}},
             summary="Calibrate the model on measured frequencies (multipart upload)")
async def calibrate(manifest: Manifest, records: Records = [], effects: Effects = "auto",
                    model_floor_pct: ModelFloor = "") -> dict:
    """The `cablelink calibrate` JSON: the verdict (explained or not), the chosen effect, its parameters,
    errors before and after, the candidates and what to measure next."""
    _check_effects(effects)
    _floor_arg(model_floor_pct)
    with heavy_job(), tempfile.TemporaryDirectory(prefix="cablelink-upload-") as tmp:
        path = await _save(Path(tmp), manifest, records)
        return await off_process(compute, path, effects, model_floor_pct)


@router.post("/calibrate/report", operation_id="calibrate_report", response_model=None, response_class=HTMLResponse,
             responses={200: {"description": "a self-contained HTML page"},
                        **PAGE_ERRORS, 413: {"description": "uploads too large"}},
             summary="The same calibration as an HTML before/after report")
async def calibrate_report(manifest: Manifest, records: Records = [], effects: Effects = "auto",
                           model_floor_pct: ModelFloor = "") -> HTMLResponse:
    _check_effects(effects)
    _floor_arg(model_floor_pct)
    with heavy_job(), tempfile.TemporaryDirectory(prefix="cablelink-upload-") as tmp:
        path = await _save(Path(tmp), manifest, records)
        return HTMLResponse(await off_process(report_html, path, effects, model_floor_pct))
