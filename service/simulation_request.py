"""POST /simulate bodies: everything a job needs checked before it exists, and the stored
request a job runs from."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from domain.batch import CASE_LAYOUT, CaseBatch
from domain.prediction import predict
from domain.simulation import (
    SimulationInputError,
    check_case,
    estimated_attempts,
    run_sample_rate,
)
from domain.wheel_modes import dominant_modes
from service import case_input
from service.body_validation import BodyValidator, validated_json
from service.problems import ProblemError, from_validation_errors
from service.responses import require_computed
from service.schemas import Case, SimulationRequest, SimulationSettings
from service.settings import get_settings

_REQUEST = BodyValidator(SimulationRequest)


def _problem(error: SimulationInputError) -> ProblemError:
    # A case field by its path in the case, a run setting under "simulation".
    field = CASE_LAYOUT.get(error.parameter, f"simulation.{error.parameter}")
    return ProblemError(
        422,
        f"{field}: {error.message}",
        [{"field": field, "message": error.message, "type": "value_error"}],
    )


def prepare(body: bytes) -> dict[str, Any]:
    """Validate a POST /simulate body completely; the job request to store.

    The stored request holds the case with its preset applied, so that a job never depends
    on a preset's later values, and the sample rate the run will use. A wheel given as
    wheel.modes is stored as its dominant mode alone (``wheel_mode``, 1-based), the mode
    whose squeal /predict reports.
    """
    # Bounded checks first (members, syntax): the model of a body they pass costs little.
    validated_json(_REQUEST, body)
    try:
        request = SimulationRequest.model_validate_json(body)
    except ValidationError as exc:  # the decoders agree (tests/test_case_input.py); in case
        raise from_validation_errors(exc.errors()) from None
    case = Case.model_validate(request.model_dump(exclude={"simulation"}))
    return prepare_case(case, request.simulation or SimulationSettings())


def prepare_case(case: Case, settings: SimulationSettings) -> dict[str, Any]:
    """The job request of a validated case and run settings (as :func:`prepare`)."""
    merged = case_input.merged_cases([case], "")
    wheel_mode = None
    if merged.wheels is not None:
        # A wheel of several modes: the run is of the mode that grows fastest, the one whose
        # squeal /predict reports; any mode /predict refuses is refused here too.
        prediction = predict(case_input.build_batch(merged))
        require_computed(prediction, "", merged.wheels)
        row = int(dominant_modes(prediction.growth_rate.ravel(), merged.wheels.counts)[0])
        resolved, wheel_mode = merged.row_case(row), row + 1
    else:
        resolved = merged.case(0, curving=False)
    batch = case_input.batch_from_stored(resolved)
    # A case /predict refuses (a statically divergent structure) is no simulation either.
    require_computed(predict(batch), "")
    try:
        check_case(batch)
        rate = float(run_sample_rate(batch, settings.duration, settings.sample_rate)[0])
    except SimulationInputError as exc:
        raise _problem(exc) from None
    budget = get_settings().max_job_steps
    attempts = float(estimated_attempts(batch, settings.duration)[0])
    if attempts > budget:
        # The fastest mode sets the step: a run longer than the budget allows is refused now,
        # rather than failing in the worker.
        longest = settings.duration * budget / attempts
        raise _problem(
            SimulationInputError(
                "duration",
                f"{settings.duration:g} s of this case needs about {attempts:.3g} integration "
                f"steps (its fastest mode sets the step), above the budget of {budget:,}: at "
                f"most {longest:.3g} s",
            )
        )
    return {
        "case": resolved,
        "case_id": case.id,
        "wheel_mode": wheel_mode,
        "simulation": {**settings.model_dump(), "sample_rate": rate},
    }


def request_case(request: dict[str, Any]) -> CaseBatch:
    """The domain batch of a stored job request."""
    return case_input.batch_from_stored(request["case"])
