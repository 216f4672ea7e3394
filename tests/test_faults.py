"""Faults around a run: writes that fail, signals, crashed jobs (issue 15).

Every case runs the real command in a child process (``python -m uvtool``) and checks the
promises of docs/reliability.md: exit code 1 or 2 with one line on stderr, the output folder
byte-for-byte as before, no process of the command alive 5 s after a signal, no temporary
left. Write failures are simulated without root: a file size limit (``RLIMIT_FSIZE``), a
read-only folder (as root, the child runs without the capability that overrides file
permissions), a path through a missing folder.
"""

import ctypes
import json
import os
import resource
import signal
import subprocess
import sys
import time

import pytest

from conftest import SAMPLES

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux process and limit semantics")

PY = [sys.executable, "-m", "uvtool"]
#: seconds after a signal by which no process of the command may be alive
GONE_WITHIN = 5.0


def _env(**extra):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    env.update({k: str(v) for k, v in extra.items()})
    return env


def _drop_file_override():
    """In the child: root loses CAP_DAC_OVERRIDE / CAP_DAC_READ_SEARCH at exec, so a folder's
    mode binds it as it binds everyone else."""
    if os.geteuid() == 0:
        libc = ctypes.CDLL(None, use_errno=True)
        for cap in (1, 2):
            if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
                raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def uvtool(*args, cwd=None, fsize=None, read_only=False, env=None, timeout=300):
    """Run the CLI in a child; returns (exit code, stdout, stderr)."""
    def limits():
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
        if read_only:
            _drop_file_override()

    r = subprocess.run(PY + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                       env=env or _env(), preexec_fn=limits)
    return r.returncode, r.stdout, r.stderr


