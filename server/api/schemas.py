"""Pydantic request and answer models of the REST API, one family per resource.

Parameter *domains* (EI > 0, ...) are the solver's: :class:`solver.parameters.Rig`
validates them and its ``ParameterError`` becomes a 422 naming the field.
Here live the shapes, the types and the API's size limits.
"""
from __future__ import annotations

import dataclasses
import json
from typing import Annotated, Any, Literal, Optional, get_type_hints

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool, WithJsonSchema, create_model
from pydantic.fields import FieldInfo

from cablelink.solver.frequencies import NONDIMENSIONAL_PARAMETERS, SWEEP_PARAMETERS
from cablelink.solver.parameter_table import PARAMETERS, ParameterRule, rule_text
from cablelink.solver.parameters import INF_IS_NONE, MATERIALS, ParameterError, check_number
from cablelink.solver.stations import STATION_KINDS
from cablelink.solver.simulation.options import DRIVES, SimulationOptions

from .limits import (MAX_FRAME_FPS, MAX_MODES, MAX_SIM_DURATION_S, MAX_SIM_FS_HZ, MAX_STATIONS, MAX_SWEEP_CELLS,
                     MAX_SWEEP_POINTS, MIN_SIM_STEP_S)

SCENARIO_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
ScenarioName = Field(None, pattern=SCENARIO_PATTERN, description="a shipped scenario name (see GET /api/scenarios); never a path",
                     examples=["tang2021-steel"])

# --------------------------------------------------------------------------- common


class _RigParamsBase(BaseModel):
    """Overrides of the scenario's (or Table 1's) parameters, SI units (CONVENTIONS.md); null = not given,
    except k_hub (null = clamped) and k_s (null = intact). The API bounds (wider than any rig) keep denormals and
    absurd magnitudes out of the solver; the physics (a pretension past buckling) can still refuse a rig, with a 422.
    Every parameter field is generated from the one table of rules (solver/parameter_table.py)."""

    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [{"k": 3700, "material": "copper"}]})

    def overrides(self) -> dict:
        """Only the fields the client sent; null means "not given", except ``k_hub: null`` (clamped) and
        ``k_s: null`` (intact)."""
        return {k: v for k, v in self.model_dump(exclude_unset=True).items() if v is not None or k in INF_IS_NONE}


def _rig_field(rule: ParameterRule) -> tuple[Any, Any]:
    """The request field of one rule: optional (null = not given, or the rule's meaning of inf), its description
    the table's meaning, unit and rule, its bounds the table's ``request_range``."""
    if rule.kind is bool:
        return Optional[StrictBool], Field(None, description=f"{rule.meaning} (true or false; 0 and 1 are refused)")
    if rule.kind is not float:
        raise TypeError(f"{rule.name}: no request field for a parameter of kind {rule.kind.__name__}")
    low, high = rule.request_range or (None, None)
    extra: dict[str, Any] = {} if rule.example is None else {"examples": [rule.example]}
    return Optional[float], Field(None, ge=low, le=high, allow_inf_nan=False,
                                  description=f"{rule.meaning} [{rule.unit}], {rule_text(rule)}", **extra)


def check_station_ranges(stations: list) -> list:
    """Every number of ``stations`` (a request's list of station tables) within its field's API
    ``request_range`` (:class:`solver.stations.FieldRule`), or a ParameterError naming ``stations[i].field``
    (i from 1, as the rig names them): the rig's own refusal when the value is outside the field's domain (the
    CLI's words), else the request range, as :func:`server.api.errors.schema_error_words` says it for a flat
    parameter. Everything else about a station (its kind, its keys, ``s`` within the link) the rig checks."""
    for i, station in enumerate(stations, start=1):
        kind = station.get("kind") if isinstance(station, dict) else None
        if not isinstance(kind, str) or kind not in STATION_KINDS:
            continue
        for rule in STATION_KINDS[kind].FIELDS:
            value = station.get(rule.name)
            if rule.request_range is None or isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            name = f"stations[{i}].{rule.name}"
            value = check_number(name, value, **rule.number)
            low, high = rule.request_range
            if not low <= value <= high:
                raise ParameterError(name, f"must be from {low:g} to {high:g} in an API request, got {value:g}")
    return stations


