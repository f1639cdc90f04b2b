"""POST /simulate bodies: everything a job needs checked before it exists, and the stored
request a job runs from."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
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


def _problem(error: SimulationInputError, case: str = "") -> ProblemError:
    """A run the engine refuses: a case field by its path in the case (after ``case``, the
    case's own path within a campaign), a run setting under "simulation" (shared by every
    case; ``case`` then said in the message)."""
    if error.parameter in CASE_LAYOUT:
        field, message = f"{case}{CASE_LAYOUT[error.parameter]}", error.message
    else:
        field = f"simulation.{error.parameter}"
        message = f"{case.rstrip('.')}: {error.message}" if case else error.message
    return ProblemError(
        422,
        f"{field}: {message}",
        [{"field": field, "message": message, "type": "value_error"}],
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
    return prepare_cases([case], settings)[0]


def prepare_cases(
    cases: Sequence[Case], settings: SimulationSettings, prefix: str = ""
) -> list[dict[str, Any]]:
    """The job requests of validated cases sharing run settings, as :func:`prepare` stores
    them, checked together (one prediction, one batch); a case's problem names it by
    ``prefix`` and its place (``cases.3.contact.angle``), the first case refused first."""
    merged = case_input.merged_cases(cases, prefix)
    wheels = merged.wheels
    n = len(cases)
    resolved = [merged.case(i, curving=False) for i in range(n)] if wheels is None else []
    modes: list[int | None] = [None] * n
    if wheels is not None:
        # A wheel of several modes: the run is of the mode that grows fastest, the one whose
        # squeal /predict reports; any mode /predict refuses is refused here too.
        prediction = predict(case_input.build_batch(merged))
        require_computed(prediction, prefix, wheels)
        dominant = dominant_modes(prediction.growth_rate.ravel(), wheels.counts)
        for i in range(n):
            if wheels.given[i]:
                row = int(dominant[i])
                resolved.append(merged.row_case(row))
                modes[i] = row - wheels.starts[i] + 1
            else:
                resolved.append(merged.case(i, curving=False))
    stored = [case_input.stored_case(r) for r in resolved]
    batch = case_input.batch_from_cases(stored, prefix)
    # A case /predict refuses (a statically divergent structure) is no simulation either.
    require_computed(predict(batch), prefix)
    try:
        check_case(batch)
        rates = run_sample_rate(batch, settings.duration, settings.sample_rate)
    except SimulationInputError as refused:
        # Which case: the first refused alone (only on the way to a 422).
        for i, case in enumerate(stored):
            one = case_input.batch_from_cases([case], prefix)
            try:
                check_case(one)
                run_sample_rate(one, settings.duration, settings.sample_rate)
            except SimulationInputError as exc:
                raise _problem(exc, f"{prefix}{i}." if prefix else "") from None
        raise _problem(refused) from None  # refused together, by no case alone: as it is
    budget = get_settings().max_job_steps
    attempts = estimated_attempts(batch, settings.duration)
    over = np.flatnonzero(attempts > budget)
    if over.size:
        # The fastest mode sets the step: a run longer than the budget allows is refused now,
        # rather than failing in the worker.
        i = int(over[0])
        longest = settings.duration * budget / attempts[i]
        raise _problem(
            SimulationInputError(
                "duration",
                f"{settings.duration:g} s of this case needs about {attempts[i]:.3g} "
                f"integration steps (its fastest mode sets the step), above the budget of "
                f"{budget:,}: at most {longest:.3g} s",
            ),
            f"{prefix}{i}." if prefix else "",
        )
    run = settings.model_dump()
    return [
        {
            "case": resolved[i],
            "case_id": cases[i].id,
            "wheel_mode": modes[i],
            "simulation": {**run, "sample_rate": float(rates[i])},
        }
        for i in range(n)
    ]


def request_case(request: dict[str, Any]) -> CaseBatch:
    """The domain batch of a stored job request."""
    return case_input.batch_from_stored(request["case"])
