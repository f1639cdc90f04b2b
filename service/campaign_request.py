"""POST /campaigns bodies: every case checked as POST /simulate checks one, before any job
exists, and the job requests to store."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from service.body_validation import BodyValidator, validated_json
from service.problems import ProblemError, from_validation_errors
from service.schemas import CampaignRequest, SimulationSettings
from service.simulation_request import prepare_cases

_REQUEST = BodyValidator(CampaignRequest)


def prepare(body: bytes) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Validate a POST /campaigns body completely; the job request of each case and the run
    settings they share."""
    validated_json(_REQUEST, body)
    try:
        request = CampaignRequest.model_validate_json(body)
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    seen: dict[str, int] = {}
    for index, case in enumerate(request.cases):
        field = f"cases.{index}.id"
        if case.id is None:
            message = "each case of a campaign needs an id (its results are listed by it)"
        elif case.id in seen:
            message = f"{case.id!r} is the id of cases.{seen[case.id]} already"
        else:
            seen[case.id] = index
            continue
        raise ProblemError(
            422,
            f"{field}: {message}",
            [{"field": field, "message": message, "type": "value_error"}],
        )
    settings = request.simulation or SimulationSettings()
    return prepare_cases(request.cases, settings, "cases."), settings.model_dump()