#: a station list as ``GET /api/frequencies`` takes it, in its refusal
STATIONS_QUERY_EXAMPLE = '[{"kind": "point_mass", "s": 0.15, "m": 0.008}]'
#: the longest ``stations`` text a query takes: MAX_STATIONS stations of 200 characters each
MAX_STATIONS_QUERY_CHARS = 200 * MAX_STATIONS


_JSON_KINDS = {dict: "an object", str: "a string", int: "a number", float: "a number", bool: "true or false",
               type(None): "null"}


def _not_a_json_number(constant: str):
    raise ValueError(f"{constant} is not a JSON number")


def stations_from_query(text: str) -> list | None:
    """The ``stations`` of a query string (``GET /api/frequencies?stations=...``): JSON text of the list
    ``params.stations`` takes in a POST body (NaN and Infinity refused, as JSON has them not; a field's null = an
    intact hinge; ``null`` alone: not given, None), at most MAX_STATIONS, its numbers within their request ranges (:func:`check_station_ranges`).
    Anything else is a ParameterError naming ``stations`` (the rig names a bad station ``stations[i].field``)."""
    words = f"must be a JSON list of station objects, e.g. {STATIONS_QUERY_EXAMPLE}"
    try:
        value = json.loads(text, parse_constant=_not_a_json_number)
    except ValueError as err:        # json.JSONDecodeError is one, and the constants refused above
        raise ParameterError("stations", f"{words} (not JSON: {err})") from None
    if value is None:                # null: not given, as in a POST body
        return None
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        got = "a list of other values" if isinstance(value, list) else _JSON_KINDS.get(type(value), "another value")
        raise ParameterError("stations", f"{words}, got {got}")
    if len(value) > MAX_STATIONS:
        raise ParameterError("stations", f"at most {MAX_STATIONS} stations in a request, got {len(value)}")
    return check_station_ranges(value)


def _station_schema(kind) -> dict:
    """The documented JSON schema of one station of ``kind`` (:data:`solver.stations.STATION_KINDS`): its
    ``kind``, its fields with their units, meanings and request ranges, ``null`` where inf is allowed."""
    properties: dict[str, Any] = {"kind": {"type": "string", "enum": [kind.kind]}}
    for rule in kind.FIELDS:
        number: dict[str, Any] = {"type": "number", "description": f"{rule.meaning} [{rule.unit}]"}
        if rule.request_range is not None:
            number["minimum"], number["maximum"] = rule.request_range
        properties[rule.name] = ({"anyOf": [number, {"type": "null"}], "description": f"{rule.meaning} [{rule.unit}]; "
                                  "null = inf"} if rule.number.get("allow_inf") else number)
    return {"type": "object", "title": f"station {kind.kind}", "properties": properties, "required": ["kind", "s"],
            "additionalProperties": False}


def _stations_field() -> tuple[Any, Any]:
    """The request field ``stations``: the rig's further located effects, each a table of its kind's fields.
    The documented schema is generated from :data:`solver.stations.STATION_KINDS`; the values are checked by
    the rig (its words, ``stations[i].field``) and the request ranges by :func:`check_station_ranges`."""
    kinds = "; ".join(f"{cls.kind}: " + ", ".join(f"{r.name} [{r.unit}]" for r in cls.FIELDS)
                      for cls in STATION_KINDS.values())
    documented = {"type": "array", "maxItems": MAX_STATIONS,
                  "items": {"oneOf": [_station_schema(cls) for cls in STATION_KINDS.values()]}}
    return (Optional[Annotated[list[dict[str, Any]], AfterValidator(check_station_ranges), WithJsonSchema(documented)]],
            Field(None, max_length=MAX_STATIONS,
                  description=f"further located effects, up to {MAX_STATIONS}, after the point mass and the hinge of "
                              "m_s, J_s, s_m, k_s, s_k (docs/conventions.md, \"Stations\"), each an object of a "
                              f"kind and its fields ({kinds})",
                  examples=[[{"kind": "point_mass", "s": 0.15, "m": 0.008}]]))


