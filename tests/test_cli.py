"""The squeal command line."""

from __future__ import annotations

import io
import json

import pytest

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
