"""The CSV answer, written column by column, against the standard library's csv writer."""

from __future__ import annotations

import csv
import io
from operator import attrgetter

import numpy as np

from conftest import random_cases
from domain.prediction import predict
from service.responses import CSV_COLUMNS, prediction_records, records_csv


def test_csv_is_what_the_csv_module_writes() -> None:
    # Random cases: every amplitude status, absent numbers, warnings, both positions.
    records = prediction_records(predict(random_cases(np.random.default_rng(41), 3000)))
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
    assert records_csv(records) == out.getvalue().encode()
    assert b",," in records_csv(records)  # the batch does hold absent numbers (empty cells)