RigParams = create_model(
    "RigParams", __base__=_RigParamsBase, __doc__=_RigParamsBase.__doc__,
    material=(Optional[Literal[tuple(MATERIALS)]],  # type: ignore[valid-type]
              Field(None, description="scales EI by E/E_steel as the paper's Tables 2 and 4 do (rho kept); applied first")),
    **{rule.name: _rig_field(rule) for rule in PARAMETERS},
    stations=_stations_field())


class Nondimensional(BaseModel):
    Mp: float = Field(description="mp/(rho L)")
    Gamma_p: float = Field(description="Jp/(rho L^3)")
    K: float = Field(description="k L^3/EI")


class ErrorItem(BaseModel):
    loc: list[Any] = Field(description="where: e.g. ['body', 'params', 'k']")
    msg: str
    type: str
    field: Optional[str] = Field(None, description="the parameter or field at fault")
    reason: Optional[str] = Field(None, description="what is wrong with it")


class Hint(BaseModel):
    """What a reader of an answer should know (docs/conventions.md, "Hints and refusals"): the answer stands,
    but a student should read this beside it."""

    id: str = Field(description="cables_inert (k = 0 or D = 0 without pretension: answered as cables off), "
                                "beyond_small_deflection (a run deflecting more than 10 % of L)")
    cause: str = Field(description="one sentence: what happened")
    what_to_do: str = Field(description="one sentence: what to change")
    docs: str = Field(description="where the equations are")


class ErrorAnswer(BaseModel):
    detail: list[ErrorItem] | str


ERRORS = {422: {"model": ErrorAnswer, "description": "invalid input: the field and the reason"},
          429: {"model": ErrorAnswer, "description": "too many heavy jobs at once; see Retry-After"}}
#: ERRORS of the routes whose 200 is a page (response_class=HTMLResponse): FastAPI documents a ``model``
#: under the route's own media type, text/html, but the errors are JSON
PAGE_ERRORS = {status: {"description": r["description"],
                        "content": {"application/json": {"schema": {"$ref": f"#/components/schemas/{ErrorAnswer.__name__}"}}}}
               for status, r in ERRORS.items()}

# --------------------------------------------------------------------------- health / scenarios


class HealthAnswer(BaseModel):
    status: Literal["ok", "degraded"] = Field("ok", description="degraded: a part that should run does not (the "
                                                               "3D explorer's process, being restarted); see reason")
    reason: Optional[str] = Field(None, description="why the status is degraded (null when ok)")
    scene_restarts: Optional[int] = Field(None, description="how often the 3D explorer's process was restarted "
                                                            "(null: served without the explorer)")
    version: str
    viser_port: Optional[int] = Field(None, description="the port the 3D explorer really listens on (null: not running)")
    limits: dict[str, float]


class ScenarioInfo(BaseModel):
    name: str
    title: str
    source: str
    params: dict[str, Any]


class ScenariosAnswer(BaseModel):
    scenarios: list[ScenarioInfo]

# --------------------------------------------------------------------------- frequencies


class FrequenciesRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [
        {"scenario": "tang2021-steel", "params": {}, "modes": 5},
        {"params": {"material": "aluminium", "k": 5000, "T0": 1.0}, "modes": 3}]})

    scenario: Optional[str] = ScenarioName
    params: RigParams = Field(default_factory=RigParams)
    modes: int = Field(5, ge=1, le=MAX_MODES, description=f"number of modes, 1 to {MAX_MODES}")


def _query_fields() -> dict:
    """:class:`RigParams`' fields for a query string: the same names, bounds and descriptions, but typed from
    text (``k=3700``, ``cables=true``), since a query has no JSON types."""
    out: dict = {}
    for name, info in RigParams.model_fields.items():
        if name == "stations":          # a list of objects: JSON text in the query (stations_from_query)
            out[name] = (Optional[str], Field(
                None, max_length=MAX_STATIONS_QUERY_CHARS,
                description=f"{info.description}; in the query as JSON text, the list POST takes in "
                            f"params.stations (URL-encoded), e.g. {STATIONS_QUERY_EXAMPLE}",
                examples=[STATIONS_QUERY_EXAMPLE]))
            continue
        annotation = Optional[bool] if name == "cables" else info.annotation
        out[name] = (annotation, FieldInfo.merge_field_infos(info, description=info.description))
    return out


