"""A network's cases as one stream (CSV, or NDJSON: one case per line) of any length,
answered in the same format block by block, in memory that does not grow with its length.

:class:`RowSplitter` cuts the bytes as they arrive into blocks of whole rows (a CSV row may
hold quoted line breaks); :class:`PredictionStream` answers each block as a batch with
``?on_error=report`` (:mod:`service.batch_rows`, :mod:`service.batch_answers`), each bad
row in its place, its problem naming the row by its number in the stream (``cases.N``, from
0) and, in CSV, by its line (the header is line 1) and column. The CSV columns of every
block are those the header implies, so that the blocks join into one table. The HTTP
endpoint and ``squeal predict --csv/--ndjson`` feed it the same way.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

from service import batch_rows
from service.batch_answers import answered
from service.body_validation import readable
from service.case_input import CURVING, DOMAIN_LEAVES, MODE_LEAVES, MODES
from service.csv_answers import prediction_csv
from service.problems import ProblemError
from service.responses import encode

CSV = "text/csv"
NDJSON = "application/x-ndjson"
#: Rows answered together: enough that a block's fixed costs vanish per row, few enough that
#: a block's objects stay a few tens of MB.
BLOCK_ROWS = 5_000
#: Longest row [bytes]: a case of 32 wheel modes, every field written out, is about 10 kB.
MAX_ROW_BYTES = 1 << 20


@dataclass(frozen=True)
class Block:
    """Whole rows of a stream: their bytes (each a row without its line break; CSV keeps
    its blank lines, which count as lines) and the stream line each starts on."""

    rows: list[bytes]
    lines: list[int]


class RowSplitter:
    """Cuts a byte stream into blocks of ``block_rows`` whole rows; for CSV the first row is
    the header (:attr:`header`), kept apart."""

    def __init__(self, csv: bool, block_rows: int = BLOCK_ROWS) -> None:
        self.csv = csv
        self.block_rows = block_rows
        self.header: bytes | None = None
        self._rest = b""
        self._rows: list[bytes] = []
        self._lines: list[int] = []
        self._line = 1  # the stream line the next row starts on

    def feed(self, chunk: bytes) -> list[Block]:
        """The blocks that ``chunk`` completes."""
        rows, self._rest = self._split(self._rest + chunk)
        blocks = self._blocks(rows)
        if len(self._rest) > MAX_ROW_BYTES:
            raise ProblemError(
                400,
                f"line {self._line}: a row longer than {MAX_ROW_BYTES:,} bytes; no case is "
                "that long.",
            )
        return blocks

    def close(self) -> list[Block]:
        """The last blocks, once the stream has ended."""
        rows = [self._rest] if self._rest.strip() else []
        self._rest = b""
        blocks = self._blocks(rows)
        if self._rows:
            blocks.append(Block(self._rows, self._lines))
            self._rows, self._lines = [], []
        return blocks

    def _split(self, data: bytes) -> tuple[list[bytes], bytes]:
        """The whole rows of ``data`` and what follows the last."""
        if not self.csv or b'"' not in data:
            *rows, rest = data.split(b"\n")
            return rows, rest
        # A quoted cell may hold line breaks: a row ends at a line break after an even
        # number of quotes ("" inside a quoted cell counts twice).
        rows, start, quotes, at = [], 0, 0, 0
        while (end := data.find(b"\n", at)) >= 0:
            quotes += data.count(b'"', at, end)
            at = end + 1
            if quotes % 2 == 0:
                rows.append(data[start:end])
                start, quotes = at, 0
        return rows, data[start:]

    def _blocks(self, rows: list[bytes]) -> list[Block]:
        blocks = []
        for row in rows:
            line = self._line
            self._line += row.count(b"\n") + 1
            if not row.strip() and (not self.csv or self.header is None):
                continue  # no case: NDJSON's blank lines, and CSV's before the header
            if self.csv and self.header is None:
                self.header = row
                continue
            self._rows.append(row)
            self._lines.append(line)
            if len(self._rows) >= self.block_rows:
                blocks.append(Block(self._rows, self._lines))
                self._rows, self._lines = [], []
        return blocks


class PredictionStream:
    """Answers the blocks of one stream, in order."""

    def __init__(self, csv: bool, include_inputs: bool = False) -> None:
        self.csv = csv
        self.include_inputs = include_inputs
        self.splitter = RowSplitter(csv)
        self.rows = 0  # rows answered so far: the stream number of the next block's first
        self._layout: dict[str, Any] | None = None

    def answer(self, block: Block) -> bytes:
        """The answer of one block: CSV lines (the header with the first) or NDJSON lines."""
        bad: dict[int, dict[str, Any]] = {}
        if self.csv:
            assert self.splitter.header is not None  # a CSV block follows its header
            body = b"\n".join([self.splitter.header, *block.rows]) + b"\n"
        else:
            body, bad = _json_body(block.rows)
        rows = batch_rows.read_batch(body, self.csv, len(block.rows), True)
        if bad:
            rows = replace(rows, errors={**rows.errors, **bad})
        answers = answered(rows, "energy_balance", True, self.include_inputs)
        first, self.rows = self.rows, self.rows + rows.size
        # Line 2 of a CSV block's body is the block's first line in the stream.
        shift = block.lines[0] - 2 if self.csv else None
        errors = {
            i: _renumbered(p, i, first + i, shift, None if self.csv else block.lines[i])
            for i, p in answers.rows.errors.items()
        }
        answers = replace(answers, rows=replace(answers.rows, errors=errors))
        if self.csv:
            header = self._layout is None
            return answers.csv(**self._csv_layout(), errors=True, header=header)
        return b"".join(encode(item) + b"\n" for item in answers.json())

    def problem_row(self, problem: ProblemError) -> bytes:
        """The row that ends a stream broken after its first block: NDJSON ``{"error": …}``,
        CSV a row of empty cells but its ``error``."""
        if not self.csv:
            return encode({"error": problem.body()}) + b"\n"
        layout = self._csv_layout()
        inputs = layout["inputs"]
        return prediction_csv(
            None,
            None,
            None,
            1,
            [None] if layout["ids"] else None,
            [None] if inputs is not None else None,
            inputs or (),
            [problem.detail],
            layout["modes"],
            header=False,
        )

    def _csv_layout(self) -> dict[str, Any]:
        """The columns every block of this stream has: those its header implies."""
        if self._layout is None:
            assert self.splitter.header is not None
            names = [
                h.strip().strip('"') for h in self.splitter.header.decode("utf-8-sig").split(",")
            ]
            modes = {int(n.split(".")[2]) for n in names if n.startswith(f"{MODES}.")}
            most = max(modes) + 1 if modes else 0
            inputs = None
            if self.include_inputs:
                inputs = DOMAIN_LEAVES + (CURVING if any(n in CURVING for n in names) else ())
                inputs += tuple(f"{MODES}.{k}.{leaf}" for k in range(most) for leaf in MODE_LEAVES)
            self._layout = {"ids": "id" in names, "inputs": inputs, "modes": most}
        return self._layout


def _json_body(lines: list[bytes]) -> tuple[bytes, dict[int, dict[str, Any]]]:
    """NDJSON lines as a batch body; a line that is not JSON is an empty case in its place,
    its problem apart."""
    body = b'{"cases":[' + b",".join(lines) + b"]}"
    try:
        readable(body)
        return body, {}
    except ProblemError:
        pass
    bad: dict[int, dict[str, Any]] = {}
    items = list(lines)
    for i, item in enumerate(items):
        try:
            readable(item)
        except ProblemError as exc:
            bad[i] = exc.body()
            items[i] = b"{}"
    return b'{"cases":[' + b",".join(items) + b"]}", bad


_CSV_LINE = re.compile(r"^CSV line (\d+)")


def _renumbered(
    problem: dict[str, Any], row: int, number: int, shift: int | None, line: int | None
) -> dict[str, Any]:
    """A block row's problem, its row named by its number in the stream (``cases.N``) and
    its CSV lines by the stream's (``shift`` lines on), or given the NDJSON ``line``."""
    own = re.compile(rf"^cases\.{row}(?=[.:\s]|$)")
    errors = []
    for error in problem.get("errors") or []:
        e = {**error, "field": own.sub(f"cases.{number}", error.get("field", ""))}
        if shift is not None and "line" in e:
            e["line"] = str(int(e["line"]) + shift)
        if line is not None:
            e["line"] = str(line)
        errors.append(e)
    detail = own.sub(f"cases.{number}", problem["detail"])
    if shift is not None:
        detail = _CSV_LINE.sub(lambda m: f"CSV line {int(m[1]) + shift}", detail)
    elif line is not None:
        detail = f"line {line}: {detail}"
    out = {**problem, "detail": detail}
    if errors:
        out["errors"] = errors
    return out


def stream_lines(stream: PredictionStream, chunks: Iterator[bytes]) -> Iterator[bytes]:
    """The answer of a whole stream read from ``chunks`` (the CLI's file), block by block."""
    for chunk in chunks:
        for block in stream.splitter.feed(chunk):
            yield stream.answer(block)
    for block in stream.splitter.close():
        yield stream.answer(block)
    if stream.csv and stream.splitter.header is None:
        raise ProblemError(400, "The CSV stream has no header row.")
