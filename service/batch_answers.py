"""A batch's rows answered: each good row's prediction record, each bad row's problem, in
their places, as JSON objects or CSV lines; shared by /predict/batch, /predict/stream and
``squeal predict``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Literal

from domain.batch import CaseBatch
from domain.prediction import SquealPrediction, predict
from domain.simulated_level import with_simulated_levels
from service.batch_rows import CaseRows, read_case
from service.case_input import WheelRows, merged_input_columns
from service.csv_answers import prediction_csv
from service.responses import prediction_records, require_computed
from service.settings import get_settings

Level = Literal["energy_balance", "simulate"]
_SIMULATING = threading.Lock()


def with_levels(prediction: SquealPrediction, batch: CaseBatch, level: Level) -> SquealPrediction:
    """The prediction, with simulated levels where ``level`` asks for them."""
    if level != "simulate":
        return prediction
    settings = get_settings()
    # One request's runs at a time: they use every core, and their histories are what
    # bounds their memory.
    with _SIMULATING:
        return with_simulated_levels(
            prediction,
            batch,
            settings.max_simulated_cases,
            settings.max_simulated_duration,
            settings.max_simulated_seconds,
        )


@dataclass(frozen=True)
class Answers:
    """Every request row's answer in its place: the good rows' prediction, and each bad
    row's problem in ``rows.errors``."""

    rows: CaseRows  #: the rows after the domain (its unpredictable rows among the errors)
    prediction: SquealPrediction | None  #: of the good rows (None where there is none)
    inputs: list[dict[str, Any]] | None  #: the good rows' resolved cases, where asked for

    @property
    def _wheels(self) -> WheelRows | None:
        return self.rows.merged.wheels if self.rows.merged is not None else None

    def json(self) -> list[Any]:
        """The ``results`` of a JSON answer: records, and ``{id, error}`` in bad rows' places."""
        rows = self.rows
        placed: list[Any] = [None] * rows.size
        if self.prediction is not None:
            ids = [rows.ids[i] for i in rows.rows]
            records = prediction_records(self.prediction, ids, self.inputs, self._wheels)
            for i, record in zip(rows.rows, records, strict=True):
                placed[i] = record
        for i, problem in rows.errors.items():
            placed[i] = {"id": rows.ids[i], "error": problem}
        return placed

    def csv(
        self,
        ids: bool | None = None,
        inputs: tuple[str, ...] | None = None,
        modes: int | None = None,
        errors: bool = False,
        header: bool = True,
    ) -> bytes:
        """CSV lines of the answers. The columns follow the rows unless given (a stream's
        blocks all have its first block's): ``ids`` (default: where any row has one), the
        ``inputs`` columns (default: those of the resolved cases, where asked for), the
        columns of ``modes`` wheel modes (default: the most a row has) and the ``error``
        column (``errors``)."""
        rows = self.rows
        if ids is None:
            ids = any(v is not None for v in rows.ids)
        placed_inputs: list[dict[str, Any] | None] | None = None
        if self.inputs is not None:
            if inputs is None:
                inputs = merged_input_columns(rows.merged)
            placed_inputs = [None] * rows.size
            for i, case in zip(rows.rows, self.inputs, strict=True):
                placed_inputs[i] = case
        problems = None
        if errors:
            problems = [
                rows.errors[i]["detail"] if i in rows.errors else None for i in range(rows.size)
            ]
        every = len(rows.rows) == rows.size
        return prediction_csv(
            self.prediction,
            self._wheels,
            None if every else rows.rows,
            rows.size,
            rows.ids if ids else None,
            placed_inputs,
            inputs or (),
            problems,
            modes,
            header,
        )


def answer_one(body: bytes, level: Level = "energy_balance", include_inputs: bool = False) -> Any:
    """The record of a single-case body; its problem (a 422 for a case the domain cannot
    compute) otherwise."""
    rows = read_case(body)
    assert rows.batch is not None and rows.merged is not None  # one case: good or a problem
    wheels = rows.merged.wheels
    prediction = predict(rows.batch)
    require_computed(prediction, "", wheels)
    prediction = with_levels(prediction, rows.batch, level)
    given = [rows.merged.case(0)] if include_inputs else None
    return prediction_records(prediction, rows.ids, given, wheels)[0]


def answered(rows: CaseRows, level: Level, report: bool, include_inputs: bool) -> Answers:
    """Predict a batch's good rows in one domain call (cases × wheel modes); with ``report``
    a row the domain cannot compute becomes a problem in its place, without it the
    request's 422."""
    if rows.batch is None:
        return Answers(rows, None, [] if include_inputs else None)
    prediction = predict(rows.batch)
    rows, again = rows.computed(prediction, report)
    if rows.batch is None or rows.merged is None:
        return Answers(rows, None, [] if include_inputs else None)
    if again:
        prediction = predict(rows.batch)
    given = None
    if include_inputs:
        given = [rows.merged.case(j) for j in range(len(rows.rows))]
    return Answers(rows, with_levels(prediction, rows.batch, level), given)