#: ``GET /api/frequencies``' query: ``scenario``, ``modes`` and every parameter of ``params`` flat beside them
#: (``?scenario=tang2021-steel&k=5000&modes=3``); unknown names are refused (422 naming them)
FrequenciesQuery = create_model(
    "FrequenciesQuery", __config__=ConfigDict(extra="forbid"),
    scenario=(Optional[str], Field(None, pattern=SCENARIO_PATTERN, description="a shipped scenario name; never a path")),
    modes=(int, Field(5, ge=1, le=MAX_MODES, description=f"number of modes, 1 to {MAX_MODES}")),
    **_query_fields())


def query_overrides(query: BaseModel) -> dict:
    """The parameters a query gave (as :meth:`RigParams.overrides`), without ``scenario`` and ``modes``;
    ``stations`` read from its JSON text (:func:`stations_from_query`: a ParameterError names it)."""
    out = {k: v for k, v in query.model_dump(exclude_unset=True).items()
           if k not in ("scenario", "modes") and v is not None}
    if "stations" in out:
        out["stations"] = stations_from_query(out["stations"])
        if out["stations"] is None:
            del out["stations"]
    return out


class FrequenciesAnswer(BaseModel):
    """The ``cablelink freq`` JSON (CONVENTIONS.md)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{
        "params": {"EI": 0.1775, "rho": 0.164, "L": 0.6, "mp": 0.01, "Jp": 0.003537, "D": 0.1, "k": 3700.0,
                   "Jm": 0.0001, "cables": True, "k_hub": None, "T0": 0.0, "e": 0.0},
        "without_cables_hz": [1.044648, 3.124261, 13.109747, 32.165723, 60.133694],
        "with_cables_hz": [2.724224, 6.935316, 14.377991, 32.538281, 60.284988],
        "chi": [1.6078, 1.2198, 0.0967, 0.0116, 0.0025],
        "nondimensional": {"Mp": 0.1016, "Gamma_p": 0.0999, "K": 4502.5},
        "buckling_load_N": 9.874, "buckling_T0_N": 5.005, "empirical_fundamental_hz": 1.372}]})

    params: dict[str, Any]
    without_cables_hz: list[float]
    with_cables_hz: list[float]
    chi: list[float]
    nondimensional: Nondimensional
    buckling_load_N: Optional[float]
    buckling_T0_N: Optional[float] = None
    empirical_fundamental_hz: Optional[float] = None
    hints: Optional[list[Hint]] = Field(None, description="only when there is one (k = 0 or D = 0 with cables on: "
                                                          "the cables-off answer, docs/conventions.md)")


class FrequenciesBatchRequest(BaseModel):
    """Many rigs in one request (``POST /api/frequencies/batch``): each entry of ``rigs`` is applied over
    the scenario and the shared ``params``, as ``params`` is over the scenario (its ``material`` first)."""

    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [
        {"scenario": "tang2021-steel", "rigs": [{"k": 1000}, {"k": 3700, "mp": 0.05}, {"material": "copper", "T0": 1.0}],
         "modes": 3},
        {"params": {"material": "aluminium"}, "rigs": [{"Jp": 0.0}, {"Jp": 0.01}], "modes": 5, "buckling": True}]})

    scenario: Optional[str] = ScenarioName
    params: RigParams = Field(default_factory=RigParams, description="overrides shared by every rig")
    rigs: list[RigParams] = Field(min_length=1, max_length=MAX_SWEEP_POINTS,
                                  description=f"each rig's own overrides, 1 to {MAX_SWEEP_POINTS} rigs "
                                              f"(rigs x modes at most {MAX_SWEEP_CELLS}); a 422 names the rig's index in loc")
    modes: int = Field(5, ge=1, le=MAX_MODES, description=f"number of modes, 1 to {MAX_MODES}")
    buckling: StrictBool = Field(False, description="also each rig's buckling pretension and load "
                                                    "(a scalar search per distinct stiffness: about 0.3 ms a rig)")


class FrequenciesBatchAnswer(BaseModel):
    """One row per rig, in the order of ``rigs``; each row is what ``POST /api/frequencies`` answers for it.
    Infinities are written null (k_hub: clamped; buckling: none), as :func:`server.json_safe.json_safe` does."""

    model_config = ConfigDict(ser_json_inf_nan="null", json_schema_extra={"examples": [{
        "modes": 2,
        "params": [{"EI": 0.1775, "rho": 0.164, "L": 0.6, "mp": 0.01, "Jp": 0.003537, "D": 0.1, "k": 3700.0,
                    "Jm": 0.0001, "cables": True, "k_hub": None, "T0": 0.0, "e": 0.0}],
        "without_cables_hz": [[1.044648, 3.124261]], "with_cables_hz": [[2.724224, 6.935316]],
        "chi": [[1.6078, 1.2198]], "nondimensional": [{"Mp": 0.1016, "Gamma_p": 0.0999, "K": 4502.5}],
        "empirical_fundamental_hz": [1.372], "buckling_load_N": None, "buckling_T0_N": None}]})

    modes: int
    params: list[dict[str, Any]] = Field(description="each rig's parameters (k_hub null = clamped)")
    without_cables_hz: list[list[float]]
    with_cables_hz: list[list[float]]
    chi: list[list[float]] = Field(description="Eq. 37, per rig and mode")
    nondimensional: list[Nondimensional] = Field(description="Eq. 39, per rig")
    empirical_fundamental_hz: list[float] = Field(description="Eq. 36, per rig")
    buckling_load_N: Optional[list[Optional[float]]] = Field(
        None, description="per rig (null inside: no buckling load); null: not asked (buckling: false)")
    buckling_T0_N: Optional[list[Optional[float]]] = Field(
        None, description="per rig, the pretension that buckles the link; null: not asked")

# --------------------------------------------------------------------------- sweep


def _sweep_enum_varnames() -> list[str]:
    """Names for generated clients' enum members, one per ``SWEEP_PARAMETERS`` value (``x-enum-varnames``).

    The wire values are case-sensitive (``mp`` the payload mass, ``Mp`` its Eq. 39 group; ``k``
    and ``K``), but generators upper-case them into one member name (openapi-python-client:
    "Duplicate key MP"): the Eq. 39 groups get ``_NONDIMENSIONAL`` (``MP_NONDIMENSIONAL``)."""
    names = [n.upper() + ("_NONDIMENSIONAL" if n in NONDIMENSIONAL_PARAMETERS else "") for n in SWEEP_PARAMETERS]
    if len(set(names)) != len(names):          # a new Rig parameter that upper-cases onto another
        raise RuntimeError(f"sweep parameters collide as enum member names: {names}")
    return names


class SweepRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [
        {"scenario": "tang2021-steel", "param": "Gamma_p", "start": 0.0, "stop": 1.0, "num": 101, "modes": 3},
        {"param": "k", "values": [0, 1000, 3700, 10000], "modes": 5}]})

    scenario: Optional[str] = ScenarioName
    params: RigParams = Field(default_factory=RigParams)
    param: Literal[SWEEP_PARAMETERS] = Field(description="a Rig parameter or Mp, Gamma_p, K (Eq. 39, the others held)",
                                             json_schema_extra={"x-enum-varnames": _sweep_enum_varnames()})
    values: Optional[list[float]] = Field(None, min_length=1, max_length=MAX_SWEEP_POINTS,
                                          description="the values; or give start, stop, num")
    start: Optional[float] = None
    stop: Optional[float] = None
    num: int = Field(51, ge=1, le=MAX_SWEEP_POINTS, description=f"points from start to stop, at most {MAX_SWEEP_POINTS}")
    modes: int = Field(5, ge=1, le=MAX_MODES)


class SweepAnswer(BaseModel):
    """The ``cablelink sweep`` JSON: one row per value."""

    param: str
    values: list[float]
    without_cables_hz: list[list[float]]
    with_cables_hz: list[list[float]]
    chi: list[list[float]]
    params: dict[str, Any] = Field(default_factory=dict)

# --------------------------------------------------------------------------- simulate


#: the request's bounds of the options beyond the simulator's own (a shared server: solver.limits' request caps)
_OPTION_BOUNDS: dict[str, dict[str, Any]] = {
    "modes": {"ge": 1, "le": MAX_MODES}, "max_step": {"ge": MIN_SIM_STEP_S}, "frame_fps": {"gt": 0, "le": MAX_FRAME_FPS},
    "frame_points": {"ge": 2}, "drive": {}, "initial_tip": {"allow_inf_nan": False}}


def _option_fields() -> dict[str, Any]:
    """The fields of :class:`SimulationOptions`, each optional (null or absent: the simulator's default), typed
    as the dataclass types it, its description the dataclass field's ``doc``."""
    hints = get_type_hints(SimulationOptions)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(SimulationOptions):
        annotation = Literal[DRIVES] if f.name == "drive" else hints[f.name]
        bounds = dict(_OPTION_BOUNDS.get(f.name, {}))
        if f.name in ("max_step", "frame_fps"):
            bounds.setdefault("allow_inf_nan", False)
        description = f"{f.metadata['doc']}" + (f" (at most {bounds['le']:g} in a request)" if "le" in bounds else "")
        description += f"; default {json.dumps(f.default)}"
        out[f.name] = (Optional[annotation], Field(None, description=description, **bounds))
    return out


#: ``options`` of a simulation request: the solver's :class:`SimulationOptions`, typed, unknown names refused
SimulationOptionsRequest = create_model(
    "SimulationOptionsRequest", __config__=ConfigDict(extra="forbid", strict=True), **_option_fields())


def option_overrides(options: BaseModel) -> dict[str, Any]:
    """The options a request gave (null: not given)."""
    return {k: v for k, v in options.model_dump(exclude_unset=True).items() if v is not None}


class SimulateRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [
        {"scenario": "tang2021-steel", "duration": 5.0, "fs": 200.0}]})

    scenario: Optional[str] = ScenarioName
    params: RigParams = Field(default_factory=RigParams)
    duration: Optional[float] = Field(None, gt=0, le=MAX_SIM_DURATION_S,
                                      description=f"simulated time [s], at most {MAX_SIM_DURATION_S:g}; default: the scenario's")
    fs: float = Field(200.0, gt=0, le=MAX_SIM_FS_HZ, description=f"output sample rate [Hz], at most {MAX_SIM_FS_HZ:g}")
    zeta: Optional[float] = Field(None, ge=0, lt=1, description="modal damping ratio of every mode; default: the scenario's")
    options: SimulationOptionsRequest = Field(default_factory=lambda: SimulationOptionsRequest(),
                                              description="further options of solver.simulation.simulate "
                                                          "(solver.simulation.options.SimulationOptions)")


