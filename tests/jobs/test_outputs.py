"""A command's outputs appear together or not at all (`uvtool.io.atomic.output_transaction`),
and no output may name an input or another output."""

import pytest

from conftest import SAMPLES, run
from uvtool.errors import InputError
from uvtool.io import write_text
from uvtool.io.atomic import output_transaction


def test_transaction_commits_all_or_nothing(tmp_path):
    with output_transaction():
        write_text(tmp_path / "a.txt", "a")
        write_text(tmp_path / "b.txt", "b")
        assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == []  # not yet
    assert (tmp_path / "a.txt").read_text() == "a" and (tmp_path / "b.txt").read_text() == "b"
    with pytest.raises(RuntimeError):
        with output_transaction():
            write_text(tmp_path / "a.txt", "new")
            raise RuntimeError("later failure")
    assert (tmp_path / "a.txt").read_text() == "a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]  # no temporary left


def test_a_failing_extra_output_leaves_no_mesh(tmp_path, capfd, monkeypatch):
    import uvtool.jobs.unwrap as job

    def broken(*a, **k):
        raise InputError("simulated failure of the chart-ids write")
    monkeypatch.setattr(job, "write_lines", broken)  # written after the mesh
    code, _, err = run(capfd, "unwrap", SAMPLES / "bumpy-disk.obj", "-o", tmp_path / "o.obj", "--chart-ids",
                       tmp_path / "c.txt", "--report", tmp_path / "r.json")
    assert code == 2 and "simulated failure" in err
    assert list(tmp_path.iterdir()) == []  # neither the mesh nor any temporary


def test_morph_frames_appear_only_with_their_report(tmp_path, capfd, monkeypatch):
    import uvtool.jobs.morph as job

    def broken(*a, **k):
        raise InputError("simulated failure of the report write")
    monkeypatch.setattr(job, "finish", broken)
    code, _, err = run(capfd, "morph", SAMPLES / "bar-straight.obj", SAMPLES / "bar-twisted.obj", "-o",
                       tmp_path / "frames", "--frames", "3", "--report", tmp_path / "r.json")
    assert code == 2 and "simulated failure" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # not even the folder it made for the frames
    (tmp_path / "frames").mkdir()  # a folder that was there stays, empty
    code, _, err = run(capfd, "morph", SAMPLES / "bar-straight.obj", SAMPLES / "bar-twisted.obj", "-o",
                       tmp_path / "frames", "--frames", "3", "--report", tmp_path / "r.json")
    assert code == 2 and list((tmp_path / "frames").iterdir()) == []


@pytest.mark.parametrize("args", [
    ["unwrap", "{mesh}", "-o", "{tmp}/o.obj", "--report", "{mesh}"],
    ["unwrap", "{mesh}", "-o", "{tmp}/o.obj", "--chart-ids", "{mesh}"],
    ["unwrap", "{mesh}", "-o", "{mesh}"],
    ["deform", "{mesh}", "-o", "{tmp}/d.obj", "--handles", "{handles}", "--report", "{handles}"],
    ["morph", "{mesh}", "{mesh}", "-o", "{tmp}", "--frames", "1", "--prefix", "m"],
])
def test_an_output_equal_to_an_input_is_refused_before_any_work(tmp_path, capfd, args):
    mesh = tmp_path / "m_0000.obj"
    mesh.write_bytes((SAMPLES / "bar-straight.obj").read_bytes())
    handles = tmp_path / "h.json"
    handles.write_bytes((SAMPLES / "bar-twist.json").read_bytes())
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    code, _, err = run(capfd, *[a.format(mesh=mesh, tmp=tmp_path, handles=handles) for a in args])
    assert code == 2, err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
