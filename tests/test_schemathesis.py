"""Schemathesis over the committed spec against a real `squeal serve`: no server error, no
answer that does not match the spec, no schema-valid body refused but those the README
justifies (cross-field checks a JSON Schema cannot state)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from test_jobs import Server

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "openapi" / "openapi.json"

#: The operations whose body is a case (or a batch of them), the case schema shared.
CASE_OPERATIONS = (
    "POST /predict",
    "POST /predict/batch",
    "POST /stability",
    "POST /mitigate",
    "POST /mitigate/batch",
    "POST /simulate",
    "POST /campaigns",
    "POST /sweep",
)
#: (operation, check, why): the refusals a schema cannot rule out, justified in the README.
JUSTIFIED = (
    # duration × sample_rate beyond 2,000,000 samples, a rate below 8 per wheel period, a run
    # past the step budget: they relate fields (and the case's mode frequencies).
    *(
        (operation, "ST202", re.compile(r"simulation\.(sample_rate|duration)"))
        for operation in ("POST /simulate", "POST /campaigns", "Stateful tests")
    ),
    # Angles of exactly π/2, valid for the analytical model, divide the creepage (6) by zero:
    # the case schema is shared with /predict, where they stand.
    *(
        (operation, "ST202", re.compile(r"needs a (contact|mode) angle below"))
        for operation in ("POST /simulate", "POST /campaigns", "Stateful tests")
    ),
    # Fields each in range that together leave no tonal squeal to predict: a structure that
    # diverges statically, a steady state that diverges without oscillating, bilinear slopes
    # extrapolated past zero friction (relations of several fields).
    *(
        (
            operation,
            "ST202",
            re.compile(
                r"statically_divergent|diverges statically|non_oscillatory_growth|"
                r"diverges without oscillating|negative_friction|negative friction coefficient"
            ),
        )
        for operation in (*CASE_OPERATIONS, "Stateful tests")  # the same bodies, by links
    ),
    # A rail is given in one form, vertical and lateral or in the contact direction; a field
    # of one form makes that form's other fields required (a relation of fields).
    *(
        (operation, "ST202", re.compile(r"required with the rail given"))
        for operation in (*CASE_OPERATIONS, "Stateful tests")
    ),
    # Curve geometry whose estimated angle of attack, wheelbase / (2 · curve_radius), is
    # beyond the angle's bound (a ratio of two fields).
    *(
        (operation, "ST202", re.compile(r"above the largest angle of attack"))
        for operation in CASE_OPERATIONS
    ),
    # ?on_error=report answers 200 for a batch whose cases break the schema: each bad case is
    # reported in its place (issue 10's partial results).
    *(
        (operation, "ST201", re.compile(r"on_error=report"))
        for operation in ("POST /predict/batch", "POST /mitigate/batch")
    ),
    # A CSV body is a string to the schema; its header names the fields.
    *(
        (operation, "ST202", re.compile(r"Content-Type: text/csv"))
        for operation in ("POST /predict/batch", "POST /mitigate/batch")
    ),
    # So is a stream's, CSV or NDJSON: its header or its lines name the fields.
    ("POST /predict/stream", "ST202", re.compile(r"Content-Type: (text/csv|application/x-ndjson)")),
    # A risk analysis's uncertain fields are named by keys the schema cannot list (case
    # fields, those the case gives a value of where relative), and their distributions must
    # put weight inside the field's range: relations of the keys and the case.
    *(
        (operation, "ST202", re.compile(r"uncertainty\.|too many evaluations"))
        for operation in ("POST /risk", "POST /risk/batch")
    ),
    # A sweep's axes relate to each other and to the case: each value within its field's
    # range (times the case's own, where relative), a log scale's ends of one sign, the
    # curve geometry where the case gives it, at most a million points over both axes.
    (
        "POST /sweep",
        "ST202",
        re.compile(
            r"is outside its range|take \S+ \(the case's|a log scale needs|curve geometry|"
            r"each wheel mode has its own|grid points|no non-zero value to scale|"
            r"swept by axes|values; at most"
        ),
    ),
    # DELETE /simulate/{id} cancels a job; the job stays, cancelled, until it expires.
    ("Stateful tests", "ST301", re.compile(r"DELETE /simulate/")),
)


def _failures(report: str) -> list[tuple[str, str, str]]:
    """(operation, check code, the failure's text) of each failure in the report."""
    found = []
    blocks = re.split(r"\n_{5,} (.+?) _{5,}\n", report)
    for operation, body in zip(blocks[1::2], blocks[2::2], strict=True):
        for code in re.findall(r"^- (ST\d+|[A-Z][\w ]+)", body, re.M):
            found.append((operation.strip(), code.split()[0], body))
    return found


def test_schemathesis_finds_nothing_unjustified(tmp_path: Path) -> None:
    server = Server(tmp_path)
    server.start()
    try:
        run = subprocess.run(
            [
                str(Path(sys.executable).with_name("schemathesis")),
                "run",
                str(SPEC),
                "--url",
                server.url,
                "--checks",
                "all",
                "--max-examples",
                "5",
                "--generation-deterministic",
                "--workers",
                "2",
            ],
            capture_output=True,
            text=True,
            timeout=300,
            cwd=tmp_path,  # schemathesis keeps its cache in the working directory
        )
    finally:
        server.stop()
    report = run.stdout + run.stderr
    # 0 without failures, 1 with some (read below); anything else is schemathesis failing.
    assert run.returncode in (0, 1) and "API Operations" in report, report[-3000:]
    unjustified = [
        (operation, code)
        for operation, code, body in _failures(report)
        if not any(
            operation == op and code == check and why.search(body) for op, check, why in JUSTIFIED
        )
    ]
    assert not unjustified, report[-6000:]
    # Every operation of the committed spec was tested.
    operations = sum(len(methods) for methods in json.loads(SPEC.read_text())["paths"].values())
    assert f"Selected: {operations}/{operations}" in report
    assert f"Tested: {operations}" in report
