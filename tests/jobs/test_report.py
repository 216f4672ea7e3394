"""What every job's report shares (`uvtool.jobs.report`), and that a report path that cannot be
written stops every job before it writes anything."""

import json
import time

import numpy as np
import pytest

from conftest import SAMPLES, run, split_square
from uvtool.io import write_obj
from uvtool.jobs.report import Clock, file_header, header, jsonable


def test_clock_laps_in_order_and_total_covers_them():
    c = Clock()
    time.sleep(0.01)
    c.lap("read")
    c.lap("write")
    t = c.timings()
    assert list(t) == ["read", "write", "total"]
    assert t["read"] >= 0.01 and t["total"] >= t["read"] + t["write"] - 1e-6


def test_header_and_jsonable():
    h = header("unwrap", input="a.obj")
    assert list(h)[:3] == ["uvtool_version", "command", "input"] and h["command"] == "unwrap"
    assert file_header("morph --method linear", keys="a b", t=0.5).splitlines()[1:] == ["keys: a b", "t: 0.5"]
    out = jsonable({"a": np.float32(1.5), "b": np.arange(2), "c": (np.int64(3), float("nan")), "d": np.inf})
    assert out == {"a": 1.5, "b": [0, 1], "c": [3, None], "d": None}
    json.dumps(out, allow_nan=False)


@pytest.mark.parametrize("args", [
    ["checker-texture", "-o", "{tmp}/t.png"],
    ["layout", "{uv}", "-o", "{tmp}/l.png"],
    ["checker-render", "{uv}", "-o", "{tmp}/r.png", "--size", "64"],
    ["stats", "{uv}"],
    ["morph", "{bar}", "{bar}", "-o", "{tmp}/frames"],
    ["deform", "{bar}", "-o", "{tmp}/d.obj", "--handles", "{handles}"],
    ["unwrap", "{uv}", "-o", "{tmp}/u.obj"],
])
def test_a_report_in_a_missing_folder_writes_nothing(tmp_path, capfd, args):
    uv = tmp_path / "uv.obj"  # a mesh with UVs
    write_obj(uv, *split_square())
    subs = {"tmp": tmp_path, "uv": uv, "bar": SAMPLES / "bar-straight.obj", "handles": SAMPLES / "bar-twist.json"}
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(capfd, *[a.format(**subs) for a in args], "--report", tmp_path / "missing" / "r.json")
    assert code == 2 and "output folder does not exist" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
