"""GET /api/scenarios: the shipped scenarios and their rigs."""
from __future__ import annotations

from fastapi import APIRouter

from cablelink.solver.parameters import ParameterError
from cablelink.solver.scenario import load_scenario, scenario_names

from ..json_safe import json_safe
from .schemas import ScenarioInfo, ScenariosAnswer

router = APIRouter(tags=["scenarios"])


def list_scenarios() -> list[ScenarioInfo]:
    out = []
    for name in scenario_names():
        try:
            s = load_scenario(name, allow_path=False)
        except ParameterError:
            continue
        out.append(ScenarioInfo(name=s.name, title=s.title, source=s.source, params=json_safe(s.rig.to_dict())))
    return out


@router.get("/scenarios", operation_id="scenarios", response_model=ScenariosAnswer, summary="The shipped scenarios (scenarios/NAME.toml)")
def scenarios() -> ScenariosAnswer:
    return ScenariosAnswer(scenarios=list_scenarios())
