"""POST /mitigate and /mitigate/batch: cases to the domain's lever thresholds
(:mod:`domain.mitigation`) and back, each lever ranked by the change it needs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import msgspec
import numpy as np

from domain.mitigation import Lever, Thresholds, lever_thresholds
from domain.prediction import SquealPrediction, predict
from domain.stability import StabilityAnalysis, stability_analysis
from domain.wheel_modes import dominant_modes
from service.batch_rows import CaseRows, read_batch, read_case
from service.case_input import WheelRows
from service.flat_rows import flat_csv
from service.problems import ProblemError
from service.responses import encode, optimum_columns, require_computed
from service.schemas import (
    LeverAnswer,
    LeverTarget,
    Mitigation,
    Optimum,
    WheelModeMitigation,
    valid_range,
)
from service.struct_models import struct_for

#: Each lever's name in an answer and the case field it moves (the rail damping factor
#: multiplies both of the rail's dampings).
LEVER_FIELDS: dict[Lever, tuple[str, str]] = {
    Lever.WHEEL_DAMPING: ("wheel_damping", "wheel.damping"),
    Lever.RAIL_DAMPING: ("rail_damping", "rail.damping"),
    Lever.SLIDING_SLOPE: ("sliding_slope", "creep.sliding_slope"),
    Lever.STATIC_FRICTION: ("static_friction", "creep.static_friction"),
    Lever.ANGLE_OF_ATTACK: ("angle_of_attack", "operation.angle_of_attack"),
    Lever.CONTACT_ANGLE: ("contact_angle", "contact.angle"),
    Lever.ROLLING_SPEED: ("rolling_speed", "operation.rolling_speed"),
}


def _bounds() -> dict[Lever, tuple[float, float]]:
    """Each lever's range: its field's valid range (the rail's dampings' for the factor)."""
    vertical, lateral = valid_range("rail.vertical.damping"), valid_range("rail.lateral.damping")
    return {
        Lever.WHEEL_DAMPING: valid_range("wheel.damping"),
        Lever.RAIL_DAMPING: (max(vertical[0], lateral[0]), min(vertical[1], lateral[1])),
        Lever.SLIDING_SLOPE: valid_range("creep.sliding_slope"),
        Lever.STATIC_FRICTION: valid_range("creep.static_friction"),
        Lever.ANGLE_OF_ATTACK: valid_range("operation.angle_of_attack"),
        Lever.CONTACT_ANGLE: valid_range("contact.angle"),
        Lever.ROLLING_SPEED: valid_range("operation.rolling_speed"),
    }


BOUNDS = _bounds()


#: Directions by code: 0 no change, 1 raise, 2 lower, 3 no value.
_DIRECTIONS = ("none", "raise", "lower", None)
_Lever = struct_for(LeverAnswer, omit_defaults=True)
_Target = struct_for(LeverTarget)
_Optimum = struct_for(Optimum)
_Mitigation = struct_for(Mitigation, omit_defaults=True)
_Mode = struct_for(WheelModeMitigation)


def _direction(to: np.ndarray[Any, Any], current: np.ndarray[Any, Any]) -> list[int]:
    code = np.where(to > current, 1, np.where(to < current, 2, 0))
    found: list[int] = np.where(np.isnan(to), 3, code).ravel().tolist()
    return found


def _relative(to: np.ndarray[Any, Any], current: np.ndarray[Any, Any]) -> Any:
    with np.errstate(divide="ignore", invalid="ignore"):
        return (to - current) / np.abs(current)


@dataclass(frozen=True)
class _Levers:
    """Every lever of every row as flat lists, row by row (lever k of row i at i·levers + k;
    NaN for null: the encoder writes it so), ready to place in answers. Flat, and each
    lever's range one shared list where the batch has one: ten thousand rows' nested lists
    kept the cyclic collector busy for longer than the answers took to build."""

    levers: int  #: levers per row
    current: list[float]
    threshold: list[float]
    change: list[float]
    direction: list[int]
    feasible: list[bool]
    level: list[float]
    ranges: list[list[float]]
    order: list[int]  #: each row's levers, ranked (lever numbers, row by row)
    target: list[Any] | None  #: each row's and lever's LeverTarget struct


def _ranges(low: np.ndarray[Any, Any], high: np.ndarray[Any, Any]) -> list[list[float]]:
    """Each row's and lever's [low, high]: one list for a lever whose range is the batch's."""
    rows, levers = low.shape
    columns: list[list[list[float]]] = []
    for k in range(levers):
        lo, hi = low[:, k], high[:, k]
        if (
            rows
            and np.array_equal(lo, lo[:1].repeat(rows), equal_nan=True)
            and (np.array_equal(hi, hi[:1].repeat(rows), equal_nan=True))
        ):
            columns.append([[float(lo[0]), float(hi[0])]] * rows)
        else:
            columns.append(np.stack([lo, hi], axis=-1).tolist())
    return [columns[k][i] for i in range(rows) for k in range(levers)]


