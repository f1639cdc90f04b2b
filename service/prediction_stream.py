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

import csv
import re
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

from service import batch_rows
from service.batch_answers import answered
from service.body_validation import check_members, readable
from service.case_input import CURVING, MODES, input_columns
from service.csv_answers import prediction_csv
from service.problems import ProblemError
from service.responses import encode
from service.schemas import Case

CSV = "text/csv"
NDJSON = "application/x-ndjson"
#: Rows answered together: enough that a block's fixed costs vanish per row, few enough that
#: a block's objects stay a few tens of MB.
BLOCK_ROWS = 5_000
#: Most bytes of a block: a block is cut at BLOCK_ROWS rows or at this, whichever comes
#: first, so that long rows (32 wheel modes each) cannot make a block of gigabytes.
BLOCK_BYTES = 8 << 20
#: Longest row [bytes]: a case of 32 wheel modes, every field written out, is about 10 kB.
MAX_ROW_BYTES = 1 << 20


@dataclass(frozen=True)
class Block:
    """Whole rows of a stream: their bytes (each a row without its line break; CSV keeps
    its blank lines, which count as lines) and the stream line each starts on."""

    rows: list[bytes]
    lines: list[int]


class RowSplitter:
    """Cuts a byte stream into blocks of whole rows (at most ``block_rows`` rows and about
    :data:`BLOCK_BYTES`); for CSV the first row is the header (:attr:`header`), kept apart.

    CSV rows end where the csv module ends them (a quoted cell may hold line breaks; a quote
    inside an unquoted cell is a character), found by the module itself wherever the data
    holds a quote.
    """

    def __init__(self, csv: bool, block_rows: int | None = None) -> None:
        self.csv = csv
        self.block_rows = BLOCK_ROWS if block_rows is None else block_rows
        self.header: bytes | None = None
        self._rest = b""
        self._rows: list[bytes] = []
        self._lines: list[int] = []
        self._bytes = 0
        self._line = 1  # the stream line the next row starts on
        self._fault: ProblemError | None = None

    def feed(self, chunk: bytes) -> list[Block]:
        """The blocks that ``chunk`` completes; a row found too long is the fault of the
        next call, so that the blocks before it are answered first."""
        if self._fault is not None:
            raise self._fault
        rows, self._rest = self._split(self._rest + chunk, final=False)
        blocks = self._blocks(rows)
        if len(self._rest) > MAX_ROW_BYTES:
            self._fault = ProblemError(
                400,
                f"line {self._line}: a row longer than {MAX_ROW_BYTES:,} bytes; no case is "
                "that long.",
            )
            self._rest = b""
            if self._rows:  # the rows before it, answered before the fault is
                blocks += self._emit()
        return blocks

    def close(self) -> list[Block]:
        """The last blocks, once the stream has ended."""
        if self._fault is not None:
            raise self._fault
        rows, _ = self._split(self._rest + b"\n", final=True) if self._rest.strip() else ([], b"")
        self._rest = b""
        blocks = self._blocks(rows)
        if self._rows:
            blocks += self._emit()
        return blocks

    def _split(self, data: bytes, final: bool) -> tuple[list[bytes], bytes]:
        """The whole rows of ``data`` and what follows the last."""
        *lines, rest = data.split(b"\n")
        if not self.csv or b'"' not in data:
            return lines, rest
        text = (
            line.decode("utf-8-sig" if k == 0 and self._line == 1 else "utf-8")
            for k, line in enumerate(lines)
        )
        rows: list[bytes] = []
        start = 0
        try:
            reader = csv.reader(text)
            for _ in reader:
                end = reader.line_num
                rows.append(b"\n".join(lines[start:end]))
                start = end
        except (UnicodeDecodeError, csv.Error):
            # From the row the module cannot read, by lines: the block's reading names the
            # fault (not UTF-8, a cell over its bound), and the rows before it stand.
            return rows + lines[start:], rest
        if not final and rows and b'"' in rows[-1]:
            # The last row may be a quoted cell still open at the end of the data: it is
            # read again with the next chunk.
            start -= rows.pop().count(b"\n") + 1
        return rows, b"\n".join([*lines[start:], rest])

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
            self._bytes += len(row) + 1
            if len(self._rows) >= self.block_rows or self._bytes >= BLOCK_BYTES:
                blocks += self._emit()
        return blocks

    def _emit(self) -> list[Block]:
        rows, lines = self._rows, self._lines
        self._rows, self._lines, self._bytes = [], [], 0
        if not any(row.strip() for row in rows):
            return []  # blank lines only: no case to answer
        return [Block(rows, lines)]


