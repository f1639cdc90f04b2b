"""Built-in parameter sets."""

from __future__ import annotations

from fastapi import APIRouter

from domain.parameters import PRESET_DESCRIPTIONS
from service.case_input import preset, preset_cases
from service.openapi_spec import problem_responses
from service.schemas import PresetDetail, PresetList, PresetSummary

router = APIRouter(prefix="/presets", tags=["presets"])


@router.get("", operation_id="list_presets", response_model=PresetList)
async def list_presets() -> PresetList:
    """The names of the built-in parameter sets."""
    return PresetList(
        presets=[PresetSummary(name=n, description=PRESET_DESCRIPTIONS[n]) for n in preset_cases()]
    )


@router.get(
    "/{name}",
    operation_id="get_preset",
    responses=problem_responses(404),
    response_model=PresetDetail,
    response_model_exclude_none=True,
)
async def get_preset(name: str) -> PresetDetail:
    """A built-in parameter set, as a case body (SI units)."""
    case = preset(name)  # 404 problem for an unknown name
    return PresetDetail(name=name, description=PRESET_DESCRIPTIONS[name], case=case)
