"""The CSV answer, written column by column, against the standard library's csv writer
fed with the JSON records."""

from __future__ import annotations

import csv
import io
from operator import attrgetter

import numpy as np

from conftest import random_cases
from domain.prediction import predict
from service.csv_answers import prediction_csv
from service.responses import CSV_COLUMNS, prediction_records


def test_csv_is_what_the_csv_module_writes() -> None:
    # Random cases: every amplitude status, absent numbers, warnings, both positions.
    prediction = predict(random_cases(np.random.default_rng(41), 3000))
    records = prediction_records(prediction)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for record in records:
        values = [attrgetter(c)(record) for c in CSV_COLUMNS[:-1]]
        writer.writerow(
            [("true" if v else "false") if isinstance(v, bool) else ("" if v is None else v)
             for v in values]
            + [";".join(w.code for w in record.scope.warnings)]
        )  # fmt: skip
    # Written from the prediction's columns, it is the table the JSON records make, cell for
    # cell (numbers as the same floats: polars spells some differently, 0.00001 for 1e-05).
    written = prediction_csv(prediction).decode()
    expected = list(csv.reader(io.StringIO(out.getvalue())))
    found = list(csv.reader(io.StringIO(written)))
    assert found[0] == expected[0] and len(found) == len(expected) == 3001
    for got, want in zip(found[1:], expected[1:], strict=True):
        assert [_number(c) for c in got] == [_number(c) for c in want]
    assert ",," in written  # absent numbers (empty cells) are there


def _number(cell: str) -> float | str:
    try:
        return float(cell)
    except ValueError:
        return cell
