"""The one path from a case body to the domain's batch.

JSON is decoded by msgspec first; where it refuses a body the pydantic models decide. Past
decoding both share the merge and the builder, so the property here is that the two
decoders never disagree: on every body the service's answer (fast first) equals the answer
of the pydantic path alone, batch for batch or problem for problem.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import fields
from typing import Any

import msgspec
import numpy as np
import orjson
import pytest
from pydantic import ValidationError

from domain.batch import CaseBatch
from domain.parameters import PRESETS
from service import case_input
from service.batch_rows import on_lines, read_batch, read_case
from service.problems import ProblemError, from_validation_errors
from service.schemas import BatchRequest, Case
from service.struct_models import struct_for


def _case_batch(body: bytes) -> CaseBatch | None:
    """A single-case body to the domain's batch, as /predict and /stability read it."""
    return read_case(body).batch


def _resolved(case: Any) -> dict[str, Any]:
    """A case with its preset applied, as a job stores it."""
    return case_input.merged_cases([case], "").case(0, curving=False)


def _row(parsed: Any, i: int) -> dict[str, Any]:
    """CSV row i as the nested object the models read (its id alone where it is none)."""
    try:
        return parsed.nested(i) if i not in parsed.errors else {}
    except ProblemError:
        return {}


LIMIT = 10_000

#: Valid values for each leaf: (low, high) for numbers, else the choices.
VALID: dict[str, Any] = {
    "wheel.mass": (30.0, 150.0),
    "wheel.damping": (0.0, 1000.0),
    "wheel.stiffness": (1e9, 1e10),
    "wheel.position": ["leading_outer", "leading_inner"],
    "wheel.mode_angle": (0.0, math.pi / 2),
    "rail.vertical.mass": (10.0, 100.0),
    "rail.vertical.damping": (0.0, 3e4),
    "rail.vertical.stiffness": (1e8, 5e9),
    "rail.lateral.mass": (5.0, 50.0),
    "rail.lateral.damping": (0.0, 3e4),
    "rail.lateral.stiffness": (1e8, 5e9),
    "contact.stiffness": (5e8, 2e9),
    "contact.normal_load": (500.0, 5e4),
    "contact.angle": (0.0, math.pi / 2),
    "creep.static_friction": (0.2, 0.6),
    "creep.critical_creep": (0.003, 0.01),
    "creep.contact_parameter": (1e5, 1e6),
    "creep.slip_slope": (0.1, 0.5),
    "creep.sliding_slope": (-0.1, 0.0),
    "operation.angle_of_attack": (0.001, 0.04),
    "operation.rolling_speed": (5.0, 40.0),
    "acoustics.spl_offset": (100.0, 140.0),
}
INVALID = [-1.0, 0.0, "74.5", True, None, 2.0, [1], {"x": 1}, 10**400]


def _batch_from_json(body: bytes, limit: int) -> CaseBatch | None:
    return read_batch(body, False, limit, False).batch


def _batch_from_csv(body: bytes, limit: int) -> CaseBatch | None:
    return read_batch(body, True, limit, False).batch


def _set(case: dict[str, Any], path: str, value: Any) -> None:
    *heads, leaf = path.split(".")
    node = case
    for h in heads:
        child = node.get(h)
        if not isinstance(child, dict):
            child = node[h] = {}
        node = child
    node[leaf] = value


def _delete(case: dict[str, Any], path: str) -> None:
    *heads, leaf = path.split(".")
    node: Any = case
    for h in heads:
        node = node.get(h) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node.pop(leaf, None)


def _valid(rng: np.random.Generator, path: str) -> Any:
    spec = VALID[path]
    if isinstance(spec, list):
        return spec[rng.integers(len(spec))]
    return float(rng.uniform(*spec))


