"""Pipelines: `uvtool batch` (globs, manifests, jobs, timeouts, make-style skipping)."""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT, SHARED_MESHES, run


def _records(path):
    lines = [json.loads(ln) for ln in pathlib.Path(path).read_text().splitlines()]
    return lines[:-1], lines[-1]["summary"]


def _tree(folder):
    """Relative path -> bytes of every file below folder (reports excluded: they hold timings)."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix != ".json"}


def test_batch_over_samples_and_dirty_meshes_expected_failures(capfd, tmp_path):
    dirty = SHARED_MESHES / "dirty"
    if not dirty.is_dir():
        pytest.skip("shared dirty meshes not available")
    rep = tmp_path / "r.jsonl"
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "*.obj"), "-g", str(dirty / "*"),
                       "-o", str(tmp_path / "out" / "{stem}-uv.obj"), "-j", "2", "--report", rep, "--",
                       "--resolution", "512")
    recs, summ = _records(rep)
    failed = {os.path.basename(r["inputs"][0]) for r in recs if r["status"] != "ok"}
    # the only file with nothing to unwrap: its single face has zero area
    assert failed == {"xatlas-zero_area_face.obj"}, failed
    assert code == 1 and summ["failed"] == 1 and summ["ok"] == summ["jobs"] - 1
    bad = next(r for r in recs if r["status"] == "failed")
    assert bad["exit_code"] == 2 and "no usable faces" in bad["error"]
    assert not (tmp_path / "out" / "xatlas-zero_area_face-uv.obj").exists()
    # every success wrote its mesh and reported its guarantees
    for r in recs:
        if r["status"] == "ok":
            assert os.path.exists(r["outputs"][0]) and r["report"]["guarantees"]["flipped"] == 0
    # in input order, whatever the completion order
    assert [r["index"] for r in recs] == list(range(len(recs)))


def test_batch_outputs_identical_across_jobs_and_skipped_when_up_to_date(capfd, tmp_path):
    outs = {}
    for jobs in ("1", "2"):
        out = tmp_path / f"j{jobs}"
        code, _, err = run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "*.obj"),
                           "-o", str(out / "{stem}.obj"), "-j", jobs, "--", "--resolution", "256",
                           "--layout", str(out / "{stem}.png"))
        assert code == 0, err
        outs[jobs] = _tree(out)
    assert outs["1"] == outs["2"] and len(outs["1"]) == 2 * len(list((ROOT / "sample_meshes").glob("*.obj")))
    # a second run has nothing to do; touching an input redoes only that file; --force redoes all
    rep = tmp_path / "again.jsonl"
    assert run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "*.obj"), "-o",
               str(tmp_path / "j2" / "{stem}.obj"), "-j", "2", "--report", rep, "--", "--resolution", "256",
               "--layout", str(tmp_path / "j2" / "{stem}.png"))[0] == 0
    _, summ = _records(rep)
    assert summ["skipped"] == summ["jobs"] and summ["ok"] == 0
    old = tmp_path / "j2" / "torus.obj"
    os.utime(old, (1, 1))
    assert run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "*.obj"), "-o",
               str(tmp_path / "j2" / "{stem}.obj"), "--report", rep, "--", "--resolution", "256",
               "--layout", str(tmp_path / "j2" / "{stem}.png"))[0] == 0
    recs, summ = _records(rep)
    assert summ["ok"] == 1 and [os.path.basename(r["inputs"][0]) for r in recs if r["status"] == "ok"] == ["torus.obj"]


def _unwrap_disk(capfd, tmp_path, *args):
    """`batch unwrap` of the planar disk into tmp_path/out; the status of its one job."""
    rep = tmp_path / "r.jsonl"
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "planar-disk.obj"),
                       "-o", str(tmp_path / "out" / "{stem}.obj"), "--report", rep, "--", *args)
    assert code == 0, err
    return _records(rep)[0][0]["status"]


def test_skipping_knows_when_the_arguments_or_the_uvtool_version_change(capfd, tmp_path, monkeypatch):
    """Newer outputs are not enough: the stamp beside them must name the same command line and uvtool."""
    import uvtool

    assert _unwrap_disk(capfd, tmp_path, "--resolution", "256") == "ok"
    stamp = tmp_path / "out" / ".planar-disk.obj.uvtool-stamp.json"
    assert json.loads(stamp.read_text())["args"][-2:] == ["--resolution", "256"]
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "256") == "skipped"  # nothing changed
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "512", "--padding", "8") == "ok"  # new settings: redone
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "512", "--padding", "8") == "skipped"
    monkeypatch.setattr(uvtool, "__version__", uvtool.__version__ + ".dev1")
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "512", "--padding", "8") == "ok"  # another uvtool: redone
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "512", "--padding", "8") == "skipped"
    stamp.unlink()  # outputs made by something else (no stamp) are not trusted
    assert _unwrap_disk(capfd, tmp_path, "--resolution", "512", "--padding", "8") == "ok"


def test_inputs_and_outputs_as_file_urls_same_bytes_and_stamps(capfd, tmp_path):
    """fsspec URLs: the job runs on local copies, its outputs are committed to their URLs."""
    pytest.importorskip("fsspec")
    samples = ROOT / "sample_meshes"
    url = (tmp_path / "store").as_uri()
    plain = tmp_path / "plain"
    for target, pattern in ((str(plain), str(samples / "*.obj")), (url, (samples).as_uri() + "/*.obj")):
        rep = tmp_path / "r.jsonl"
        code, _, err = run(capfd, "batch", "unwrap", "-g", pattern, "-o", target + "/{stem}.obj", "-j", "2",
                           "--report", rep, "--", "--resolution", "256", "--layout", target + "/{stem}.png")
        assert code == 0, err
    recs, summ = _records(rep)
    assert summ["ok"] == summ["jobs"] == len(list(samples.glob("*.obj")))
    assert all(r["inputs"][0].startswith("file://") and r["outputs"][0].startswith(url) for r in recs)
    assert all(r["report"]["input"] == r["inputs"][0] for r in recs)  # the report names the URLs
    # the same bytes; a mesh's header names its source as given
    assert {k: v.replace(b"source: file://", b"source: ") for k, v in _tree(tmp_path / "store").items()} == _tree(plain)
    assert not [p for p in (tmp_path / "store").iterdir() if p.name.endswith(".tmp")]
    code, _, err = run(capfd, "batch", "unwrap", "-g", (samples).as_uri() + "/*.obj", "-o", url + "/{stem}.obj",
                       "--report", rep, "--", "--resolution", "256", "--layout", url + "/{stem}.png")
    assert code == 0 and _records(rep)[1]["skipped"] == len(recs)  # stamps read through the URL
    code, _, err = run(capfd, "batch", "unwrap", "-g", (tmp_path / "none").as_uri() + "/*.obj", "-o", "x.obj")
    assert code == 2 and "no file matches" in err


def test_batch_manifest_timeout_and_isolation(capfd, tmp_path, monkeypatch):
    samples = ROOT / "sample_meshes"
    manifest = tmp_path / "jobs.txt"
    manifest.write_text(
        "# input output args\n"
        f"{samples / 'bar-straight.obj'} {tmp_path / 'twist.obj'} --handles {samples / 'bar-twist.json'} "
        "-m bilaplacian\n"
        f'{{"input": "{samples / "bar-straight.obj"}", "output": "{tmp_path / "bad.obj"}", '
        f'"args": ["--handles", "{tmp_path / "missing.json"}"]}}\n')
    rep = tmp_path / "m.jsonl"
    code, _, _ = run(capfd, "batch", "deform", "--manifest", manifest, "-j", "2", "--report", rep)
    recs, summ = _records(rep)
    assert code == 1 and [r["status"] for r in recs] == ["ok", "failed"]
    assert "file not found" in recs[1]["error"] and (tmp_path / "twist.obj").exists()
    # a hanging job is killed after --timeout, the others finish, nothing partial is left
    monkeypatch.setenv("UVTOOL_XATLAS_WORKER_FAULT", "hang")
    rep2 = tmp_path / "t.jsonl"
    code, _, _ = run(capfd, "batch", "unwrap", "-g", str(samples / "planar-disk.obj"), "-o",
                     str(tmp_path / "x-{stem}.obj"), "--timeout", "5", "--report", rep2, "--", "--method", "xatlas")
    recs, summ = _records(rep2)
    assert code == 1 and summ["timeout"] == 1 and not list(tmp_path.glob("x-*"))


def test_batch_usage_errors(capfd, tmp_path):
    code, _, err = run(capfd, "batch", "unwrap")
    assert code == 2 and "--glob" in err
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(tmp_path / "*.nothing"), "-o", "x.obj")
    assert code == 2 and "no file matches" in err
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(ROOT / "sample_meshes" / "*.obj"), "-o", "{nope}.obj")
    assert code == 2 and "bad template" in err


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_example_makefile_runs_in_parallel_and_is_incremental(tmp_path):
    out = tmp_path / "out"
    uvtool = tmp_path / "uvtool"
    uvtool.write_text(f"#!/bin/sh\nexec {sys.executable} -m uvtool \"$@\"\n")
    uvtool.chmod(0o755)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    args = ["make", "-C", str(ROOT / "docs" / "examples"), "-j2", f"UVTOOL={uvtool}", f"OUT={out}"]
    first = subprocess.run(args, capture_output=True, text=True, env=env, timeout=900)
    assert first.returncode == 0, first.stderr[-2000:]
    names = [p.stem for p in (ROOT / "sample_meshes").glob("*.obj")]
    for n in names:
        for suffix in ("-uv.obj", "-render.png", "-layout.png", "-uv.json"):
            assert (out / f"{n}{suffix}").exists(), n + suffix
    assert len(list((out / "bar-morph").glob("frame_*.obj"))) == 5 and (out / "bar-twist.obj").exists()
    again = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_example_makefile_over_the_dirty_meshes_fails_only_where_expected(tmp_path):
    dirty = SHARED_MESHES / "dirty"
    if not dirty.is_dir():
        pytest.skip("shared dirty meshes not available")
    out = tmp_path / "out"
    uvtool = tmp_path / "uvtool"
    uvtool.write_text(f"#!/bin/sh\nexec {sys.executable} -m uvtool \"$@\"\n")
    uvtool.chmod(0o755)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run(["make", "-C", str(ROOT / "docs" / "examples"), "-k", "-j2", f"UVTOOL={uvtool}",
                          f"OUT={out}", f"MESHES={dirty}", "unwrap"], capture_output=True, text=True, env=env,
                         timeout=900)
    names = sorted(p.stem for p in dirty.iterdir() if p.suffix in (".obj", ".off", ".ply", ".stl"))
    made = sorted(p.name[:-len("-uv.obj")] for p in out.glob("*-uv.obj"))
    assert res.returncode != 0 and sorted(set(names) - set(made)) == ["xatlas-zero_area_face"], res.stderr[-2000:]
    assert "xatlas-zero_area_face.obj: no usable faces" in res.stderr
    assert not list(out.glob(".*"))  # no temporary file left by the failed rule


def test_an_input_named_like_an_option_is_an_input(capfd, tmp_path):
    """A file called ``-v.obj`` reaches its job after ``--``, not as ``-v``."""
    from uvtool.jobs.batch import Job, job_command

    d = tmp_path / "in"
    d.mkdir()
    (d / "-v.obj").write_bytes((ROOT / "sample_meshes" / "planar-disk.obj").read_bytes())
    cmd = job_command(Job(0, ["-v.obj"], ["o.obj"], ["unwrap", "-v.obj", "-o", "o.obj"]))
    assert cmd[-2:] == ["--", "-v.obj"] and cmd[cmd.index("unwrap") + 1:-2] == ["-o", "o.obj", "--json"]
    rep = tmp_path / "r.jsonl"
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(d / "*.obj"), "-o", str(tmp_path / "out" / "{stem}.obj"),
                       "--report", rep)
    assert code == 0, err
    rec = json.loads(rep.read_text().splitlines()[0])
    assert rec["status"] == "ok" and rec["report"]["input"].endswith("-v.obj")
    assert (tmp_path / "out" / "-v.obj").exists()


@pytest.mark.parametrize("where", ["own process", "warm fork"])
def test_timeout_where_there_are_no_process_groups(tmp_path, monkeypatch, where):
    """Without os.killpg (Windows), --timeout still ends a hanging job: the job is killed
    itself, and its children (here the spinning xatlas worker) die with it."""
    from uvtool.baselines.xatlas_worker import FAULT_ENV
    from uvtool.jobs.batch import Job, run_job

    if where == "warm fork":
        if not hasattr(os, "fork"):
            pytest.skip("no fork")
        from uvtool.jobs.warm import run_job_warm
    monkeypatch.delattr(os, "killpg")
    planar = str(ROOT / "sample_meshes" / "planar-disk.obj")
    out = tmp_path / "x.obj"
    job = Job(0, [planar], [str(out)], ["unwrap", planar, "-o", str(out), "-m", "xatlas"])
    if where == "own process":
        rec = run_job(job, timeout=3, env=dict(os.environ, **{FAULT_ENV: "hang"}))
    else:
        rec = run_job_warm(job, timeout=3, env={FAULT_ENV: "hang"})
    assert rec["status"] == "timeout" and rec["exit_code"] is None and rec["error"] == "timed out after 3 s"
    assert os.listdir(tmp_path) == []  # no output, no temporary
