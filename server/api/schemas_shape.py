"""Pydantic models of POST /api/shape (issue 12): input shapers designed from the model.

A family of their own beside :mod:`server.api.schemas` (the common models come from there). Shaper
domains (the tolerance, the number of modes against the model's, a shaped move that does not fit
in the simulated time) are the solver's: :mod:`solver.shaping` raises a ``ParameterError`` that
becomes a 422 naming the field.
"""
from __future__ import annotations

from typing import Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, StrictBool

from cablelink.solver.manoeuvre import PROFILES
from cablelink.solver.shaping import MAX_SHAPER_MODES, SHAPERS

from .limits import MAX_MODES, MAX_SIM_DURATION_S, MAX_SIM_FS_HZ
from .schemas import RigParams, ScenarioName

#: values of the robustness sweep of one request (each is one simulation per shaper)
MAX_SHAPE_DELTAS = 121


class ShapeRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [
        {"scenario": "tang2021-steel", "shapers": ["zvd"], "shaper_modes": 2, "zeta": 0.02, "duration": 4.0},
        {"shapers": ["zv", "zvd", "ei"], "shaper_tolerance": 5.0, "delta_num": 31}]})

    scenario: Optional[str] = ScenarioName
    params: RigParams = Field(default_factory=RigParams)
    shapers: list[Literal[SHAPERS]] = Field(default_factory=lambda: list(SHAPERS), min_length=1, max_length=len(SHAPERS),
                                            description="the shapers to design and compare")
    shaper_modes: int = Field(1, ge=1, le=MAX_SHAPER_MODES,
                              description=f"modes each shaper covers, by convolution (1 to {MAX_SHAPER_MODES}, at most `modes`)")
    shaper_tolerance: Optional[float] = Field(None, allow_inf_nan=False,
                                              description="EI's vibration tolerance [%], above 0 and below 100; default 5")
    modes: int = Field(8, ge=1, le=MAX_MODES, description="modes of the simulation model")
    zeta: Optional[float] = Field(None, ge=0, lt=1, description="modal damping ratio of every mode; default: the scenario's")
    axial_softening: StrictBool = Field(True, description="the cables' compression of the link (CONVENTIONS.md), default on")
    profile: Optional[Literal[PROFILES]] = Field(None, description="hub profile; default: the scenario's, else quintic")
    angle_deg: Optional[float] = Field(None, ge=-3600, le=3600, allow_inf_nan=False, description="hub rotation [deg]")
    move_time: Optional[float] = Field(None, gt=0, le=MAX_SIM_DURATION_S, allow_inf_nan=False,
                                       description="duration of the profile [s]")
    duration: float = Field(6.0, gt=0, le=MAX_SIM_DURATION_S, allow_inf_nan=False,
                            description="simulated time of the shaped and unshaped runs [s]; the shaped move must end inside it")
    fs: float = Field(100.0, gt=0, le=MAX_SIM_FS_HZ, allow_inf_nan=False, description="output rate of the series [Hz]")
    delta_max_pct: float = Field(30.0, ge=0, lt=100, allow_inf_nan=False,
                                 description="robustness sweep: design frequencies scaled by 1 + delta, |delta| up to this [%]")
    delta_num: int = Field(61, ge=1, le=MAX_SHAPE_DELTAS, description=f"values of delta, at most {MAX_SHAPE_DELTAS}")
    shortest_tolerance_mm: Optional[float] = Field(None, gt=0, le=1e3, allow_inf_nan=False,
                                                   description="also the shortest moves leaving at most this tip vibration [mm]")


class ShaperDesign(BaseModel):
    kind: Literal[SHAPERS]
    modes: int
    times_s: list[float] = Field(description="impulse times from 0 [s]")
    amplitudes: list[float] = Field(description="impulse amplitudes, positive, summing to 1")
    design_frequencies_hz: list[float]
    design_zeta: list[float]
    tolerance_pct: Optional[float] = Field(None, description="EI's vibration tolerance [%] (null for ZV, ZVD)")
    duration_s: float = Field(description="the shaper's length: the time penalty [s]")
    design_vibration_pct: list[float] = Field(description="Singer-Seering V of each design mode, at its design frequency [%]")


class ResidualMeasures(BaseModel):
    model_config = ConfigDict(extra="allow")

    end_s: float = Field(description="the move's end [s]")
    window_s: float = Field(description="length of the window after the end [s]")
    tip_amplitude_m: float = Field(description="envelope of the free tip vibration at the end [m]")
    tip_peak_m: float
    tip_rms_m: float
    tension_peak_N: float = Field(description="peak |T_i - T0| over the window [N]")
    tension_rms_N: float


class ResidualRatios(BaseModel):
    tip_amplitude: Optional[float]
    tip_peak: Optional[float]
    tip_rms: Optional[float]
    tension_peak: Optional[float]
    tension_rms: Optional[float]


class ShaperResidual(BaseModel):
    shaped: ResidualMeasures
    unshaped: ResidualMeasures
    ratio: ResidualRatios


class ShaperEntry(BaseModel):
    shaper: ShaperDesign
    time_penalty_s: float
    residual: ShaperResidual
    shortest_move: Optional[dict[str, Any]] = None


class SensitivityAnswer(BaseModel):
    delta_pct: list[float]
    residual_pct: dict[str, list[float]] = Field(description="per shaper: residual tip envelope, shaped / unshaped [%]")
    peak_pct: dict[str, list[float]]
    closed_form_pct: dict[str, list[float]] = Field(description="per shaper: Singer-Seering V of mode 1 alone [%]")
    window_s: float


class ShapeAnswer(BaseModel):
    """The ``cablelink shape`` JSON."""

    model_config = ConfigDict(extra="allow")

    params: dict[str, Any]
    options: dict[str, Any]
    design_frequencies_hz: list[float]
    shapers: list[ShaperEntry]
    sensitivity: SensitivityAnswer
    series: dict[str, Any] = Field(description="time_s, and per run (unshaped, each shaper) theta_rad and tip_m")
    shortest_move_unshaped: Optional[dict[str, Any]] = None
