"""`uvtool batch --cluster` on real Dask clusters: a `LocalCluster` of 2 processes, and a
scheduler with 2 workers started as separate ``dask`` processes; the same records and bytes
as local mode, with a job that segfaults, one that hangs, a bad input and a worker killed
under a job.

Faults are injected by a ``sitecustomize`` on the jobs' PYTHONPATH (local jobs, Dask workers
and their warm zygotes all start with it): an audit hook on ``open`` crashes the process that
opens a file whose name holds ``segv-me``, hangs it on ``hang-me``, and on ``kill-worker-me``
SIGKILLs the Dask worker above the job (as the OOM killer would). It also logs every opening
of an input, so that the test can count how many processes ran each job.
"""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest
from conftest import SHARED_MESHES, run

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux fault injection (/proc)")

#: small game assets (200-2000 faces) make the jobs; how many
N_ASSETS = 20
TIMEOUT = "20"
FAULTS = ("b-segv-me.glb", "b-hang-me.glb", "b-bad-input.obj")

SITE = r'''
import os, signal, sys, time

_LOG = os.environ.get("UVTOOL_TEST_RUNLOG")
_INPUTS = set(filter(None, os.environ.get("UVTOOL_TEST_INPUTS", "").split(os.pathsep)))


def _worker_above():
    """The Dask worker running this job: the parent of the warm zygote (a spawned process)."""
    with open(f"/proc/{os.getppid()}/stat") as fh:
        grand = int(fh.read().rsplit(")", 1)[1].split()[1])
    with open(f"/proc/{grand}/cmdline", "rb") as fh:
        return grand if b"spawn_main" in fh.read() else None


def _hook(event, args):
    if event != "open" or not args or not isinstance(args[0], str) or os.path.dirname(args[0]) not in _INPUTS:
        return  # only the jobs' inputs: never an output, a stamp or a report
    name = os.path.basename(args[0])
    if _LOG:
        with open(_LOG, "a") as fh:
            fh.write(f"{os.getpid()} {name}\n")
    if "segv-me" in name:
        os.kill(os.getpid(), signal.SIGSEGV)
    elif "hang-me" in name:
        while True:
            time.sleep(60)
    elif "kill-worker-me" in name:
        worker = _worker_above()
        if worker:
            os.kill(worker, signal.SIGKILL)
            while True:  # this job dies with its zygote, as a job does with its worker
                time.sleep(60)


sys.addaudithook(_hook)
'''


def _assets():
    found = sorted((SHARED_MESHES / "assets").glob("*.glb"), key=lambda p: (p.stat().st_size, p.name))
    if len(found) < N_ASSETS:
        pytest.skip("shared game assets (../shared/meshes/assets) not available")
    return found[:N_ASSETS]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """Inputs (20 assets and the 3 faulty files), the fault site, and local mode's run of them."""
    root = tmp_path_factory.mktemp("cluster")
    inp = root / "in"
    inp.mkdir()
    small = _assets()
    for p in small:
        (inp / p.name).symlink_to(p)
    (inp / "b-segv-me.glb").symlink_to(small[0])
    (inp / "b-hang-me.glb").symlink_to(small[1])
    (inp / "b-bad-input.obj").write_text("this is not a mesh\n")
    site = root / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITE)
    env = {"PYTHONPATH": os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])),
           "UVTOOL_TEST_INPUTS": str(inp), "UVTOOL_TEST_RUNLOG": str(root / "local.log")}
    out = root / "local"
    code, err = _batch(env, inp, out, root / "local.jsonl")
    assert code == 1, err
    return root, inp, env, _records(root / "local.jsonl"), out


def _batch(env, inp, out, report, *more):
    """`uvtool batch unwrap` over `inp` in a child (the fault site must be loaded at its start)."""
    args = [sys.executable, "-m", "uvtool", "batch", "unwrap", "-g", str(inp / "*"), "-o", str(out / "{stem}.obj"),
            "-j", "2", "--timeout", TIMEOUT, "--report", str(report), *more, "--", "--resolution", "256"]
    r = subprocess.run(args, env=dict(os.environ, **env), capture_output=True, text=True, timeout=600)
    return r.returncode, r.stderr


def _records(path):
    return [json.loads(ln) for ln in pathlib.Path(path).read_text().splitlines()][:-1]


def _by_input(recs, out):
    """Each record's stable fields by input name, its output folder written OUT."""
    from uvtool.jobs.batch import STABLE_FIELDS

    def norm(v):
        return json.loads(json.dumps(v).replace(str(out), "OUT"))

    return {os.path.basename(r["inputs"][0]): {k: norm(r.get(k)) for k in STABLE_FIELDS if k != "index"}
            for r in recs}


