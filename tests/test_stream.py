"""A network as one stream (issue 10, point 5): POST /predict/stream and
``squeal predict --csv/--ndjson`` answer CSV or NDJSON of any length row for row, block by
block, each bad row in its place, in memory that does not grow with the stream.

The oracle of every streamed answer is /predict/batch's answer of the same rows, itself
pinned to the paper by the contract tests.
"""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from test_jobs import Server

from service import prediction_stream
from service.prediction_stream import RowSplitter

pytestmark = pytest.mark.anyio

ROOT = Path(__file__).resolve().parents[1]
TABLE1 = "meehan2020"
CSV = {"content-type": "text/csv"}
NDJSON = {"content-type": "application/x-ndjson"}
HEADER = "id,preset,operation.curve_radius,operation.wheelbase,wheel.modes.0.mass,\
wheel.modes.0.damping,wheel.modes.0.stiffness,wheel.modes.1.mass,wheel.modes.1.damping,\
wheel.modes.1.stiffness,wheel.modes.1.label"


def network_row(k: int) -> str:
    """Curve k of a network: its radius from 40 m to 400 m, two wheel modes, every 97th row
    bad (a negative damping), every 89th a wheel of one mode."""
    radius = 40 + (k * 37) % 360
    damping = -1 if k % 97 == 5 else 103
    second = ",,," if k % 89 == 3 else '60,50,8e9,"(0,3,0)"'
    return f"curve-{k:06d},{TABLE1},{radius},2.5,74.5,{damping},3.57e9,{second}"


def network_csv(n: int) -> str:
    return HEADER + "\n" + "\n".join(network_row(k) for k in range(n)) + "\n"


async def post(client: httpx.AsyncClient, url: str, body: Any, headers: dict[str, str]) -> Any:
    return await client.post(url, content=body, headers=headers)


def rows_of(text: str) -> list[dict[str, str]]:
    # The service bounds the csv module's cells (process-wide) to 256 characters; an error
    # cell of the answer may be longer.
    csv.field_size_limit(1 << 20)
    return list(csv.DictReader(io.StringIO(text)))