def random_case(rng: np.random.Generator) -> dict[str, Any]:
    """A preset (by name or written out) with a few mutations; most stay valid."""
    name = list(PRESETS)[rng.integers(len(PRESETS))]
    case = {"preset": name} if rng.random() < 0.5 else copy.deepcopy(PRESETS[name])
    for _ in range(rng.integers(0, 4)):
        roll = rng.random()
        path = list(VALID)[rng.integers(len(VALID))]
        if roll < 0.75:
            _set(case, path, _valid(rng, path))
        elif roll < 0.8:
            _set(case, path, INVALID[rng.integers(len(INVALID))])
        elif roll < 0.85:
            _delete(case, path)
        elif roll < 0.91:  # the rail in the contact direction, sometimes incomplete
            keys = ["mass", "damping", "stiffness"][: rng.integers(1, 4)]
            case["rail"] = {k: _valid(rng, f"rail.vertical.{k}") for k in keys}
        elif roll < 0.94:
            _set(case, f"{path}_x", 1.0)  # unknown field
        elif roll < 0.97:
            case["preset"] = "nope" if rng.random() < 0.5 else next(iter(PRESETS))
        else:
            case.pop("preset", None)
    return case


def _equal(a: CaseBatch, b: CaseBatch) -> None:
    for f in fields(a):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name), err_msg=f.name)


def _outcome(fn: Any, *args: Any) -> CaseBatch | ProblemError:
    try:
        return fn(*args)  # type: ignore[no-any-return]
    except ProblemError as exc:
        return exc


def _pydantic_batch(cases: Any) -> CaseBatch:
    try:
        items = (
            BatchRequest.model_validate_json(cases)
            if isinstance(cases, bytes)
            else BatchRequest.model_validate(cases)
        ).cases
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    case_input.check_count(len(items), LIMIT)
    return case_input.batch_from_cases(items)


def _pydantic_case(body: bytes) -> CaseBatch:
    try:
        case = Case.model_validate_json(body)
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    return case_input.batch_from_cases([case], prefix="")


def _agree(service: CaseBatch | ProblemError, schema: CaseBatch | ProblemError) -> None:
    if isinstance(schema, ProblemError):
        assert isinstance(service, ProblemError), schema.detail
        assert (service.status, service.detail, service.errors) == (
            schema.status,
            schema.detail,
            schema.errors,
        )
    else:
        assert not isinstance(service, ProblemError), service.detail
        _equal(service, schema)


def _without_nulls(node: dict[str, Any]) -> dict[str, Any]:
    """An explicit null is an absent field (the schema's default)."""
    return {
        k: _without_nulls(v) if isinstance(v, dict) else v for k, v in node.items() if v is not None
    }


def merged_by_dicts(case: dict[str, Any]) -> CaseBatch | None:
    """An independent merge: the previous release's nested-dict update (service/cases.py
    merged_case of 912eeae), read by the domain's own CaseBatch.from_case. A rail form that
    differs from the preset's replaces it whole; a contact-direction rail stands for equal
    vertical and lateral modes. None where a required value is missing."""
    name = case.get("preset")
    base: dict[str, Any] = copy.deepcopy(PRESETS[name]) if name else {}
    given = _without_nulls({k: v for k, v in case.items() if k != "preset"})
    rail = given.get("rail", {})
    flat_keys = ("mass", "damping", "stiffness")
    if any(k in rail for k in flat_keys) or (
        "mass" in base.get("rail", {}) and ("vertical" in rail or "lateral" in rail)
    ):
        base.pop("rail", None)
    for key, value in given.items():
        node = base.setdefault(key, {})
        for k, v in value.items():
            if isinstance(v, dict):
                node.setdefault(k, {}).update(v)
            else:
                node[k] = v
    rail = base.get("rail", {})
    if any(k in rail for k in flat_keys):
        one = {k: rail[k] for k in flat_keys if k in rail}
        base["rail"] = {"vertical": one, "lateral": one}
    try:
        return CaseBatch.from_case(base)
    except TypeError:  # a missing field
        return None


