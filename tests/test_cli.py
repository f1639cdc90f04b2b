"""The squeal command line."""

from __future__ import annotations

import io
import json

import pytest

from conftest import Setting
from service.cli import apply_overrides, main


def test_predict_with_preset_and_overrides(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    assert main(["predict", "--preset", "meehan2020", "--set", "contact.angle=0.16"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["regime"] == "viscous_coupling"
    assert out["modal_damping"] == pytest.approx(-484.7, abs=0.1)


def test_predict_reads_a_file(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "case.json"
    path.write_text(json.dumps({"preset": "meehan2020", "wheel": {"position": "leading_inner"}}))
    assert main(["predict", str(path), "--set", "contact.angle=0.16"]) == 0
    assert json.loads(capsys.readouterr().out)["squeal"] is False


def test_bad_case_exits_2_with_the_problem(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO('{"preset": "meehan2020"}'))
    assert main(["predict", "-", "--set", "wheel.mass=-1"]) == 2
    assert "wheel.mass" in capsys.readouterr().err


def test_overrides_parse_json_values() -> None:
    case = apply_overrides({}, ["a.b=1.5", "a.c=leading_inner", 'd="x"'])
    assert case == {"a": {"b": 1.5, "c": "leading_inner"}, "d": "x"}


class _Untouchable(io.StringIO):
    """A stdin that fails the test if it is read (an open pipe would hang there)."""

    def read(self, *args: object) -> str:
        raise AssertionError("stdin was read")


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("squeal: ")
    return lines[0]


def test_stdin_is_read_only_without_file_preset_or_set(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("sys.stdin", _Untouchable())
    assert main(["predict", "--preset", "meehan2020"]) == 0
    assert main(["predict", "--set", "preset=meehan2020"]) == 0
    capsys.readouterr()
    monkeypatch.setattr("sys.stdin", io.StringIO('{"preset": "meehan2020"}'))
    assert main(["predict"]) == 0
    assert json.loads(capsys.readouterr().out)["squeal"] is True


@pytest.mark.parametrize(
    ("args", "stdin", "words"),
    [
        (["predict", "/no/such/file.json"], "", "cannot read /no/such/file.json"),
        (["predict", "-"], '{"preset": "meehan2020"', "stdin is not a JSON case"),
        (["predict", "-"], "[1, 2]", "must be a JSON object"),
        (["predict", "--preset", "nope"], "", "Unknown preset 'nope'"),
        (["predict", "--preset", "meehan2020", "--set", "wheel.mass=-1"], "", "wheel.mass"),
        (["predict", "--preset", "meehan2020", "--set", "nonsense"], "", "PATH=VALUE"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    stdin: str,
    words: str,
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    assert main(args) == 2
    assert words in _one_line(capsys.readouterr().err)


def test_no_server_exits_3_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}"
    assert main(["simulate", "--preset", "meehan2020", "--url", url]) == 3
    assert "no answer from" in _one_line(capsys.readouterr().err)


def test_the_listening_socket_gets_tcp_nodelay_connections() -> None:
    # asyncio turns Nagle's algorithm off for accepted connections only when the listening
    # socket's protocol is IPPROTO_TCP; without that every answer waited ~40 ms (bench/load.py).
    import socket

    from service.cli import _listen

    sock = _listen("127.0.0.1", 0)
    try:
        assert sock.proto == socket.IPPROTO_TCP
    finally:
        sock.close()


def test_settings_out_of_range_and_unusable_data_directories_are_one_line(
    capsys: pytest.CaptureFixture[str], setting: Setting
) -> None:
    setting("job_retention", "inf")
    assert main(["serve", "--port", "0"]) == 2
    assert "SQUEAL_JOB_RETENTION" in _one_line(capsys.readouterr().err)
    setting("job_retention", "60")
    setting("data_dir", "/proc/no/such/dir")
    assert main(["serve", "--port", "0"]) == 4
    assert "cannot use the data directory" in _one_line(capsys.readouterr().err)


def test_no_case_on_a_terminal_says_so_instead_of_waiting(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

        def read(self, *args: object) -> str:
            raise AssertionError("a terminal was read")

    monkeypatch.setattr("sys.stdin", Terminal())
    assert main(["predict"]) == 2
    assert "no case" in _one_line(capsys.readouterr().err)
