"""A batch request's rows on their way to the domain: each row's id, its CSV line, and under
``?on_error=report`` the rows that fail, each kept in its place with its problem.

A batch is read whole first, the fast path; only a batch that fails is read again row by
row (with ``report``), so partial results cost nothing where every row is good. Without
``report`` a bad row is the whole request's 422, as for one case; a CSV body's problems then
name each row by its line (the header is line 1) and its column.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import msgspec
import numpy as np

from domain.batch import CaseBatch
from domain.prediction import SquealPrediction, Unpredictable
from service.body_validation import batch_items, check_members, model_errors, validated_json
from service.case_input import (
    BATCH_DECODER,
    BATCH_VALIDATOR,
    CASE_VALIDATOR,
    MODES,
    CsvRows,
    MergedCases,
    WheelRows,
    build_batch,
    check_count,
    csv_rows,
    merge_presets,
    merged_cases,
    read_columns,
    take,
)
from service.csv_cases import csv_cases, with_case
from service.problems import MAX_REPORTED_ERRORS, ProblemError, from_validation_errors
from service.responses import row_field, unpredictable_errors
from service.schemas import MAX_ID_LENGTH, Case

PREFIX = "cases."


@dataclass(frozen=True)
class CaseRows:
    """The rows of a batch request: the good ones ready for the domain, the bad ones (only
    with ``report``) as problem documents in their places."""

    batch: CaseBatch | None  #: the good rows' cases, in order (None where no row is good)
    merged: MergedCases | None  #: their leaves with the presets merged: what they ran from
    rows: list[int]  #: the request row of each good case
    ids: list[str | None]  #: every request row's id
    errors: dict[int, dict[str, Any]]  #: problem documents of the bad request rows
    lines: list[int] | None  #: every request row's CSV line (None for JSON)

    @property
    def size(self) -> int:
        """Rows in the request."""
        return len(self.ids)

    def computed(self, prediction: SquealPrediction, report: bool) -> tuple[CaseRows, bool]:
        """The rows after the domain: with ``report``, those it could not compute become
        errors in their places (and True says that the batch must be predicted again without
        them); without, any such row is the request's 422, named by its request row (or CSV
        line)."""
        codes = prediction.unpredictable()
        failed = np.flatnonzero(codes != Unpredictable.NONE).tolist()
        if not failed:
            return self, False
        wheels = self.merged.wheels if self.merged is not None else None
        # A case fails by its first mode that fails (every row, where no case gives modes).
        if wheels is None:
            cases = {row: row for row in failed}
        else:
            owners, at = np.unique(wheels.owner[failed], return_index=True)
            cases = {int(c): failed[int(f)] for c, f in zip(owners, at, strict=True)}
        failed = list(cases.values())
        if not report:  # the first MAX_REPORTED_ERRORS, as every problem of many rows
            failed = failed[:MAX_REPORTED_ERRORS]
        fields = [self._field(row, wheels) for row in failed]
        errors = unpredictable_errors(codes, failed, fields)
        if not report:
            first = errors[0]
            problem = ProblemError(422, f"{first['field']}: {first['message']}.", errors)
            raise on_lines(problem, self.lines) if self.lines else problem
        bad = dict(self.errors)
        for j, error in zip(cases, errors, strict=True):
            problem = ProblemError(422, f"{error['field']}: {error['message']}.", [error])
            bad[self.rows[j]] = _row_problem(problem, self.lines)
        keep = [j for j in range(len(self.rows)) if j not in cases]
        return self._keeping(keep, bad), True

    def _field(self, row: int, wheels: WheelRows | None) -> str:
        """The field naming a prediction row: its request row, and its wheel mode."""
        field = row_field(row, PREFIX, wheels)
        head, _, rest = field[len(PREFIX) :].partition(".")
        return f"{PREFIX}{self.rows[int(head)]}" + (f".{rest}" if rest else "")

    def _keeping(self, keep: list[int], errors: dict[int, dict[str, Any]]) -> CaseRows:
        if not keep or self.merged is None:
            return replace(self, batch=None, merged=None, rows=[], errors=errors)
        merged = self.merged.subset(keep)
        return replace(
            self,
            batch=build_batch(merged),
            merged=merged,
            rows=[self.rows[j] for j in keep],
            errors=errors,
        )


def read_batch(
    body: bytes,
    csv: bool,
    limit: int,
    report: bool,
    excluded: dict[int, dict[str, Any]] | None = None,
) -> CaseRows:
    """The rows of a batch body (``{"cases": [...]}``, or CSV with dotted columns);
    ``excluded``: JSON rows already known bad (a stream's lines), their problems."""
    if csv:
        parsed = csv_rows(body, limit, report)
        try:
            return _read_csv(parsed, limit, report)
        except ProblemError as exc:
            raise on_lines(exc, parsed.lines) from None
    check_members(body, Case, limit)
    try:
        cases: list[Any] = BATCH_DECODER.decode(body).cases
        errors: dict[int, dict[str, Any]] = dict(excluded or {})
    except (msgspec.DecodeError, RecursionError):  # msgspec.ValidationError included
        cases, errors = _json_items(body, limit, report)
        errors = {**errors, **(excluded or {})}
    check_count(len(cases), limit)
    ids = [_json_id(c) for c in cases]

    def merge(rows: list[int]) -> MergedCases:
        items = [cases[i] for i in rows]
        return merge_presets([c.preset for c in items], read_columns(items), PREFIX, numbers=rows)

    return _merged(merge, len(cases), ids, errors, None, report)


def _read_csv(parsed: CsvRows, limit: int, report: bool) -> CaseRows:
    lines = parsed.lines
    check_count(len(parsed.cells), limit)
    errors = {i: problem.body() for i, problem in parsed.errors.items()}
    cases = csv_cases(parsed)
    found: list[Any] = []
    for i in cases.doubtful:  # the models decide these rows, and word their errors
        if i in parsed.errors:
            continue
        try:
            nested = parsed.nested(i)
        except ProblemError as exc:  # a gap in its wheel modes
            if not report:
                raise (from_validation_errors(found) if found else exc) from None
            errors[i] = exc.body()
            continue
        case, row_errors = CASE_VALIDATOR.python_item(nested, ("cases", i))
        if not row_errors:
            with_case(cases, i, case)
            continue
        if report:
            errors[i] = _row_problem(from_validation_errors(row_errors), lines)
        found += row_errors
        if not report and len(found) >= MAX_REPORTED_ERRORS:
            break
    if found and not report:
        raise from_validation_errors(found) from None
    ids = [_text_id(v) for v in cases.ids]

    def merge(rows: list[int]) -> MergedCases:
        if len(rows) == len(parsed.cells):  # every row: the columns as they are
            return merge_presets(cases.presets, dict(cases.columns), PREFIX, numbers=rows)
        columns: dict[str, Any] = {p: take(c, rows) for p, c in cases.columns.items() if p != MODES}
        modes = cases.columns[MODES]
        columns[MODES] = modes.subset(rows) if modes is not None else None
        presets = [cases.presets[i] for i in rows]
        return merge_presets(presets, columns, PREFIX, numbers=rows)

    return _merged(merge, len(parsed.cells), ids, errors, lines, report)


def _json_items(body: bytes, limit: int, report: bool) -> tuple[list[Any], dict[int, Any]]:
    """The cases of a batch body msgspec refused: counted (413) before any is validated,
    then validated one by one (a million bad cases cost a 413, not a million errors); with
    ``report``, each bad case's problem in its place (None in the list)."""
    items, errors = batch_items(body)
    if isinstance(items, list):
        check_count(len(items), limit)
        cases: list[Any] = []
        bad: dict[int, Any] = {}
        found: list[Any] = []
        for i, item in enumerate(items):
            case, item_errors = CASE_VALIDATOR.json_item(item, ("cases", i))
            cases.append(case if case is not None else _RawCase(item))
            if item_errors and report:
                bad[i] = from_validation_errors(item_errors).body()
            found += item_errors
            if not report and len(found) >= MAX_REPORTED_ERRORS:
                break
        # The body's other members are the request's, never a row's.
        if errors or (found and not report):
            raise from_validation_errors(found + errors if not report else errors)
        return cases, bad
    if items is not None:  # "cases" is not an array: the models word it
        errors = model_errors(BATCH_VALIDATOR, b'{"cases":' + bytes(items) + b"}") + errors
    raise from_validation_errors(errors)


@dataclass(frozen=True)
class _RawCase:
    """A case that failed validation: only its id is read from it, for its error row."""

    raw: Any


def _json_id(case: Any) -> str | None:
    if isinstance(case, _RawCase):
        try:
            found = msgspec.json.decode(bytes(case.raw))
        except msgspec.DecodeError:
            return None
        return _text_id(found.get("id") if isinstance(found, dict) else None)
    return case.id  # type: ignore[no-any-return]


def _text_id(value: Any) -> str | None:
    """An id as given, where it is one (a string the schema accepts)."""
    return value if isinstance(value, str) and len(value) <= MAX_ID_LENGTH else None


def _merged(
    merge: Callable[[list[int]], MergedCases],
    size: int,
    ids: list[str | None],
    errors: dict[int, dict[str, Any]],
    lines: list[int] | None,
    report: bool,
) -> CaseRows:
    """Merge the presets of the good rows (``merge`` merges the rows it is given); with
    ``report`` a row that fails to merge (an unknown preset, a missing field) becomes an
    error in its place."""
    good = [i for i in range(size) if i not in errors]
    merged: MergedCases | None = None
    try:
        merged = merge(good) if good else None
    except ProblemError:
        if not report:
            raise
        errors = dict(errors)
        for i in list(good):
            try:
                _alone(merge, i)
            except ProblemError as exc:
                errors[i] = _row_problem(exc, lines)
        good = [i for i in good if i not in errors]
        merged = merge(good) if good else None
    if not good or merged is None:
        return CaseRows(None, None, [], ids, errors, lines)
    return CaseRows(build_batch(merged), merged, good, ids, errors, lines)


def _alone(merge: Callable[[list[int]], MergedCases], row: int) -> None:
    """Merge one row of a report, whose unknown preset is its own error rather than the
    request's 404."""
    try:
        merge([row])
    except ProblemError as exc:
        if exc.status == 404:  # an unknown preset: name the row's field
            field = f"{PREFIX}{row}.preset"
            raise ProblemError(
                422,
                f"{field}: {exc.detail}",
                [{"field": field, "message": exc.detail, "type": "unknown_preset"}],
            ) from None
        raise


def _row_problem(problem: ProblemError, lines: list[int] | None) -> dict[str, Any]:
    """A bad row's problem document, named by its CSV line where it has one."""
    return (on_lines(problem, lines) if lines else problem).body()


def on_lines(problem: ProblemError, lines: list[int]) -> ProblemError:
    """A problem of CSV rows, each error named also by its line (the header is line 1) and
    its column, and the detail by the first error's line and column."""
    if not problem.errors:
        return problem
    errors = []
    for error in problem.errors:
        field = error.get("field", "")
        head, _, rest = field.partition(".")
        index, _, column = rest.partition(".")
        if head != "cases" or not index.isdigit() or int(index) >= len(lines):
            errors.append(error)
            continue
        line = lines[int(index)]
        errors.append({**error, "line": str(line), "column": column})
    first = errors[0]
    if "line" in first:
        where = f"CSV line {first['line']}" + (
            f", column {first['column']}" if first["column"] else ""
        )
        detail = f"{where}: {first['message']}"
    else:
        detail = problem.detail
    return ProblemError(problem.status, detail, errors, title=problem.title)


def read_case(body: bytes) -> CaseRows:
    """The one row of a single-case body."""
    case = validated_json(CASE_VALIDATOR, body)
    merged = merged_cases([case], "")
    return CaseRows(build_batch(merged), merged, [0], [case.id], {}, None)