def _outputs(folder):
    """Output name -> bytes (the stamps name their folder, so they are left out)."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if not p.name.endswith(".uvtool-stamp.json")}


def _runs(log):
    """Input name -> number of processes that ran its job."""
    pids = {}
    for line in pathlib.Path(log).read_text().splitlines():
        pid, name = line.split(" ", 1)
        pids.setdefault(name, set()).add(pid)
    return {k: len(v) for k, v in pids.items()}


def test_local_mode_reference_run(setup):
    """What the cluster runs must match: the three faulty files fail as expected, the rest succeed."""
    root, inp, env, recs, out = setup
    by = _by_input(recs, out)
    assert len(recs) == N_ASSETS + 3 and [r["index"] for r in recs] == list(range(len(recs)))
    assert by["b-segv-me.glb"]["status"] == "failed" and by["b-segv-me.glb"]["signal"] == "SIGSEGV"
    assert by["b-segv-me.glb"]["exit_code"] == -signal.SIGSEGV
    assert by["b-hang-me.glb"]["status"] == "timeout" and by["b-hang-me.glb"]["exit_code"] is None
    assert by["b-bad-input.obj"]["status"] == "failed" and by["b-bad-input.obj"]["exit_code"] == 2
    assert all(by[p.name]["status"] == "ok" for p in _assets())
    assert set(_runs(root / "local.log").values()) == {1}


def test_local_cluster_gives_local_modes_records_and_bytes(setup):
    root, inp, env, local, local_out = setup
    out = root / "lc"
    env = dict(env, UVTOOL_TEST_RUNLOG=str(root / "lc.log"))
    code, err = _batch(env, inp, out, root / "lc.jsonl", "--cluster", "local:2")
    assert code == 1, err
    recs = _records(root / "lc.jsonl")
    assert [r["index"] for r in recs] == list(range(len(local)))  # input order
    assert _by_input(recs, out) == _by_input(local, local_out)
    assert _outputs(out) == _outputs(local_out) and len(_outputs(out)) == N_ASSETS
    assert set(_runs(root / "lc.log").values()) == {1}  # every job ran once, the crashed one too
    assert "failed (SIGSEGV)" in err and "b-hang-me.glb: timeout" in err


@pytest.fixture
def dask_cluster(tmp_path, tmp_path_factory, setup):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1, with the fault site; killed after."""
    dask = shutil.which("dask", path=os.path.dirname(sys.executable)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    env = dict(os.environ, **dict(setup[2], UVTOOL_TEST_RUNLOG=str(tmp_path / "dask.log")),
               DASK_DISTRIBUTED__WORKER__DAEMON="False", DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0",
               DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0")
    # a folder that sorts before the inputs': the job that kills its worker is the first, all others later
    extra = tmp_path_factory.mktemp("a-extra")
    env["UVTOOL_TEST_INPUTS"] = os.pathsep.join([str(setup[1]), str(extra)])
    sched_file = tmp_path / "scheduler.json"
    procs = []

    def start(*args):
        procs.append(subprocess.Popen([dask, *args], env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=open(tmp_path / f"dask-{len(procs)}.log", "w"), start_new_session=True))

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file))
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert sched_file.exists(), (tmp_path / "dask-0.log").read_text()
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            start("worker", address, "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1")
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, tmp_path, extra
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_scheduler_and_two_dask_workers_same_records_and_a_killed_worker_restarted(setup, dask_cluster):
    root, inp, env, local, local_out = setup
    address, tmp, extra = dask_cluster
    (extra / "b-kill-worker-me.glb").symlink_to(_assets()[2])  # its worker dies under it, twice
    out = tmp / "out"
    args = [sys.executable, "-m", "uvtool", "batch", "unwrap", "-g", str(inp / "*"), "-g", str(extra / "*"),
            "-o", str(out / "{stem}.obj"), "--timeout", TIMEOUT, "--report", str(tmp / "d.jsonl"), "--cluster",
            address, "--retries", "1", "--", "--resolution", "256"]
    env = dict(os.environ, **env)
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 1, r.stderr
    recs = _records(tmp / "d.jsonl")
    by = _by_input(recs, out)
    killed = by.pop("b-kill-worker-me.glb")
    assert by == _by_input(local, local_out)
    assert killed["status"] == "failed" and killed["exit_code"] is None and "lost with its worker" in killed["error"]
    assert "2 times" in killed["error"]  # --retries 1: run twice, then reported
    assert _outputs(out) == _outputs(local_out)
    runs = _runs(tmp / "dask.log")
    assert runs.pop("b-kill-worker-me.glb") == 2 and set(runs.values()) == {1}  # no other job lost or run twice
    # the nannies restarted the killed workers: two again, and they run jobs
    with distributed.Client(address, timeout=30) as client:
        client.wait_for_workers(2, timeout=60)
        assert len(client.scheduler_info()["workers"]) == 2
    assert "kill-worker" in recs[0]["inputs"][0]  # the first job: every other ran after its worker died
    assert sum(r["status"] == "ok" for r in recs[1:]) == N_ASSETS


def test_cluster_without_dask_is_a_usage_error(capfd, tmp_path, monkeypatch):
    with monkeypatch.context() as m:
        m.setitem(sys.modules, "distributed", None)  # import fails as when not installed
        code, _, err = run(capfd, "batch", "unwrap", "-g", str(tmp_path / "*.obj"), "--cluster", "local:2")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "uvtool[cluster]" in lines[0], err
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(tmp_path / "*.obj"), "--cluster", "local:zero")
    assert code == 2 and "local:N" in err
    code, _, err = run(capfd, "batch", "unwrap", "-g", str(tmp_path / "*.obj"), "--retries", "2")
    assert code == 2 and "--retries needs --cluster" in err