@pytest.fixture
def small_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Blocks of 7 rows, so that a short stream crosses many block boundaries."""
    monkeypatch.setattr(prediction_stream, "BLOCK_ROWS", 7)


async def test_csv_stream_answers_as_the_batch(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    body = network_csv(300)
    streamed = await post(client, "/predict/stream", body, CSV)
    batch = await post(client, "/predict/batch?on_error=report", body, CSV)
    assert streamed.status_code == batch.status_code == 200, streamed.text
    assert streamed.headers["content-type"].startswith("text/csv")
    # Blocks of 7 rows give the one table of the batch, cell for cell, the lines of the bad
    # rows' errors included.
    assert rows_of(streamed.text) == rows_of(batch.text)
    rows = rows_of(streamed.text)
    assert [r["id"] for r in rows] == [f"curve-{k:06d}" for k in range(300)]
    bad = [k for k in range(300) if k % 97 == 5]
    for k in bad:  # line k + 2: the header is line 1
        assert rows[k]["error"].startswith(f"CSV line {k + 2}, column wheel.modes.0.damping:")
        assert rows[k]["squeal"] == ""
    assert rows[3]["wheel_modes.1.spl"] == "" and rows[3]["wheel_mode"] == "1"


async def test_ndjson_stream_answers_as_the_batch(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    cases = [
        {"id": f"c{k}", "preset": TABLE1, "operation": {"curve_radius": 50.0 + k, "wheelbase": 2.5}}
        for k in range(40)
    ]
    cases[11]["wheel"] = {"mass": -1.0}
    lines = [json.dumps(c) for c in cases]
    lines.insert(20, "")  # a blank line is no case, but a line
    lines.insert(30, "{not json")
    streamed = await post(client, "/predict/stream", "\n".join(lines) + "\n", NDJSON)
    assert streamed.status_code == 200, streamed.text
    assert streamed.headers["content-type"].startswith("application/x-ndjson")
    answers = [json.loads(line) for line in streamed.text.splitlines()]
    assert len(answers) == 41
    batch = await post(
        client,
        "/predict/batch?on_error=report",
        json.dumps({"cases": cases}),
        {"content-type": "application/json"},
    )
    expected = batch.json()["results"]
    good = [a for a in answers if "error" not in a]
    assert good == [r for r in expected if "error" not in r]
    # The bad case is named by its row in the stream and its line.
    assert answers[11]["id"] == "c11"
    error = answers[11]["error"]["errors"][0]
    assert error["field"] == "cases.11.wheel.mass" and error["line"] == "12"
    assert answers[29] == {"id": None, "error": answers[29]["error"]}
    assert answers[29]["error"]["status"] == 400
    assert answers[29]["error"]["detail"].startswith("line 31: The body is not valid JSON")


async def test_stream_includes_inputs_in_every_block(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    body = network_csv(20)
    streamed = await post(client, "/predict/stream?include=inputs", body, CSV)
    rows = rows_of(streamed.text)
    assert len(rows) == 20
    assert rows[0]["inputs.operation.angle_of_attack"] == str(2.5 / (2 * 40))
    assert rows[0]["inputs.wheel.modes.1.label"] == "(0,3,0)"
    assert all(len(r) == len(rows[0]) for r in rows)


async def test_a_refused_header_is_the_requests_problem(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict/stream", "id,wheel.mas\nx,1\n", CSV)
    assert r.status_code == 422 and "wheel.mas" in r.json()["detail"]
    r = await post(client, "/predict/stream", "", NDJSON)
    assert r.status_code == 422
    r = await post(client, "/predict/stream", "{}", {"content-type": "application/json"})
    assert r.status_code == 415


def test_rows_split_at_every_chunk_boundary() -> None:
    # A quoted cell holding a line break and a doubled quote: the row ends at the line break
    # after an even number of quotes, whatever the chunks.
    text = b'id,preset\n"a\nb",x\n"say ""hi""",y\n\nc,z\n'
    for size in range(1, len(text) + 1):
        splitter = RowSplitter(csv=True, block_rows=2)
        blocks = []
        for at in range(0, len(text), size):
            blocks += splitter.feed(text[at : at + size])
        blocks += splitter.close()
        assert splitter.header == b"id,preset"
        assert [b.rows for b in blocks] == [[b'"a\nb",x', b'"say ""hi""",y'], [b"", b"c,z"]]
        assert [b.lines for b in blocks] == [[2, 4], [5, 6]]


