"""`uvtool compare`: both tools side by side, a crash of xatlas in its row."""

import json

import pytest
from conftest import run


def test_compare_prints_both_tools_and_writes_json_and_markdown(capfd, tmp_path, torus_obj):
    pytest.importorskip("xatlas")
    js, md = tmp_path / "c.json", tmp_path / "c.md"
    code, out, err = run(capfd, "compare", torus_obj, "--report", js, "--markdown", md)
    assert code == 0, err
    assert "uvtool" in out and "xatlas" in out
    res = json.loads(js.read_text())
    tools = [r["tool"] for r in res["rows"]]
    assert tools == ["uvtool", "xatlas"]
    ours = res["rows"][0]
    assert ours["flipped"] == 0 and ours["overlapping_pixels"] == 0 and ours["mirrored_charts"] == 0
    assert md.read_text().startswith("| mesh | tool |")


def test_compare_reports_an_xatlas_crash_in_its_row(capfd, tmp_path, torus_obj, monkeypatch):
    pytest.importorskip("xatlas")
    monkeypatch.setenv("UVTOOL_XATLAS_WORKER_FAULT", "segv")
    js = tmp_path / "c.json"
    code, out, err = run(capfd, "compare", torus_obj, "--report", js)
    assert code == 0, err
    rows = json.loads(js.read_text())["rows"]
    assert rows[0]["error"] is None
    assert "crashed" in rows[1]["error"] and "SIGSEGV" in rows[1]["error"]