class SimulateAnswer(BaseModel):
    """The time series of ``cablelink simulate`` (its CSV columns), one entry per output sample."""

    model_config = ConfigDict(extra="allow")

    params: dict[str, Any]
    time_s: list[float]
    theta_rad: list[float]
    tip_m: list[float]
    d_rtp_m: list[float]
    tension1_N: list[float]
    tension2_N: list[float]
    hints: Optional[list[Hint]] = Field(None, description="only when there is one: cables that do nothing (simulated "
                                                          "as cables off), a deflection beyond 10 % of L")

# --------------------------------------------------------------------------- calibrate


class CalibrationError(BaseModel):
    rms_pct: Optional[float] = Field(None, description="rms of 100 (model - measured)/measured over the matched modes [%]")
    max_pct: Optional[float] = Field(None, description="largest |error| [%]")


class GoodnessOfFit(BaseModel):
    """chi2 of the reported fit with residuals over sqrt(se^2 + (floor f)^2)."""

    chi2: float
    dof: int
    p_value: Optional[float] = Field(None, description="P(chi2_dof >= chi2); null without degrees of freedom")
    floor_pct: float = Field(description="the relative model-error floor used [%]")


class CandidateSummary(BaseModel):
    """The best candidate (the headline's X), or the significant partial explanation."""

    model_config = ConfigDict(extra="allow")

    effect: str
    parameters: dict[str, float]
    uncertainty: dict[str, Optional[float]]
    rms_pct: Optional[float] = None
    noise_ratio: Optional[float] = Field(None, description="sqrt(chi2/dof): how many times the noise the residual is")