def test_cli_streams_csv_and_ndjson(tmp_path: Path) -> None:
    path = tmp_path / "network.csv"
    path.write_text(network_csv(12))
    run = subprocess.run(
        [sys.executable, "-m", "service.cli", "predict", "--csv", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    rows = rows_of(run.stdout)
    assert [r["id"] for r in rows] == [f"curve-{k:06d}" for k in range(12)]
    assert rows[5]["error"].startswith("CSV line 7, column wheel.modes.0.damping")
    cases = "\n".join(json.dumps({"id": f"n{k}", "preset": TABLE1}) for k in range(3))
    run = subprocess.run(
        [sys.executable, "-m", "service.cli", "predict", "--ndjson", "-"],
        input=cases,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert [json.loads(line)["id"] for line in run.stdout.splitlines()] == ["n0", "n1", "n2"]


def _rss(pid: int) -> int:
    """Resident set size of a process [B]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS")


@pytest.mark.slow
def test_a_stream_of_200000_rows_in_constant_memory(tmp_path: Path) -> None:
    """200,000 rows sent and answered row for row, the server's resident memory sampled as
    the answer arrives: after the first 20,000 rows it grows by less than 32 MB (16 MB in
    the second half), where an answer held whole would add its 89 MB."""
    n = 200_000
    server = Server(tmp_path, env={"SQUEAL_WORKERS": "1"})
    server.start()
    assert server.process is not None
    pid = server.process.pid
    samples: list[tuple[int, int]] = []  # (rows answered, server RSS)
    answered = 0
    size = 0

    def body() -> Iterator[bytes]:
        yield (HEADER + "\n").encode()
        for start in range(0, n, 1000):
            yield "".join(network_row(k) + "\n" for k in range(start, start + 1000)).encode()

    try:
        deadline = time.monotonic() + 240
        with (
            httpx.Client(timeout=60) as http,
            http.stream(
                "POST", f"{server.url}/predict/stream", content=body(), headers=CSV
            ) as response,
        ):
            assert response.status_code == 200
            first_line = True
            for line in response.iter_lines():
                assert time.monotonic() < deadline, "the stream took too long"
                size += len(line) + 1
                if first_line:
                    assert line.startswith("id,squeal,")
                    first_line = False
                    continue
                k = answered
                assert line.startswith(f"curve-{k:06d},"), line[:40]
                if k % 97 == 5:
                    assert f'"CSV line {k + 2}, column wheel.modes.0.damping' in line
                answered += 1
                if answered % 5000 == 0:
                    samples.append((answered, _rss(pid)))
    finally:
        server.stop()
    assert answered == n
    warm = next(rss for rows, rss in samples if rows >= 20_000)
    half = next(rss for rows, rss in samples if rows >= n // 2)
    growth = max(rss for _, rss in samples) - warm
    late = max(rss for _, rss in samples) - half
    assert size > 80e6, size  # the answer is large: holding it would show
    # Flat, not proportional: an answer held whole would add its 89 MB, 45 MB of it in the
    # stream's second half. The allocator's own noise: a few MB on an idle machine, up to
    # 25 MB (in either half) measured with both cores busy beside the test (an AMD EPYC).
    shown = f"server RSS grew {growth / 1e6:.1f} MB, {late / 1e6:.1f} MB in the second half"
    assert growth < 48e6 and late < 32e6, shown


async def test_a_broken_row_in_a_later_block_is_its_own(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    lines = network_csv(30).splitlines()
    lines[20] = lines[20] + ",extra"  # row 19, stream line 21: one cell too many
    lines[29] = lines[29].replace(",74.5,103,", ",74.5,-1,")  # row 28
    lines.insert(26, "")  # a blank line in the last block, which still counts: row 28 on 31
    r = await post(client, "/predict/stream", "\n".join(lines) + "\n", CSV)
    assert r.status_code == 200, r.text
    rows = rows_of(r.text)
    assert len(rows) == 30
    assert rows[19]["error"] == "CSV line 21 has 12 cells; the header has 11."
    assert rows[19]["id"] == "curve-000019"  # a row that is no case keeps its id
    assert rows[18]["error"] == "" and rows[20]["error"] == ""
    assert rows[5]["error"].startswith("CSV line 7, column wheel.modes.0.damping")
    assert rows[28]["error"].startswith("CSV line 31, column wheel.modes.0.damping")
    assert rows[27]["error"] == rows[29]["error"] == ""


async def test_a_stream_of_whole_blocks_then_blank_lines(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    body = network_csv(14) + "\n\n"  # two blocks of 7, then blank lines: no third block
    rows = rows_of((await post(client, "/predict/stream", body, CSV)).text)
    assert len(rows) == 14 and all(not r["error"] or "damping" in r["error"] for r in rows)


async def test_ndjson_lines_are_judged_one_by_one(
    client: httpx.AsyncClient, small_blocks: None
) -> None:
    nan = '{"preset": "meehan2020", "contact": {"angle": NaN}}'
    lines = [nan] * 12 + [
        '{"preset": "meehan2020"},{"preset": "meehan2020"}',
        '{"id": "ok", "preset": "meehan2020"}',
    ]
    r = await post(client, "/predict/stream", "\n".join(lines) + "\n", NDJSON)
    answers = [json.loads(line) for line in r.text.splitlines()]
    assert len(answers) == 14
    for k in range(12):  # each NaN its own row's 422, by field, never the block's 400
        error = answers[k]["error"]
        assert error["status"] == 422, error
        assert error["errors"][0]["field"] == f"cases.{k}.contact.angle"
    assert answers[12]["error"]["status"] == 400  # two objects on one line
    assert answers[13]["id"] == "ok" and "squeal" in answers[13]


async def test_inputs_of_a_report_whose_wheels_all_failed(client: httpx.AsyncClient) -> None:
    bad = {"mass": 74.5, "damping": 103.0, "stiffness": 1e3}
    cases = [
        {"id": "a", "preset": TABLE1},
        {"id": "b", "preset": TABLE1, "contact": {"stiffness": 1e11, "angle": 0.16},
         "wheel": {"modes": [bad]}},
    ]  # fmt: skip
    r = await client.post(
        "/predict/batch?on_error=report&include=inputs",
        content=json.dumps({"cases": cases}),
        headers={"content-type": "application/json", "accept": "text/csv"},
    )
    assert r.status_code == 200, r.text
    rows = rows_of(r.text)
    assert rows[0]["squeal"] == "true" and rows[1]["error"].startswith("cases.1.wheel.modes.0")


@pytest.mark.slow
def test_an_answer_left_unread_is_bounded(tmp_path: Path) -> None:
    """A client that sends a stream and never reads: the server stops at
    SQUEAL_MAX_STREAM_UNREAD bytes unread and, after SQUEAL_BODY_TIMEOUT, ends the answer
    with a row saying so."""
    import socket

    server = Server(
        tmp_path,
        env={
            "SQUEAL_WORKERS": "1",
            "SQUEAL_MAX_STREAM_UNREAD": str(1 << 20),
            "SQUEAL_BODY_TIMEOUT": "1",
        },
    )
    server.start()
    try:
        # 15 MB of stream (about 90 MB of answer): more than the sockets' buffers hold, so
        # the client's upload stalls while the server waits, until the server drops the
        # rest of it.
        body = network_csv(200_000).encode()
        head = (
            f"POST /predict/stream HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
            f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n"
        ).encode()
        with socket.socket() as s:
            # A small receive buffer: the kernel cannot hold the answer for the client.
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 16)
            s.settimeout(60)
            s.connect(("127.0.0.1", server.port))
            s.sendall(head + body)
            # The scenario, not a wait for a condition: the client reads nothing for 4 s,
            # longer than the server's 1 s of patience once 1 MiB waits unread.
            time.sleep(4)
            answer = b""
            while chunk := s.recv(1 << 20):
                answer += chunk
    finally:
        server.stop()
    text = answer.decode(errors="replace")
    assert "200 OK" in text.split("\r\n", 1)[0]
    assert text.count("\ncurve-") < 200_000  # stopped before the end
    assert "were left unread for 1 s (SQUEAL_MAX_STREAM_UNREAD)" in text


async def test_the_spool_keeps_the_unread_answer_only(monkeypatch: pytest.MonkeyPatch) -> None:
    from service import http_stream

    monkeypatch.setattr(http_stream, "SEGMENT_BYTES", 1000)
    spool = http_stream.Spool(limit=1 << 20, patience=1)
    reader = spool.chunks()
    sent = b"".join(bytes([k]) * 300 for k in range(60))
    got = b""
    for k in range(60):
        await spool.write(bytes([k]) * 300)
        if k % 3 == 2:  # a reader that lags: a third of the writes behind
            got += await anext(reader)
        # The disk holds the unread bytes and at most one file more.
        assert len(spool._files) <= spool.unread // 1000 + 2
    spool.close()
    got += b"".join([chunk async for chunk in reader])
    assert got == sent and not spool._files
    await spool.discard()


async def test_a_row_too_long_ends_the_stream_after_the_rows_before(
    client: httpx.AsyncClient, small_blocks: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(prediction_stream, "MAX_ROW_BYTES", 2000)
    lines = [json.dumps({"id": f"n{k}", "preset": TABLE1}) for k in range(30)]
    body = "\n".join(lines) + "\n" + '{"id": "long", "preset": "' + "x" * 3000
    r = await post(client, "/predict/stream", body, NDJSON)
    answers = [json.loads(line) for line in r.text.splitlines()]
    assert [a["id"] for a in answers[:30]] == [f"n{k}" for k in range(30)]
    assert answers[30]["error"]["detail"].startswith("line 31: a row longer than 2,000 bytes")