def snapshot(folder):
    """Every file under `folder` (hidden ones included) with its bytes and mode, and every folder."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for d in dirs:
            out[os.path.relpath(os.path.join(root, d), folder) + "/"] = None
        for f in files:
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, folder)] = (fh.read(), os.stat(p).st_mode)
    return out


def one_line_error(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return len(lines) == 1 and lines[0].startswith("uvtool: ")


@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    """Inputs of every command: a mesh to unwrap, one with UVs, two poses, handles."""
    d = tmp_path_factory.mktemp("inputs")
    for name in ("torus.obj", "bar-straight.obj", "bar-twisted.obj", "bar-twist.json"):
        (d / name).write_bytes((SAMPLES / name).read_bytes())
    code, _, err = uvtool("unwrap", d / "torus.obj", "-o", d / "torus-uv.obj")
    assert code == 0, err
    for p in d.iterdir():
        p.chmod(0o644)
    d.chmod(0o755)
    return d


def commands(a, out):
    """Each command with every output it can write, into folder `out`."""
    return {
        "unwrap": ["unwrap", a / "torus.obj", "-o", out / "u.obj", "--report", out / "u.json", "--layout",
                   out / "l.png", "--heatmap", out / "h.png", "--chart-ids", out / "c.txt"],
        "checker-render": ["checker-render", a / "torus-uv.obj", "-o", out / "r.png", "--size", "256",
                           "--report", out / "r.json"],
        "layout": ["layout", a / "torus-uv.obj", "-o", out / "l.png", "--size", "256", "--report", out / "l.json"],
        "morph": ["morph", a / "bar-straight.obj", a / "bar-twisted.obj", "-o", out / "frames", "--frames", "5",
                  "--report", out / "m.json"],
        "deform": ["deform", a / "bar-straight.obj", "--handles", a / "bar-twist.json", "-o", out / "d.obj",
                   "--report", out / "d.json"],
        "batch": ["batch", "unwrap", "-g", str(a / "*.obj"), "-o", str(out / "{stem}-b.obj"), "--report",
                  out / "b.json"],
    }


def _sizes(a, tmp_path, name):
    """The sizes of the files the command writes when nothing fails."""
    ok = tmp_path / "ok"
    ok.mkdir()
    code, _, err = uvtool(*commands(a, ok)[name])
    assert code == 0, err
    return sorted(len(v[0]) for v in snapshot(ok).values() if v is not None)


@pytest.mark.parametrize("name", ["unwrap", "checker-render", "layout", "morph", "deform", "batch"])
def test_file_size_limit_leaves_the_folder_as_it_was(assets, tmp_path, name):
    """RLIMIT_FSIZE between the smallest and the largest output: the small ones are written
    to temporaries first, then the large one fails; none may appear."""
    sizes = _sizes(assets, tmp_path, name)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("a file that was there before\n")
    before = snapshot(out)
    # batch: each job is its own transaction, so only a limit every job exceeds leaves nothing
    limit = 256 if name == "batch" else (sizes[0] + sizes[-1]) // 2
    if name != "batch" and sizes[0] == sizes[-1]:
        limit = sizes[0] // 2
    code, _, err = uvtool(*commands(assets, out)[name], fsize=limit)
    assert code in (1, 2), err
    assert one_line_error(err) or name == "batch", err
    assert snapshot(out) == before
    if name != "batch":
        assert "cannot write" in err and "internal error" not in err, err


@pytest.mark.parametrize("name", ["unwrap", "checker-render", "layout", "morph", "deform", "batch"])
def test_read_only_folder_is_refused_before_any_work(assets, tmp_path, name):
    out = tmp_path / "ro"
    out.mkdir()
    (out / "keep.txt").write_text("x\n")
    out.chmod(0o555)
    before = snapshot(out)
    try:
        code, _, err = uvtool(*commands(assets, out)[name], read_only=True)
    finally:
        out.chmod(0o755)
    assert code == 2, err
    assert one_line_error(err) and "not writable" in err, err
    assert snapshot(out) == before


@pytest.mark.parametrize("name", ["unwrap", "checker-render", "layout", "morph", "deform", "batch"])
def test_path_through_a_missing_folder_is_refused(assets, tmp_path, name):
    """``missing/../x``: normalized it would be in tmp_path, but the system resolves "missing"."""
    before = snapshot(tmp_path)
    code, _, err = uvtool(*commands(assets, tmp_path / "missing" / "..")[name])
    assert code == 2, err
    assert one_line_error(err) and "does not exist" in err, err
    assert snapshot(tmp_path) == before


def test_report_equal_to_the_input_is_refused_before_reading_it(tmp_path):
    """The input is not even a mesh: the refusal comes first, and the file stays as it was."""
    bad = tmp_path / "in.obj"
    bad.write_text("not a mesh at all\n")
    code, _, err = uvtool("unwrap", bad, "-o", tmp_path / "o.obj", "--report", bad)
    assert code == 2 and one_line_error(err) and "refusing to overwrite" in err, err
    assert bad.read_text() == "not a mesh at all\n" and sorted(os.listdir(tmp_path)) == ["in.obj"]


def test_outputs_follow_the_umask_and_an_existing_files_mode(assets, tmp_path):
    out = tmp_path / "o.obj"
    env = _env()
    code, _, err = uvtool("unwrap", assets / "torus.obj", "-o", out)
    assert code == 0, err
    mask = os.umask(0)
    os.umask(mask)
    assert (out.stat().st_mode & 0o777) == 0o666 & ~mask
    out.chmod(0o600)
    code, _, err = uvtool("unwrap", assets / "torus.obj", "-o", out, env=env)
    assert code == 0 and (out.stat().st_mode & 0o777) == 0o600, err


# --- processes and signals -------------------------------------------------------------------


def live_group(pgid):
    """Pids of the processes of group `pgid` that are alive (not zombies), from /proc."""
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                st = fh.read()
        except OSError:
            continue
        fields = st[st.rindex(")") + 2:].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            pids.append(int(d))
    return pids


def wait_for(cond, timeout, step=0.05):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(step)
    return cond()


@pytest.fixture(scope="module")
def big_torus(tmp_path_factory):
    """60,000 faces: the atlas's levels go to its worker pool."""
    from uvtool.io import write_obj
    from uvtool.synthetic import torus

    d = tmp_path_factory.mktemp("big")
    V, F = torus(250, 120, noise=0.02)
    write_obj(d / "torus60k.obj", V, F)
    return d / "torus60k.obj"


def signal_when(proc, sig, ready, settle):
    """Send `sig` to `proc` once ``ready(proc)`` holds and `settle` seconds more have passed;
    returns (proc, its stderr). The whole group is killed if anything goes wrong."""
    try:
        assert wait_for(lambda: ready(proc), 120), "the command never got to the point of the signal"
        time.sleep(settle)
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc, err


def _start(args, env):
    return subprocess.Popen(PY + [str(a) for a in args], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL], ids=lambda s: s.name)
