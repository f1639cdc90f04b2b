"""Bodies built to cost: refused early, in memory that does not grow with what was sent.

Each body here took the previous release seconds and a gigabyte or more (the models listed
every one of a million unknown keys, a batch of millions of items was decoded before it was
counted, a CSV of millions of rows was read before it was). The bound is shown by the peak of
Python's traced allocations while the body is refused, against the size of the body itself.
"""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable
from typing import Any

import pytest

from domain.batch import CaseBatch
from service import simulation_request
from service.batch_rows import read_batch, read_case
from service.body_validation import MAX_NON_FINITE_LITERALS, members_per_item
from service.problems import MAX_REPORTED_ERRORS, ProblemError
from service.schemas import Case


def _case_batch(body: bytes) -> CaseBatch | None:
    """A single-case body to the domain's batch, as /predict and /stability read it."""
    return read_case(body).batch


LIMIT = 10_000
MANY = 1_000_000
_KEYS = b",".join(b'"k%d":1' % i for i in range(MANY))
_REPEATED = b",".join([b'"mass":-1'] * MANY)
_BAD_CASE = (
    b'{"preset":"meehan2020","wheel":{"mass":-1,"damping":-1,"stiffness":-1},'
    b'"contact":{"stiffness":-1,"normal_load":-1}}'
)


def _batch_from_json(body: bytes, limit: int) -> CaseBatch | None:
    return read_batch(body, False, limit, False).batch


def _batch_from_csv(body: bytes, limit: int) -> CaseBatch | None:
    return read_batch(body, True, limit, False).batch


def _refusal(decode: Callable[..., Any], *args: Any) -> tuple[ProblemError, int]:
    """The problem a decoder raises and the peak of traced allocations [B] meanwhile."""
    tracemalloc.start()
    try:
        decode(*args)
    except ProblemError as exc:
        problem = exc
    else:
        raise AssertionError("accepted")
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return problem, peak


@pytest.mark.parametrize(
    "body",
    [
        b'{"preset":"meehan2020",' + _KEYS + b"}",
        b'{"preset":"meehan2020","wheel":{' + _KEYS + b"}}",
        b'{"preset":5,' + _KEYS + b"}",  # a type error first
        b'{"preset":"meehan2020","wheel":{' + _REPEATED + b"}}",  # known keys, repeated
    ],
    ids=["unknown", "unknown-nested", "after-a-type-error", "repeated"],
)
@pytest.mark.parametrize("decode", ["case", "simulation"])
def test_a_million_members_cost_constant_memory(body: bytes, decode: str) -> None:
    read = _case_batch if decode == "case" else simulation_request.prepare
    problem, peak = _refusal(read, body)
    assert problem.status == 422 and problem.errors is not None
    assert problem.errors[0]["type"] == "too_many_members"
    assert f"{MANY - 1:,} members" in problem.detail or f"{MANY:,} members" in problem.detail
    assert peak < 64 * 1024, f"{peak:,} B traced for a {len(body):,} B body"


@pytest.mark.parametrize("item", [b"1", b"{}"], ids=["numbers", "empty-cases"])
def test_a_batch_of_a_million_items_is_refused_before_it_is_decoded(item: bytes) -> None:
    body = b'{"cases":[' + b",".join([item] * MANY) + b"]}"
    problem, peak = _refusal(_batch_from_json, body, LIMIT)
    assert problem.status == 413
    assert peak < 64 * 1024


def test_a_batch_just_over_the_limit_is_counted_before_it_is_validated() -> None:
    body = b'{"cases":[' + b",".join([b"1"] * (LIMIT + 1)) + b"]}"
    problem, _ = _refusal(_batch_from_json, body, LIMIT)
    assert problem.status == 413 and f"{LIMIT + 1} cases" in problem.detail


def test_a_case_written_out_in_full_is_within_the_member_bound() -> None:
    from domain.parameters import PRESETS

    full = {**PRESETS["meehan2020"], "wheel": {**PRESETS["meehan2020"]["wheel"], "mode_angle": 0.1}}
    full["creep"] = {**full["creep"], "slip_slope": 0.38, "sliding_slope": -0.03}
    import json

    body = json.dumps(full).encode()
    assert body.count(b",") <= members_per_item(Case)
    _case_batch(body)


def test_validation_stops_at_the_reported_errors() -> None:
    body = b'{"cases":[' + b",".join([_BAD_CASE] * LIMIT) + b"]}"
    problem, peak = _refusal(_batch_from_json, body, LIMIT)
    assert problem.status == 422
    errors = problem.errors or []
    assert len(errors) == MAX_REPORTED_ERRORS
    # Cases in order, each case's fields in the schema's order, ten cases of five.
    assert errors[0]["field"] == "cases.0.wheel.mass"
    assert errors[-1]["field"] == f"cases.{MAX_REPORTED_ERRORS // 5 - 1}.contact.normal_load"
    # The cases are located (a slice of the body each), not decoded.
    assert peak < len(body)