def _agree_with_dict_merge(service: CaseBatch, items: list[dict[str, Any]]) -> None:
    for i, item in enumerate(items):
        expected = merged_by_dicts(item)
        assert expected is not None, item
        for f in fields(expected):
            np.testing.assert_array_equal(
                getattr(service, f.name)[i], getattr(expected, f.name)[0], err_msg=f.name
            )


class _SchemaCalls:
    """Counts how often the service fell back to the pydantic models."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.count = 0
        real = case_input._validated

        def counted(parse: Any, body: Any) -> Any:
            self.count += 1
            return real(parse, body)

        monkeypatch.setattr(case_input, "_validated", counted)

    def fast(self, before: int, result: CaseBatch | ProblemError) -> bool:
        """The fast path alone produced ``result``, a batch."""
        return self.count == before and isinstance(result, CaseBatch)


def test_json_batches_agree_with_the_schema_path(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(20261213)
    calls = _SchemaCalls(monkeypatch)
    compared = 0
    for _ in range(300):
        items = [random_case(rng) for _ in range(rng.integers(1, 5))]
        body = json.dumps({"cases": items}).encode()  # json writes 10**400 as a literal
        before = calls.count
        service = _outcome(_batch_from_json, body, LIMIT)
        compared += calls.fast(before, service)
        schema = _outcome(_pydantic_batch, body)
        _agree(service, schema)
        if isinstance(service, CaseBatch):
            _agree_with_dict_merge(service, items)
    # Most bodies must reach the comparison of two computed batches by the fast path alone:
    # 166 of these 300 batches of one to four cases.
    assert compared >= 150


def test_single_cases_agree_with_the_schema_path(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(7)
    calls = _SchemaCalls(monkeypatch)
    compared = 0
    for _ in range(300):
        item = random_case(rng)
        body = json.dumps(item).encode()
        before = calls.count
        service = _outcome(_case_batch, body)
        compared += calls.fast(before, service)
        schema = _outcome(_pydantic_case, body)
        _agree(service, schema)
        if isinstance(service, CaseBatch):
            _agree_with_dict_merge(service, [item])
    assert compared >= 210  # 236 of 300


def _csv(rows: list[dict[str, Any]]) -> bytes:
    """Rows of flat dotted columns, every value written as a CSV cell."""
    columns = sorted({k for r in rows for k in r})
    lines = [",".join(columns)]
    for r in rows:
        lines.append(",".join("" if r.get(c) is None else str(r[c]) for c in columns))
    return ("\n".join(lines) + "\n").encode()


def _flat(case: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in case.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif not isinstance(v, (list, bool)) and v is not None:
            out[f"{prefix}{k}"] = v
    return out


def test_csv_batches_agree_with_the_schema_path(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(11)
    calls = _SchemaCalls(monkeypatch)
    compared = 0
    for _ in range(200):
        rows = [_flat(random_case(rng)) for _ in range(rng.integers(1, 5))]
        body = _csv(rows)
        before = calls.count
        service = _outcome(_batch_from_csv, body, LIMIT)
        compared += calls.fast(before, service)
        try:
            parsed = case_input.csv_rows(body)
        except ProblemError as exc:
            schema: CaseBatch | ProblemError = exc
        else:
            schema = _outcome(
                _pydantic_batch, {"cases": [_row(parsed, i) for i in range(len(parsed.cells))]}
            )
            if isinstance(schema, ProblemError):  # named by CSV line and column
                schema = on_lines(schema, parsed.lines)
        _agree(service, schema)
    assert compared >= 100  # 117 of 200


def test_the_common_bodies_take_the_fast_decoder() -> None:
    full = _resolved(case_input.preset("meehan2020"))
    for items in (
        [{"preset": "meehan2020"}],
        [full, full],
        [{"preset": "meehan2020"}, {"preset": "meehan2020-stiffness"}, full],
    ):
        body = orjson.dumps({"cases": items})
        msgspec.json.decode(body, type=struct_for(BatchRequest))  # raises if it declines
        _equal(_batch_from_json(body, LIMIT), _pydantic_batch({"cases": items}))


def test_presets_resolve_to_the_domain_parameter_sets() -> None:
    # The service's preset merge and the domain's own reading of the published sets agree.
    for name, values in PRESETS.items():
        by_name = _case_batch(orjson.dumps({"preset": name}))
        _equal(by_name, CaseBatch.from_case(values))


@pytest.mark.parametrize(
    ("case", "field"),
    [
        ({"preset": "meehan2020", "rail": {"mass": 50.0}}, "rail.damping"),
        ({"preset": "meehan2020", "rail": {"vertical": {"mass": 50.0}}}, None),
        ({"rail": {"vertical": {"mass": 50.0}}}, "rail.vertical.damping"),
        # Both forms, even with an empty vertical mode: refused by both decoders alike.
        (
            {
                "preset": "meehan2020",
                "rail": {"mass": 50.0, "damping": 1.0, "stiffness": 1e6, "vertical": {}},
            },
            "rail",
        ),
    ],
)
def test_rail_forms(case: dict[str, Any], field: str | None) -> None:
    # A contact-direction rail is given whole; a vertical/lateral one merges leaf by leaf.
    result = _outcome(_case_batch, orjson.dumps(case))
    if field is None:
        assert isinstance(result, CaseBatch)
        assert result.rail_vertical_mass[0] == 50.0
        assert result.rail_lateral_mass[0] == PRESETS["meehan2020"]["rail"]["lateral"]["mass"]
    else:
        assert isinstance(result, ProblemError)
        assert field in [e["field"] for e in result.errors or []]


@pytest.mark.parametrize("preset", ["meehan2020", "nope", ""])
@pytest.mark.parametrize("cell", ["nan", "inf", "-inf", "1e400"])
def test_csv_numbers_that_are_not_finite_are_refused(cell: str, preset: str) -> None:
    # Python reads these cells as floats; the decoders refuse them before any preset is
    # looked up or any field is found missing, and the schema words the problem.
    body = f"preset,wheel.mass\n{preset},{cell}\n".encode()
    problem = _outcome(_batch_from_csv, body, LIMIT)
    assert isinstance(problem, ProblemError) and problem.status == 422
    # A CSV row is named by its line (the header is line 1) and its column.
    assert [(e["line"], e["column"]) for e in problem.errors or []] == [("2", "wheel.mass")]


def test_stored_cases_of_either_rail_form_run() -> None:
    # A job stored by the previous release kept a contact-direction rail as it was given; one
    # stored now keeps vertical and lateral modes. Both rebuild the same batch.
    flat = {"mass": 56.5, "damping": 2.2e4, "stiffness": 2.7e9}
    old = copy.deepcopy(PRESETS["meehan2020"])
    old["rail"] = flat
    new = _resolved(Case.model_validate({"preset": "meehan2020", "rail": flat}))
    assert new["rail"] == {"vertical": flat, "lateral": flat}
    _equal(case_input.batch_from_stored(old), case_input.batch_from_stored(new))


def test_csv_bodies_past_the_limits_are_refused_at_once() -> None:
    import time as clock

    wide = ("preset," + ",".join(f"x{i}" for i in range(1_000_000)) + "\nmeehan2020\n").encode()
    started = clock.perf_counter()
    problem = _outcome(_batch_from_csv, wide, LIMIT)
    assert isinstance(problem, ProblemError) and problem.status == 400
    assert "1,000,001 columns" in problem.detail
    assert clock.perf_counter() - started < 0.1  # the header is counted, not parsed
    long_cell = b"preset,wheel.mass\nmeehan2020," + b"1" * 10_000 + b"\n"
    problem = _outcome(_batch_from_csv, long_cell, LIMIT)
    assert isinstance(problem, ProblemError) and problem.status == 400
    assert "CSV line 2" in problem.detail and "256 characters" in problem.detail
