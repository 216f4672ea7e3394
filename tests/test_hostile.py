"""Hostile inputs (issue 15), generated here: each is refused or done within 10 s and 500 MB.

Shapes whose cost used to explode (sliver fans, stars, triangle soups) must cost in
proportion to the work (a soup of 200k triangles cannot fit a 2048 atlas with padding 4
at all, and is refused at once with the resolution it needs); small files that used to expand (an alias bomb, deep nesting, a
face index of 10**30, NaN texture coordinates) must be refused with exit 2 and one line.
Each case runs `python -m uvtool` in a child process with one thread and one worker, and the
bounds are on the child's CPU time and peak resident memory (``os.wait4`` in a small launcher
process), which a shared CI machine does not inflate the way it does wall time; a wall-clock
guard stops a hang.
"""

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import SAMPLES

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux rusage semantics")

CPU_SECONDS = 10.0
#: tests running side by side on the CI's two logical CPUs inflate each other's CPU time (the
#: star took 6.6 s alone, 10.1 s beside another test): the bound is the issue's 10 s alone
#: (benchmarks/hostile.py measures that), twice it when pytest-xdist runs workers in parallel
CPU_SLACK = 2.0 if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) > 1 else 1.0
PEAK_MB = 500.0
WALL_GUARD = 120.0


def write_obj(path, V, F, VT=None):
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in V]
    if VT is not None:
        lines += [f"vt {u:.9g} {v:.9g}" for u, v in VT]
        lines += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in F + 1]
    else:
        lines += [f"f {a} {b} {c}" for a, b, c in F + 1]
    path.write_text("\n".join(lines) + "\n")
    return path


def convex_gon(n):
    """A convex n-gon fanned from one corner: n - 2 slivers, each spanning the polygon."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    V = np.c_[np.cos(t), np.sin(t), np.zeros(n)]
    k = np.arange(1, n - 1)
    return V, np.c_[np.zeros(n - 2, dtype=np.int64), k, k + 1]


def star_gon(n):
    """A star with n rim vertices (every other one at radius 0.3), fanned from its centre."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = np.where(np.arange(n) % 2, 0.3, 1.0)
    V = np.vstack([[0, 0, 0], np.c_[r * np.cos(t), r * np.sin(t), np.zeros(n)]])
    k = np.arange(n)
    return V, np.c_[np.zeros(n, dtype=np.int64), 1 + k, 1 + (k + 1) % n]


def soup(m, seed=0):
    """m separate small triangles scattered in a box."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, 10, (m, 1, 3))
    V = (c + rng.normal(0, 0.05, (m, 3, 3))).reshape(-1, 3)
    return V, np.arange(3 * m).reshape(-1, 3)


#: runs the command and reports its exit code, CPU seconds and peak RSS: a fresh small process,
#: because a child's ru_maxrss starts at its parent's resident size at the fork (Linux), and a
#: test worker may hold hundreds of MB
_LAUNCH = r"""
import json, os, subprocess, sys
with open(sys.argv[1], "w") as err:
    p = subprocess.Popen(sys.argv[2:], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)
    _, status, ru = os.wait4(p.pid, 0)
print(json.dumps([os.waitstatus_to_exitcode(status), ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024.0]))
"""


def run_bounded(args, cwd):
    """Run the CLI in a child; returns (exit code, stderr, CPU seconds, peak MB)."""
    import json
    import signal

    env = dict(os.environ, UVTOOL_WORKERS="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               MKL_NUM_THREADS="1", PYTHONDONTWRITEBYTECODE="1")
    err_path = cwd / "stderr.txt"
    cmd = [sys.executable, "-c", _LAUNCH, str(err_path), sys.executable, "-m", "uvtool"] + [str(a) for a in args]
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            start_new_session=True, text=True)
    try:
        out, _ = proc.communicate(timeout=WALL_GUARD)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        pytest.fail(f"{' '.join(map(str, args))}: still running after {WALL_GUARD:g} s")
    code, cpu, peak = json.loads(out)
    return code, err_path.read_text(), cpu, peak


def _case_files(name, d):
    if name == "10000-gon":
        return ["unwrap", write_obj(d / "gon.obj", *convex_gon(10000)), "-o", d / "out.obj"], 0, None
    if name == "star-10000-gon":
        return ["unwrap", write_obj(d / "star.obj", *star_gon(10000)), "-o", d / "out.obj"], 0, None
    if name == "soup-200k":
        # at 2048 pixels with padding 4 each chart needs 5 x 5 pixels: 167,772 charts at most,
        # so 200k separate triangles are refused at once, naming the resolution they need
        return (["unwrap", write_obj(d / "soup.obj", *soup(200_000)), "-o", d / "out.obj"], 2,
                "raise the resolution (to at least 2")
    if name == "soup-20k":
        return ["unwrap", write_obj(d / "soup.obj", *soup(20_000)), "-o", d / "out.obj"], 0, None
    if name == "alias-bomb":
        lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
        lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
        lines += ["handles: [{select: {ids: *a9}, transform: {translate: [0, 0, 1]}}]"]
        (d / "h.yaml").write_text("\n".join(lines) + "\n")
        return (["deform", SAMPLES / "bar-straight.obj", "--handles", d / "h.yaml", "-o", d / "out.obj"], 2,
                "aliases")
    if name == "deep-json-100k":
        (d / "h.json").write_text('{"handles": ' + "[" * 100_000 + "]" * 100_000 + "}")
        return (["deform", SAMPLES / "bar-straight.obj", "--handles", d / "h.json", "-o", d / "out.obj"], 2,
                "nested")
    if name == "index-10**30":
        (d / "big.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + str(10 ** 30) + "\n")
        return ["unwrap", d / "big.obj", "-o", d / "out.obj"], 2, "out of range"
    if name == "nan-uvs-stats":
        V, F = convex_gon(8)
        VT = V[:, :2].copy()
        VT[3] = np.nan
        return ["stats", write_obj(d / "nan.obj", V, F, VT)], 2, "not finite"
    raise KeyError(name)


CASES = ["10000-gon", "star-10000-gon", "soup-20k", "soup-200k", "alias-bomb", "deep-json-100k", "index-10**30", "nan-uvs-stats"]


@pytest.mark.parametrize("name", CASES)
def test_hostile_input_is_refused_or_done_within_bounds(tmp_path, name):
    args, expect, message = _case_files(name, tmp_path)
    code, err, cpu, peak = run_bounded(args, tmp_path)
    assert code == expect, err
    if expect == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and message in lines[0], err
        assert not (tmp_path / "out.obj").exists()
    else:
        assert (tmp_path / "out.obj").exists()
    assert cpu <= CPU_SECONDS * CPU_SLACK, f"{name}: {cpu:.1f} s of CPU"
    assert peak <= PEAK_MB, f"{name}: {peak:.0f} MB peak"
