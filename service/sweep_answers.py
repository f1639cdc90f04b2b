"""A sweep evaluated and answered: the domain's swept results (:mod:`domain.sweep`), each
output over the grid, as JSON nested arrays of the grid's shape or as long CSV.

Every number is the domain's: /predict's fields come from
:data:`service.responses.FIELD_SOURCES`, the one mapping from the domain's prediction to the
answer's fields; /stability's from :data:`STABILITY_SOURCES` below, the arrays its answer
reads.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from operator import attrgetter
from typing import Any

import numpy as np
import orjson
import polars as pl

from domain.prediction import SquealPrediction
from domain.stability import StabilityAnalysis
from domain.sweep import Swept, analyse_sweep, predict_sweep
from service.csv_answers import column_values
from service.responses import FIELD_SOURCES, UNPREDICTABLE_LABELS
from service.schemas import SWEEP_PREDICTION_OUTPUTS, SWEEP_STABILITY_OUTPUTS
from service.sweep_request import Sweep

if set(SWEEP_PREDICTION_OUTPUTS) != set(FIELD_SOURCES):
    raise ImportError("the sweep's outputs and /predict's result fields disagree")


def _mode(of: Callable[[StabilityAnalysis], Any], k: int) -> Callable[[StabilityAnalysis], Any]:
    return lambda a: of(a)[..., k]


def _stability_sources() -> dict[str, tuple[str, Callable[[StabilityAnalysis], Any]]]:
    lin = attrgetter("linearisation")
    modes = attrgetter("linearisation.modes")
    op = attrgetter("linearisation.operating_point")
    per_mode: dict[str, Callable[[StabilityAnalysis], Any]] = {
        "modes.{k}.frequency": lambda a: modes(a).frequency,
        "modes.{k}.growth_rate": lambda a: lin(a).growth_rates,
        "modes.{k}.modal_damping": lambda a: modes(a).system_modal_damping,
        "modes.{k}.effective_damping": lambda a: lin(a).effective_damping,
        "exact.{k}.frequency": attrgetter("exact.frequencies"),
        "exact.{k}.growth_rate": attrgetter("exact.growth_rates"),
        "operating_point.{k}.frequency": lambda a: op(a).frequencies,
        "operating_point.{k}.growth_rate": lambda a: op(a).growth_rates,
    }
    found: dict[str, tuple[str, Callable[[StabilityAnalysis], Any]]] = {
        "discriminant": ("number", lambda a: modes(a).discriminant),
        "coupling_factor": ("number", lambda a: modes(a).coupling_factor),
        "uncoupled_frequencies.wheel": ("nullable", attrgetter("wheel_frequency")),
        "uncoupled_frequencies.rail": ("number", attrgetter("rail_frequency")),
    }
    for pattern, of in per_mode.items():
        for k in (0, 1):
            found[pattern.format(k=k)] = ("number", _mode(of, k))
    return found


#: Where each /stability output of a sweep comes from: its kind (as FIELD_SOURCES's) and
#: the analysis's array (rows first).
STABILITY_SOURCES = _stability_sources()
if set(STABILITY_SOURCES) != set(SWEEP_STABILITY_OUTPUTS):
    raise ImportError("the sweep's stability outputs and their sources disagree")


@dataclass(frozen=True)
class SweepAnswer:
    """Each output of a sweep over its grid: float arrays (NaN where a point has no value),
    bool arrays, or object arrays of labels and None."""

    sweep: Sweep
    outputs: dict[str, np.ndarray[Any, Any]]
    kinds: dict[str, str]

    def json(self) -> bytes:
        """The SweepResponse JSON: numbers as written by orjson (NaN as null)."""
        axes = [
            {"field": a.field, "values": v, "relative": a.relative, "unit": u}
            for a, v, u in zip(self.sweep.axes, self.sweep.grid.axes, self.sweep.units, strict=True)
        ]
        results = {
            name: (values.tolist() if values.dtype == object else values)
            for name, values in self.outputs.items()
        }
        return orjson.dumps({"axes": axes, "results": results}, option=orjson.OPT_SERIALIZE_NUMPY)

    def csv(self) -> bytes:
        """The long format: a line per grid point (C order), the axis columns, then the
        outputs (scope.warnings as ';'-joined codes)."""
        grid = self.sweep.grid
        points = grid.points()
        # A relative axis holds factors, not the field's values: its column says so.
        columns = [
            pl.Series(f"{a.field}.factor" if a.relative else a.field, points[:, k], pl.Float64)
            for k, a in enumerate(self.sweep.axes)
        ]
        for name, values in self.outputs.items():
            flat = values.reshape(-1)
            kind = self.kinds[name]
            if kind == "flags":
                spelled = [";".join(v) if v else None for v in flat.tolist()]
                columns.append(pl.Series(name, spelled, dtype=pl.String))
            elif kind in ("bool", "int"):
                typed = pl.Boolean if kind == "bool" else pl.Int64
                values_or_none = flat.tolist() if flat.dtype == object else flat
                columns.append(pl.Series(name, values_or_none, dtype=typed))
            elif values.dtype == object:
                columns.append(pl.Series(name, flat.tolist(), dtype=pl.String))
            else:
                columns.append(pl.Series(name, flat, dtype=pl.Float64, nan_to_null=True))
        frame = pl.DataFrame(columns)
        return frame.write_csv(null_value="").encode()


def _grid_values(kind: str, values: Any, labels: dict[int, str] | None, done: Any) -> Any:
    """An output's grid of values, each point without an answer NaN or None."""
    found: np.ndarray[Any, Any]
    if kind == "flags":
        spelled, _ = column_values(kind, values, None)  # ';'-joined codes, as the CSV answer
        # An answered point without warnings has none ([]), as /predict answers it.
        codes = [[] if s is None else s.split(";") for s in spelled.reshape(-1).tolist()]
        listed = np.empty(len(codes), dtype=object)
        listed[:] = codes
        found = listed.reshape(values.shape)
    elif kind == "label":
        found, _ = column_values(kind, values, labels)
    elif kind in ("bool", "int"):
        found = values.astype(bool if kind == "bool" else np.int64)
        if not done.all():
            found = found.astype(object)
    else:
        found = np.asarray(values, dtype=float)
    if found.dtype == object:
        found[~done] = None
    elif found.dtype == float:
        found = np.where(done, found, np.nan)
    return found


