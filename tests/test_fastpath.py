"""The fast JSON path agrees with the schema path: it may decline, never differ."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np
import orjson
from hypothesis import given, settings
from hypothesis import strategies as st

from service import cases, fastpath
from service.problems import ProblemError

_numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.integers(-10, 10**12),
    st.sampled_from([0, 0.0, -0.0, 1e-300, 1.5707963267948966, 1.5707963267948968]),
)
_values = st.one_of(_numbers, st.none(), st.booleans(), st.text(max_size=3))
_leaf = st.sampled_from(
    [
        "mass",
        "damping",
        "stiffness",
        "position",
        "mode_angle",
        "angle",
        "normal_load",
        "static_friction",
        "critical_creep",
        "contact_parameter",
        "slip_slope",
        "sliding_slope",
        "angle_of_attack",
        "rolling_speed",
        "spl_offset",
        "bogus",
    ]
)
_section = st.dictionaries(
    _leaf, st.one_of(_values, st.sampled_from(["leading_outer", "leading_inner"])), max_size=4
)
_rail = st.one_of(
    _section,
    st.fixed_dictionaries({}, optional={"vertical": _section, "lateral": _section}),
)
_case = st.fixed_dictionaries(
    {},
    optional={
        "preset": st.sampled_from(["meehan2020", "meehan2020-stiffness", "nope", None]),
        "wheel": _section,
        "rail": _rail,
        "contact": _section,
        "creep": _section,
        "operation": _section,
        "acoustics": _section,
    },
)


def _slow(body: bytes) -> Any:
    try:
        return cases.resolve(cases.parse_batch(body, 10_000), prefix="cases.")
    except ProblemError as exc:
        return exc


@settings(max_examples=400, deadline=None)
@given(st.lists(_case, min_size=1, max_size=4))
def test_fast_path_never_accepts_what_the_schema_rejects(items: list[dict[str, Any]]) -> None:
    body = orjson.dumps({"cases": items})
    slow = _slow(body)
    try:
        fast = fastpath.resolve_batch(body, 10_000)
    except fastpath.IrregularInputError:
        return
    except ProblemError as exc:
        assert isinstance(slow, ProblemError) and slow.status == exc.status
        return
    assert not isinstance(slow, ProblemError), slow.detail
    for f in fields(fast):
        np.testing.assert_array_equal(getattr(fast, f.name), getattr(slow, f.name), err_msg=f.name)


def test_fast_path_takes_the_common_bodies() -> None:
    full = cases.merged_case(cases.preset("meehan2020"))
    for items in (
        [{"preset": "meehan2020"}],
        [full, full],
        [{"preset": "meehan2020"}, {"preset": "meehan2020-stiffness"}, full],
    ):
        body = orjson.dumps({"cases": items})
        fast = fastpath.resolve_batch(body, 10_000)
        slow = _slow(body)
        for f in fields(fast):
            np.testing.assert_array_equal(getattr(fast, f.name), getattr(slow, f.name))