def test_a_batch_reports_its_cases_and_its_other_members() -> None:
    with pytest.raises(ProblemError) as caught:
        _batch_from_json(b'{"cases":[{"wheel":{"mass":-1}}],"x":1}', LIMIT)
    fields = [e["field"] for e in caught.value.errors or []]
    assert fields == ["cases.0.wheel.mass", "x"]
    with pytest.raises(ProblemError) as caught:
        _batch_from_json(b'{"cases":{}}', LIMIT)
    assert (caught.value.errors or [])[0]["message"] == "Input should be a valid array"


@pytest.mark.parametrize(
    ("body", "detail"),
    [
        (b'{"wheel":[1],"a":1 garbage', "JSON is malformed"),
        (b"[" * 100_000 + b"]" * 100_000, "nests too deeply"),
        (b'{"preset":"meehan2020","wheel":{"mass":' + b"[" * 100_000, "nests too deeply"),
        (b'{"preset":"meehan2020","wheel":{"mass":NaN1}}', "byte 39"),
        (b'{"preset":"meehan2020","wheel":{"mass":-NaN}}', "byte 40"),
        # The offset is the sent body's, though a NaN before it was rewritten.
        (b'{"preset":"meehan2020","wheel":{"mass":NaN,"damping":Infinityx}}', "byte 53"),
    ],
    ids=["shape-error-first", "deep", "deep-in-a-field", "nan1", "minus-nan", "offset"],
)
def test_malformed_bodies_are_400_whatever_comes_first(body: bytes, detail: str) -> None:
    with pytest.raises(ProblemError) as caught:
        _case_batch(body)
    assert caught.value.status == 400
    assert "not valid JSON" in caught.value.detail and detail in caught.value.detail


@pytest.mark.parametrize("literal", [b"NaN", b"Infinity", b"-Infinity"])
def test_non_finite_literals_are_named_by_their_field(literal: bytes) -> None:
    # Not JSON, but pydantic reads them: the caller learns the field, not a byte offset.
    body = b'{"cases":[{"preset":"meehan2020"},{"preset":"meehan2020","wheel":{"mass":%s}}]}'
    with pytest.raises(ProblemError) as caught:
        _batch_from_json(body % literal, LIMIT)
    assert caught.value.status == 422
    [error] = caught.value.errors or []
    assert error["field"] == "cases.1.wheel.mass"
    assert error["message"] == "not a finite number; allowed [0.1, 10000] kg"


def test_non_finite_literals_are_bounded() -> None:
    many = b",".join(b'{"preset":"meehan2020","wheel":{"mass":NaN}}' for _ in range(20))
    with pytest.raises(ProblemError) as caught:
        _batch_from_json(b'{"cases":[' + many + b"]}", LIMIT)
    assert caught.value.status == 400
    assert f"more than {MAX_NON_FINITE_LITERALS} NaN" in caught.value.detail


def test_csv_columns_are_checked_at_the_header() -> None:
    rows = b"\n".join([b"meehan2020," + b",".join([b"x"] * 100)] * LIMIT)
    header = b"preset," + b",".join(b"wheel.x%d" % i for i in range(100))
    problem, _ = _refusal(_batch_from_csv, header + b"\n" + rows, LIMIT)
    assert problem.status == 422 and "'wheel.x0' is not a case field" in problem.detail
    assert len(problem.errors or []) == MAX_REPORTED_ERRORS
    with pytest.raises(ProblemError) as caught:
        _batch_from_csv(b"preset,wheel.mass,wheel.mass\nmeehan2020,70,71\n", LIMIT)
    assert caught.value.status == 400 and "'wheel.mass' comes twice" in caught.value.detail


def test_csv_rows_are_counted_as_they_are_read() -> None:
    body = b"preset\n" + b"meehan2020\n" * (20 * LIMIT)
    problem, peak = _refusal(_batch_from_csv, body, LIMIT)
    assert problem.status == 413
    # The first 10,000 rows, about 1 KB each as nested dicts; all 200,000 would be 20 times it.
    assert peak < 30 * 1024 * 1024
    problem, _ = _refusal(_batch_from_csv, b"preset\n" + b"\n" * (2 * LIMIT), LIMIT)
    assert problem.status == 400 and "blank lines" in problem.detail


def test_a_trailing_comma_is_a_column_without_a_name() -> None:
    # Spreadsheets write them; a nameless column may only be empty.
    for body in (b"preset,\nmeehan2020,\n", b"preset,wheel.mass,\r\nmeehan2020,74,\r\n"):
        batch = _batch_from_csv(body, LIMIT)
        assert batch.wheel_mass.size == 1
    with pytest.raises(ProblemError) as caught:
        _batch_from_csv(b"preset,\nmeehan2020,74\n", LIMIT)
    assert caught.value.status == 422 and "without a name holds '74'" in caught.value.detail