def _levers(t: Thresholds, targeted: bool) -> _Levers:
    change = _relative(t.threshold, t.current)
    # Ranked by the relative change; a lever whose own value is zero by its absolute change,
    # after those; a lever without a threshold last, in the order of the levers.
    key = np.where(np.isfinite(change), np.abs(change), np.inf)
    key2 = np.where(np.isfinite(t.threshold), np.abs(t.threshold - t.current), np.inf)
    position = np.broadcast_to(np.arange(len(t.levers)), key.shape)
    order = np.lexsort((position, key2, key))
    targets = None
    if targeted:
        targets = [
            _Target(value=v, change=c, direction=_DIRECTIONS[d], feasible=v == v)
            for v, c, d in zip(
                t.target.ravel().tolist(),
                _relative(t.target, t.current).ravel().tolist(),
                _direction(t.target, t.current),
                strict=True,
            )
        ]
    return _Levers(
        levers=len(t.levers),
        current=t.current.ravel().tolist(),
        threshold=t.threshold.ravel().tolist(),
        change=change.ravel().tolist(),
        direction=_direction(t.threshold, t.current),
        feasible=np.isfinite(t.threshold).ravel().tolist(),
        level=t.level_after.ravel().tolist(),
        ranges=_ranges(t.low, t.high),
        order=order.ravel().tolist(),
        target=targets,
    )


#: Each lever's name and field, by its position in :data:`BOUNDS`.
_NAMES = [LEVER_FIELDS[lever] for lever in BOUNDS]


def _lever_answers(v: _Levers, row: int, mode: int | None) -> list[Any]:
    current, threshold, change = v.current, v.threshold, v.change
    direction, feasible, level, ranges = v.direction, v.feasible, v.level, v.ranges
    targets = v.target
    first = row * v.levers
    answers = []
    for k in v.order[first : first + v.levers]:
        name, field = _NAMES[k]
        if mode is not None and field == "wheel.damping":
            field = f"wheel.modes.{mode}.damping"
        at = first + k
        answer = _Lever(
            lever=name,
            field=field,
            current=current[at],
            threshold=threshold[at],
            change=change[at],
            direction=_DIRECTIONS[direction[at]],
            feasible=feasible[at],
            spl_after=level[at],
            range=ranges[at],
        )
        if targets is not None:
            answer.target = targets[at]
        answers.append(answer)
    return answers


@dataclass(frozen=True)
class _Rows:
    """What the answers of a batch's rows are made of: each row's prediction and optima,
    the levers of each row and of each wheel."""

    squeal: list[bool]
    growth_rate: list[float]
    spl: list[float]
    frequency: list[float]
    optimum: list[Any]  #: each row's Optimum struct
    levers: _Levers  #: of each row (a case, or a wheel mode)
    wheel_levers: _Levers | None  #: of each case whose wheel has several modes' rows

    def fields(self, row: int, mode: int | None, levers: _Levers, at: int) -> dict[str, Any]:
        squeal = self.squeal[row]
        return {
            "squeal": squeal,
            "kind": "mitigation" if squeal else "margin",
            "growth_rate": self.growth_rate[row],
            "spl": self.spl[row],
            "frequency": self.frequency[row],
            "levers": _lever_answers(levers, at, mode),
            "optimum": self.optimum[row],
        }


def _case_answer(r: _Rows, case: int, case_id: str | None, wheels: WheelRows | None) -> Any:
    if wheels is None or not wheels.given[case]:
        row = case if wheels is None else wheels.starts[case]
        squeal = r.squeal[row]
        answer = _Mitigation(
            squeal=squeal,
            kind="mitigation" if squeal else "margin",
            growth_rate=r.growth_rate[row],
            spl=r.spl[row],
            frequency=r.frequency[row],
            levers=_lever_answers(r.levers, row, None),
            optimum=r.optimum[row],
        )
    else:
        # The wheel's levers: those that change its verdict, its modes' largest growth.
        assert r.wheel_levers is not None
        start, count = wheels.starts[case], wheels.counts[case]
        growth = np.asarray(r.growth_rate[start : start + count])
        dominant = start + int(dominant_modes(growth, [count])[0])
        modes = [
            _Mode(
                index=row - start + 1,
                label=wheels.labels[row],
                **r.fields(row, row - start, r.levers, row),
            )
            for row in range(start, start + count)
        ]
        answer = _Mitigation(
            **r.fields(dominant, dominant - start, r.wheel_levers, case),
            wheel_mode=dominant - start + 1,
            wheel_modes=modes,
        )
    if case_id is not None:
        answer.id = case_id
    return answer