@pytest.mark.parametrize("mode", ["atlas-workers", "xatlas"])
def test_signal_mid_run_takes_the_children_and_the_temporaries(big_torus, tmp_path, sig, mode):
    out = tmp_path / "out"
    out.mkdir()
    args = ["unwrap", big_torus, "-o", out / "u.obj", "--report", out / "r.json", "--layout", out / "l.png"]
    env = _env(UVTOOL_WORKERS=2)
    if mode == "xatlas":
        from uvtool.baselines.xatlas_worker import FAULT_ENV

        args += ["-m", "xatlas"]
        env[FAULT_ENV] = "hang"  # the worker spins as xatlas does on some meshes: surely mid-run
    # mid-run: the command and its children (2 pool workers, or the xatlas worker) are up
    need = 3 if mode == "atlas-workers" else 2
    proc, err = signal_when(_start(args, env), sig, lambda p: len(live_group(p.pid)) >= need, settle=0.3)
    assert wait_for(lambda: not live_group(proc.pid), GONE_WITHIN), f"left running: {live_group(proc.pid)}"
    assert os.listdir(out) == []  # no output, no temporary
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + sig, err
        assert one_line_error(err) and sig.name in err, err


SEGV_WHEN_WORKERS = """
import os, signal, threading, time
if b"segv-me" in open("/proc/self/cmdline", "rb").read():
    def _watch():
        import multiprocessing
        while not multiprocessing.active_children():
            time.sleep(0.05)
        time.sleep(0.3)
        os.kill(os.getpid(), signal.SIGSEGV)
    threading.Thread(target=_watch, daemon=True).start()
"""


def test_batch_reports_a_job_killed_by_sigsegv_and_finishes_the_others(big_torus, tmp_path):
    """The job crashes while its pool workers run; batch does not wait for them (they hold its
    stdout and stderr open), names the signal and runs the other jobs."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SEGV_WHEN_WORKERS)
    inp = tmp_path / "in"
    inp.mkdir()
    (inp / "segv-me.obj").symlink_to(big_torus)
    for name in ("bar-straight.obj", "torus.obj"):
        (inp / name).write_bytes((SAMPLES / name).read_bytes())
    out = tmp_path / "out"
    env = _env(UVTOOL_WORKERS=2, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    proc = _start(["batch", "unwrap", "-g", inp / "*.obj", "-o", str(out / "{stem}.obj"), "--report",
                   tmp_path / "b.json"], env)
    try:
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 1, err
    assert "failed (SIGSEGV)" in err, err
    recs = {os.path.basename(r["inputs"][0]): r for r in map(json.loads, (tmp_path / "b.json").read_text().splitlines())
            if "summary" not in r}
    assert recs["segv-me.obj"]["status"] == "failed" and recs["segv-me.obj"]["signal"] == "SIGSEGV"
    assert recs["bar-straight.obj"]["status"] == "ok" and recs["torus.obj"]["status"] == "ok"
    # the outputs and their stamps (what made them: `batch` skips them next time), nothing else
    assert sorted(os.listdir(out)) == [".bar-straight.obj.uvtool-stamp.json", ".torus.obj.uvtool-stamp.json",
                                       "bar-straight.obj", "torus.obj"]
    assert wait_for(lambda: not live_group(proc.pid), GONE_WITHIN)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=lambda s: s.name)
def test_signal_to_batch_stops_its_jobs(big_torus, tmp_path, sig):
    """Jobs run in their own sessions (so a job's crash stays its own); batch must still stop them."""
    from uvtool.baselines.xatlas_worker import FAULT_ENV

    inp = tmp_path / "in"
    inp.mkdir()
    for k in range(3):
        (inp / f"m{k}.obj").symlink_to(big_torus)
    out = tmp_path / "out"
    out.mkdir()
    env = _env(**{FAULT_ENV: "hang"})
    proc = _start(["batch", "unwrap", "-g", inp / "*.obj", "-o", str(out / "{stem}.obj"), "-j", "2", "--",
                   "-m", "xatlas"], env)

    def jobs():  # the jobs' processes, found by their input names (they are in other groups)
        found = []
        for d in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{d}/cmdline", "rb") as fh:
                    cmd = fh.read()
            except OSError:
                continue
            if str(inp).encode() in cmd and int(d) != proc.pid:
                found.append(int(d))
        return found

    proc, err = signal_when(proc, sig, lambda p: len(jobs()) >= 2, settle=1.0)  # (their xatlas workers start too)
    assert proc.returncode == 128 + sig, err
    assert wait_for(lambda: not jobs(), GONE_WITHIN), f"jobs left running: {jobs()}"
    time.sleep(0.5)
    assert os.listdir(out) == []  # no output, no temporary, now or later