class LocatedMinimum(BaseModel):
    parameters: dict[str, float]
    uncertainty: dict[str, Optional[float]]
    chi2: float
    rms_pct: Optional[float] = None


class StationProfile(BaseModel):
    stations_m: list[float]
    chi2: list[Optional[float]]
    flat: Optional[bool] = Field(None, description="true when the profile varies by less than the noise over the "
                                                   "whole link: the data do not locate the effect, no station is a minimum")


class CalibrationCandidate(BaseModel):
    model_config = ConfigDict(extra="allow")

    effect: str
    parameters: dict[str, float]
    uncertainty: dict[str, Optional[float]]
    rms_pct: Optional[float] = Field(None, description="rms error after its fit [%]")
    score: float = Field(description="BIC = chi2 + p ln n")
    chi2: float
    n_parameters: int
    p_value: Optional[float] = None
    significant: bool = Field(description="chi2 drop over 'none' beyond the decision's quantile (same rule and count)")
    explained: bool = Field(description="its chi2 is consistent with the noise (p >= 0.01)")
    note: str = ""
    profile: Optional[StationProfile] = Field(None, description="located effects: chi2 over the station (where along the link)")
    minima: Optional[list[LocatedMinimum]] = Field(None, description="located effects: every separate minimum within the noise")
    mirror_note: Optional[str] = None