class PredictionStream:
    """Answers the blocks of one stream, in order."""

    def __init__(self, csv: bool, include_inputs: bool = False) -> None:
        self.csv = csv
        self.include_inputs = include_inputs
        self.splitter = RowSplitter(csv)
        self.rows = 0  # rows answered so far: the stream number of the next block's first
        self._layout: dict[str, Any] | None = None

    def answer(self, block: Block) -> bytes:
        """The answer of one block: CSV lines (the header with the first) or NDJSON lines.
        A problem of the whole block names its rows and lines as the stream's."""
        first = self.rows
        # Line 2 of a CSV block's body is the block's first line in the stream.
        shift = block.lines[0] - 2 if self.csv else None
        lines = None if self.csv else block.lines
        bad: dict[int, dict[str, Any]] = {}
        if self.csv:
            assert self.splitter.header is not None  # a CSV block follows its header
            body = b"\n".join([self.splitter.header, *block.rows]) + b"\n"
        else:
            body, bad = _json_body(block.rows)
        try:
            rows = batch_rows.read_batch(body, self.csv, len(block.rows), True, bad)
        except ProblemError as exc:
            raise _renumbered_problem(exc, first, shift, lines) from None
        answers = answered(rows, "energy_balance", True, self.include_inputs)
        self.rows += rows.size
        errors = {
            i: _renumbered(p, first, shift, lines, own=i) for i, p in answers.rows.errors.items()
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
            text = self.splitter.header.decode("utf-8-sig")
            names = [h.strip() for h in next(csv.reader([text]), [])]
            modes = {int(n.split(".")[2]) for n in names if n.startswith(f"{MODES}.")}
            most = max(modes) + 1 if modes else 0
            inputs = None
            if self.include_inputs:
                inputs = input_columns(any(n in CURVING for n in names), most)
            self._layout = {"ids": "id" in names, "inputs": inputs, "modes": most}
        return self._layout


def _json_body(lines: list[bytes]) -> tuple[bytes, dict[int, dict[str, Any]]]:
    """NDJSON lines as a batch body, each line checked as the one JSON object of a case
    body would be (its members counted, its syntax read: trailing data, a second object
    or more than ten NaN literals are its own fault); a bad line is an empty case in its
    place, its problem apart."""
    bad: dict[int, dict[str, Any]] = {}
    items = list(lines)
    for i, item in enumerate(items):
        try:
            check_members(item, Case)
            items[i] = readable(item)
        except ProblemError as exc:
            problem = exc.body()
            for error in problem.get("errors") or []:
                if error.get("field") == "(body)":  # the line is the row's whole case
                    error["field"] = f"cases.{i}"
            bad[i] = problem
            items[i] = b"{}"
    return b'{"cases":[' + b",".join(items) + b"]}", bad


#: Where a problem names a row or a line: at the start of a field or of the detail (never
#: inside a value it quotes).
_CASE_NUMBER = re.compile(r"^cases\.(\d+)\b")
_CSV_LINE = re.compile(r"^CSV line (\d+)")


def _renumbered(
    problem: dict[str, Any],
    first: int,
    shift: int | None,
    lines: list[int] | None,
    own: int | None = None,
) -> dict[str, Any]:
    """A block's problem document with its rows named as the stream's: ``cases.K`` becomes
    ``cases.<first + K>``, a CSV line is ``shift`` lines on, an NDJSON row gains its stream
    ``line`` (``own``: the block row the problem is of)."""

    def case(m: re.Match[str]) -> str:
        return f"cases.{first + int(m[1])}"

    def line_of(field: str) -> int | None:
        found = _CASE_NUMBER.match(field)
        k = int(found[1]) if found else own
        return None if lines is None or k is None or k >= len(lines) else lines[k]

    errors = []
    for error in problem.get("errors") or []:
        e = {**error, "field": _CASE_NUMBER.sub(case, error.get("field", ""))}
        if shift is not None and "line" in e:
            e["line"] = str(int(e["line"]) + shift)
        at = line_of(error.get("field", ""))
        if at is not None:
            e["line"] = str(at)
        errors.append(e)
    detail = _CASE_NUMBER.sub(case, problem["detail"])
    if shift is not None:
        detail = _CSV_LINE.sub(lambda m: f"CSV line {int(m[1]) + shift}", detail)
    elif lines is not None and own is not None:
        detail = f"line {lines[own]}: {detail}"
    out = {**problem, "detail": detail}
    if errors:
        out["errors"] = errors
    return out


def _renumbered_problem(
    problem: ProblemError, first: int, shift: int | None, lines: list[int] | None
) -> ProblemError:
    found = _renumbered(problem.body(), first, shift, lines)
    return ProblemError(problem.status, found["detail"], found.get("errors"), title=problem.title)


def stream_lines(stream: PredictionStream, chunks: Iterator[bytes]) -> Iterator[bytes]:
    """The answer of a whole stream read from ``chunks`` (the CLI's file), block by block."""
    for chunk in chunks:
        for block in stream.splitter.feed(chunk):
            yield stream.answer(block)
    for block in stream.splitter.close():
        yield stream.answer(block)
    if stream.csv and stream.splitter.header is None:
        raise ProblemError(400, "The CSV stream has no header row.")