def answer(sweep: Sweep) -> SweepAnswer:
    """Evaluate a sweep: the prediction where an output of /predict is asked for, the
    stability analysis where one of /stability is, each as one call over the grid."""
    wanted = sweep.outputs
    predicted: Swept[SquealPrediction] | None = None
    analysed: Swept[StabilityAnalysis] | None = None
    # The prediction where a field of /predict is asked for, or nothing of /stability.
    if any(n in FIELD_SOURCES for n in wanted) or not any(n in STABILITY_SOURCES for n in wanted):
        predicted = predict_sweep(sweep.grid)
    if any(n in STABILITY_SOURCES for n in wanted):
        analysed = analyse_sweep(sweep.grid)
    first = predicted if predicted is not None else analysed
    assert first is not None
    done = first.computed()
    outputs: dict[str, np.ndarray[Any, Any]] = {}
    kinds: dict[str, str] = {}
    for name in wanted:
        if name == "unpredictable":
            found, _ = column_values("label", first.unpredictable_code, UNPREDICTABLE_LABELS)
            outputs[name], kinds[name] = found, "label"
            continue
        if name == "wheel_mode":
            # The dominant mode's place in wheel.modes (1-based), as /predict's wheel_mode;
            # null for a wheel of one mode given without wheel.modes.
            given = sweep.case.wheel is not None and sweep.case.wheel.modes is not None
            if given:
                outputs[name] = _grid_values("int", first.dominant_mode() + 1, None, done)
            else:
                outputs[name] = np.full(first.shape, None, dtype=object)
            kinds[name] = "int"
            continue
        if name in FIELD_SOURCES:
            assert predicted is not None
            kind, of, labels_of = FIELD_SOURCES[name]
            values = predicted.values(of)
        else:
            assert analysed is not None
            kind, stab = STABILITY_SOURCES[name]
            labels_of = None
            values = analysed.values(stab)
        outputs[name] = _grid_values(kind, values, labels_of, done)
        kinds[name] = kind
    return SweepAnswer(sweep, outputs, kinds)