class MeasureNext(BaseModel):
    model_config = ConfigDict(extra="allow")

    kind: Literal["mode", "configuration"]
    what: str
    record: str
    change: dict[str, Any]
    mode: int
    predictions_hz: dict[str, float]
    expected_se_hz: float
    separation_sigma: float = Field(description="smallest difference between two candidates' predictions over expected_se_hz")


class UnexplainedComponent(BaseModel):
    record: str
    frequency_hz: float


class CalibrateAnswer(BaseModel):
    """The ``cablelink calibrate`` JSON (docs/conventions.md)."""

    model_config = ConfigDict(extra="allow")

    effect: str = Field(description="the accepted explanation; 'none' when the declared model is kept or nothing explains the data")
    parameters: dict[str, Any]
    uncertainty: dict[str, Any]
    explained: bool = Field(description="the reported model's residual is consistent with the standard errors plus the floor")
    headline: str = Field(description="'explained: ...' or 'not explained: the best candidate X leaves Y % rms, Z times the noise'")
    goodness_of_fit: GoodnessOfFit
    best_candidate: CandidateSummary
    partial_explanation: Optional[CandidateSummary] = None
    model_floor_pct: float
    error_before: CalibrationError
    error_after: CalibrationError
    records: list[dict[str, Any]]
    not_explained_by_model: list[UnexplainedComponent] = []
    candidates: list[CalibrationCandidate]
    measure_next: list[MeasureNext] = []
    minima: Optional[list[LocatedMinimum]] = None
    station_ambiguous: Optional[bool] = None


class CalibrateRecordAnswer(CalibrateAnswer):
    """``POST /api/calibrate/record``: the calibration, the manifest it was made with, the model's frequencies."""

    manifest_toml: str = Field(description="the manifest this request wrote (TOML; beside the record, "
                                           "`cablelink calibrate` gives the same answer)")
    record_file: str = Field(description="the record's file name in that manifest (the upload's, made a plain name)")
    model_frequencies_hz: list[float] = Field(description="the rig's first modes [Hz], cables as the form says")