def _optima(a: StabilityAnalysis) -> list[Any]:
    columns = optimum_columns(a)
    names = list(columns)
    return [
        _Optimum(**dict(zip(names, values, strict=True)))
        for values in zip(*columns.values(), strict=True)
    ]


def _answers(
    rows: CaseRows, target_spl: float | None, p: SquealPrediction | None = None
) -> list[Any]:
    """The answers of a batch's good rows, in their order (``p``: their prediction, where
    it is made already)."""
    assert rows.batch is not None and rows.merged is not None
    if p is None:
        p = predict(rows.batch)
    wheels = rows.merged.wheels
    targeted = target_spl is not None
    wheel_levers = None
    if wheels is not None and any(wheels.given):
        # Each wheel as one: every lever moves all its modes (the damper its dominant one's).
        counts = np.asarray(wheels.counts)
        wheel_levers = _levers(
            lever_thresholds(rows.batch, BOUNDS, target_spl, modes=counts), targeted
        )
    r = _Rows(
        squeal=p.squeal.tolist(),
        growth_rate=p.growth_rate.tolist(),
        spl=p.spl.tolist(),
        frequency=p.frequency.tolist(),
        optimum=_optima(stability_analysis(rows.batch)),
        levers=_levers(lever_thresholds(rows.batch, BOUNDS, target_spl), targeted),
        wheel_levers=wheel_levers,
    )
    return [_case_answer(r, j, rows.ids[i], wheels) for j, i in enumerate(rows.rows)]


def mitigate(body: bytes, target_spl: float | None) -> Any:
    """The answer of a POST /mitigate body (the Mitigation schema); a 422 for a case the
    domain cannot compute."""
    rows = read_case(body)
    assert rows.batch is not None and rows.merged is not None  # one case: good or a problem
    p = predict(rows.batch)
    require_computed(p, "", rows.merged.wheels)
    return _answers(rows, target_spl, p)[0]


def mitigate_batch(
    body: bytes, csv: bool, limit: int, report: bool, target_spl: float | None
) -> list[Any]:
    """The answers of a POST /mitigate/batch body (JSON or CSV cases), one per request row:
    every good row's levers from one domain call, each bad row's ``{id, error}`` in its place
    with ``report`` (without, the request's 422)."""
    rows = read_batch(body, csv, limit, report)
    if rows.batch is not None and rows.batch.wheel_mass.size > limit:
        # Every mode of a wheel is searched and answered: the limit counts them.
        raise ProblemError(
            413,
            f"cases: {rows.batch.wheel_mass.size} wheel modes in all exceed the limit of "
            f"{limit} per request (a wheel given as wheel.modes counts each mode); send fewer "
            "cases.",
        )
    placed: list[Any] = [None] * rows.size
    p = None
    if rows.batch is not None:
        p = predict(rows.batch)
        rows, again = rows.computed(p, report)
        p = None if again else p
    if rows.batch is not None:
        for i, answer in zip(rows.rows, _answers(rows, target_spl, p), strict=True):
            placed[i] = answer
    for i, problem in rows.errors.items():
        placed[i] = {"id": rows.ids[i], "error": problem}
    return placed


def csv_answers(answers: list[Any]) -> bytes:
    """The answers as CSV, a row per case: each lever's fields under its name
    (``wheel_damping.threshold``) with its ``rank`` (1 the least change), the optimum's
    under ``optimum.``; a bad row's problem in ``error``. A wheel of several modes is
    answered by its dominant mode (``wheel_mode``)."""
    rows = []
    # Through JSON, so that a NaN is the null the JSON answer has (an empty cell).
    for answer in msgspec.json.decode(encode(answers)):
        if "error" in answer:
            rows.append({"id": answer.get("id"), "error": answer["error"]["detail"]})
            continue
        flat = {k: v for k, v in answer.items() if k not in ("levers", "wheel_modes")}
        ranked = {lever["lever"]: (rank, lever) for rank, lever in enumerate(answer["levers"], 1)}
        for name, _ in LEVER_FIELDS.values():  # the columns in one order, whatever the ranks
            rank, lever = ranked[name]
            flat[name] = {"rank": rank} | {k: v for k, v in lever.items() if k != "lever"}
        rows.append(flat)
    return flat_csv(rows)
