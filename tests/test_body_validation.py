"""Bodies built to cost: refused early, in memory that does not grow with what was sent.

Each body here took the previous release seconds and a gigabyte or more (the models listed
every one of a million unknown keys). The bound is shown by the peak of Python's traced
allocations while the body is refused, against the size of the body itself.
"""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable
from typing import Any

import pytest

from service import case_input
from service.body_validation import SMALL_ITEM
from service.problems import MAX_REPORTED_ERRORS, ProblemError

LIMIT = 10_000
MANY = 1_000_000
_KEYS = b",".join(b'"k%d":1' % i for i in range(MANY))
_BAD_CASE = (
    b'{"preset":"meehan2020","wheel":{"mass":-1,"damping":-1,"stiffness":-1},'
    b'"contact":{"stiffness":-1,"normal_load":-1}}'
)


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
    ("body", "field"),
    [
        (b'{"preset":"meehan2020",' + _KEYS + b"}", "k0"),
        (b'{"preset":"meehan2020","wheel":{' + _KEYS + b"}}", "wheel.k0"),
        # A type error first: the models would still have listed every key after it.
        (b'{"preset":5,' + _KEYS + b"}", "k0"),
    ],
    ids=["top", "nested", "after-a-type-error"],
)
def test_a_million_unknown_keys_cost_constant_memory(body: bytes, field: str) -> None:
    problem, peak = _refusal(case_input.case_from_json, body)
    assert problem.status == 422
    assert problem.errors == [
        {"field": field, "message": "Extra inputs are not permitted", "type": "extra_forbidden"}
    ]
    assert peak < len(body) / 20, f"{peak:,} B traced for a {len(body):,} B body"


def test_a_batch_of_a_million_non_cases_is_counted_before_it_is_validated() -> None:
    body = b'{"cases":[' + b",".join([b"1"] * MANY) + b"]}"
    problem, _ = _refusal(case_input.batch_from_json, body, LIMIT)
    assert problem.status == 413 and f"{MANY} cases" in problem.detail


def test_validation_stops_at_the_reported_errors() -> None:
    body = b'{"cases":[' + b",".join([_BAD_CASE] * LIMIT) + b"]}"
    problem, peak = _refusal(case_input.batch_from_json, body, LIMIT)
    assert problem.status == 422
    errors = problem.errors or []
    assert len(errors) == MAX_REPORTED_ERRORS
    # Cases in order, each case's fields in the schema's order, ten cases of five.
    assert errors[0]["field"] == "cases.0.wheel.mass"
    assert errors[-1]["field"] == f"cases.{MAX_REPORTED_ERRORS // 5 - 1}.contact.normal_load"
    # The cases are located (a slice of the body each), not decoded.
    assert peak < len(body)


def test_a_small_case_gets_every_error_a_large_one_its_first() -> None:
    small = b'{"preset":"meehan2020","wheel":{"mass":-1,"x":1},"y":2}'
    with pytest.raises(ProblemError) as caught:
        case_input.case_from_json(small)
    fields = {e["field"] for e in caught.value.errors or []}
    assert fields == {"wheel.mass", "wheel.x", "y"}
    padding = b'"wheel":{"mass":74.5},' * (SMALL_ITEM // 20)
    large = b'{"preset":"meehan2020",' + padding + b'"wheel":{"mass":-1,"x":1},"y":2}'
    assert len(large) > SMALL_ITEM
    with pytest.raises(ProblemError) as caught:
        case_input.case_from_json(large)
    # The first offence in the body's order, and only that.
    assert [e["field"] for e in caught.value.errors or []] == ["wheel.x"]


@pytest.mark.parametrize(
    ("body", "detail"),
    [
        (b'{"wheel":[1],"a":1 garbage', "JSON is malformed"),
        (b"[" * 100_000 + b"]" * 100_000, "nests too deeply"),
        (
            b'{"preset":"meehan2020","wheel":{"mass":' + b"[" * 100_000 + b"]" * 100_000,
            "nests too deeply",
        ),
    ],
    ids=["shape-error-before-a-syntax-error", "deep", "deep-in-a-field"],
)
def test_malformed_bodies_are_400_whatever_comes_first(body: bytes, detail: str) -> None:
    with pytest.raises(ProblemError) as caught:
        case_input.case_from_json(body)
    assert caught.value.status == 400
    assert "not valid JSON" in caught.value.detail and detail in caught.value.detail


@pytest.mark.parametrize("literal", [b"NaN", b"Infinity", b"-Infinity"])
def test_non_finite_literals_are_named_by_their_field(literal: bytes) -> None:
    # Not JSON, but pydantic reads them: the caller learns the field, not a byte offset.
    body = b'{"cases":[{"preset":"meehan2020"},{"preset":"meehan2020","wheel":{"mass":%s}}]}'
    with pytest.raises(ProblemError) as caught:
        case_input.batch_from_json(body % literal, LIMIT)
    assert caught.value.status == 422
    [error] = caught.value.errors or []
    assert error["field"] == "cases.1.wheel.mass"
    assert error["message"] == "not a finite number; allowed [0.1, 10000] kg"


def test_csv_columns_are_checked_at_the_header() -> None:
    rows = b"\n".join([b"meehan2020," + b",".join([b"x"] * 100)] * LIMIT)
    header = b"preset," + b",".join(b"wheel.x%d" % i for i in range(100))
    problem, _ = _refusal(case_input.batch_from_csv, header + b"\n" + rows, LIMIT)
    assert problem.status == 422 and "'wheel.x0' is not a case field" in problem.detail
    assert len(problem.errors or []) == MAX_REPORTED_ERRORS
    with pytest.raises(ProblemError) as caught:
        case_input.batch_from_csv(b"preset,wheel.mass,wheel.mass\nmeehan2020,70,71\n", LIMIT)
    assert caught.value.status == 400 and "'wheel.mass' comes twice" in caught.value.detail
