"""`uvtool batch` throughput: one process per job (today) against warm Dask workers (issue 20).

Jobs: ``unwrap --resolution R`` (default 256) of

- ``small``: N (default 200) game assets, the 30 files of ``../shared/meshes/assets/*.glb``
  (200-2000 faces) repeated under distinct names (symlinks);
- ``large``: M (default 20) meshes of 10-14k faces, ``../shared/meshes/poses/lion/*.obj`` and
  ``poses/cat/*.obj``.

Modes, in the same run, each with 2 processes running jobs:

- ``process``: ``uvtool batch -j 2``: a fresh ``python -m uvtool`` per job (before issue 20
  the only mode);
- ``local:2``: ``uvtool batch --cluster local:2``: a `distributed.LocalCluster` of 2 warm
  workers, its start and stop inside the timed run;
- ``tcp``: ``uvtool batch --cluster tcp://...``: a ``dask scheduler`` and 2 ``dask worker``
  processes started (and warmed by a first batch of 2 jobs) before the timing, as a standing
  cluster would be.

Each batch is a child ``python -m uvtool batch ...`` timed whole (wall clock, with
``--force`` into a fresh folder); jobs/s = jobs / seconds. Every mode's outputs are compared
byte for byte with the process mode's. Per-job overhead: the median wall time, over 10 runs
each, of a trivial job (``stats`` of a 2-face mesh) in a process of its own
(`uvtool.jobs.batch.run_job`) and forked from a warm zygote (`uvtool.jobs.warm.run_job_warm`),
and of ``python -c "import uvtool.cli.main, uvtool.jobs.unwrap"`` (start and the unwrap
job's imports).

    python benchmarks/batch.py [--small 200] [--large 20] [--resolution 256] [--modes process,local:2,tcp]
"""

import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from common import ROOT, SHARED_MESHES, machine_header, table  # noqa: E402

PY = sys.executable


def _inputs(folder, small, large):
    """Symlinks to the small and the large meshes in two folders; their counts."""
    assets = sorted((SHARED_MESHES / "assets").glob("*.glb"))
    big = [p for who in ("lion", "cat") for p in sorted((SHARED_MESHES / "poses" / who).glob("*.obj"))]
    if not assets or not big:
        sys.exit(f"shared meshes not found under {SHARED_MESHES}")
    for name, files, n in (("small", assets, small), ("large", big, large)):
        d = folder / name
        d.mkdir()
        for k in range(n):
            src = files[k % len(files)]
            (d / f"{k:04d}-{src.stem}{src.suffix}").symlink_to(src)
    return {"small": small, "large": large}


def _env():
    return dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))


def _batch(inp, out, resolution, mode):
    """Run one batch in a child; (seconds, report records)."""
    args = [PY, "-m", "uvtool", "batch", "unwrap", "-g", str(inp / "*"), "-o", str(out / "{stem}.obj"), "--force",
            "--report", str(out.parent / f"{out.name}.jsonl")]
    args += ["-j", "2"] if mode == "process" else ["--cluster", mode]
    args += ["--", "--resolution", str(resolution)]
    t0 = time.perf_counter()
    r = subprocess.run(args, env=_env(), capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        sys.exit(f"{mode}: batch failed: {r.stderr[-2000:]}")
    recs = [json.loads(ln) for ln in (out.parent / f"{out.name}.jsonl").read_text().splitlines()][:-1]
    return seconds, recs


def _outputs(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if not p.name.startswith(".")}


class DaskProcesses:
    """A ``dask scheduler`` and two single-threaded ``dask worker`` processes on 127.0.0.1."""

    def __init__(self, folder):
        dask = shutil.which("dask", path=os.path.dirname(PY)) or shutil.which("dask")
        if dask is None:
            sys.exit("the dask command is not installed (pip install 'uvtool[cluster]')")
        env = dict(_env(), DASK_DISTRIBUTED__WORKER__DAEMON="False",
                   DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0",
                   DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0")
        sched = folder / "scheduler.json"
        self.procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                        "--scheduler-file", str(sched)], env=env, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL, start_new_session=True)]
        while not sched.exists():
            time.sleep(0.2)
        self.address = json.loads(sched.read_text())["address"]
        for _ in range(2):
            self.procs.append(subprocess.Popen([dask, "worker", self.address, "--nthreads", "1", "--no-dashboard",
                                                "--host", "127.0.0.1"], env=env, stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL, start_new_session=True))

    def close(self):
        import signal

        for p in self.procs:
            os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            p.wait()


def _overhead(folder):
    """Median seconds of a trivial job in its own process, forked warm, and of start + imports."""
    from uvtool.jobs.batch import Job, run_job
    from uvtool.jobs.warm import context, run_job_warm

    tiny = folder / "tiny.obj"
    tiny.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    job = Job(0, [str(tiny)], [], ["stats", str(tiny)])
    env = _env()
    context()
    run_job_warm(job)  # the zygote's preload is done
    own = statistics.median(run_job(job, env=env)["seconds"] for _ in range(10))
    warm = statistics.median(run_job_warm(job)["seconds"] for _ in range(10))

    def imports():
        t0 = time.perf_counter()
        subprocess.run([PY, "-c", "import uvtool.cli.main, uvtool.jobs.unwrap"], env=env, check=True)
        return time.perf_counter() - t0

    return own, warm, statistics.median(imports() for _ in range(10))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--small", type=int, default=200)
    ap.add_argument("--large", type=int, default=20)
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--modes", default="process,local:2,tcp")
    args = ap.parse_args()
    modes = args.modes.split(",")
    print("\n".join(machine_header(["dask", "distributed"])))
    with tempfile.TemporaryDirectory(prefix="uvtool-bench-batch-") as d:
        d = pathlib.Path(d)
        counts = _inputs(d, args.small, args.large)
        cluster = DaskProcesses(d) if "tcp" in modes else None
        try:
            if cluster is not None:  # warm the standing cluster (zygotes preloaded) outside the timing
                warm = d / "warm-in"
                warm.mkdir()
                for k, p in enumerate(sorted((d / "small").iterdir())[:2]):
                    (warm / p.name).symlink_to(p.resolve())
                _batch(warm, d / "warm-out", args.resolution, cluster.address)
            rows, ref = [], {}
            for kind in ("small", "large"):
                if not counts[kind]:
                    continue
                for mode in modes:
                    spec = cluster.address if mode == "tcp" else mode
                    out = d / f"out-{kind}-{mode.replace(':', '')}"
                    seconds, recs = _batch(d / kind, out, args.resolution, spec)
                    outs = _outputs(out)
                    ref.setdefault(kind, outs)
                    ok = sum(r["status"] == "ok" for r in recs)
                    base = next((r for r in rows if r[0] == kind and r[1] == "process"), None)
                    rows.append([kind, mode, len(recs), ok, f"{seconds:.1f}", f"{len(recs) / seconds:.2f}",
                                 f"{float(base[4]) / seconds:.2f}" if base else "1.00",
                                 "yes" if outs == ref[kind] else "NO"])
                    print(table(["meshes", "mode", "jobs", "ok", "seconds", "jobs/s", "vs process", "same bytes"],
                                rows[-1:]).splitlines()[-1], flush=True)
        finally:
            if cluster is not None:
                cluster.close()
        own, warm, imports = _overhead(d)
    print()
    print(table(["meshes", "mode", "jobs", "ok", "seconds", "jobs/s", "vs process", "same bytes"], rows))
    print()
    print(table(["per-job overhead", "seconds (median of 10)"],
                [["trivial job (stats, 2 faces), own process", f"{own:.3f}"],
                 ["the same job forked from a warm zygote", f"{warm:.3f}"],
                 ["removed per job", f"{own - warm:.3f}"],
                 ["python -c 'import uvtool.cli.main, uvtool.jobs.unwrap'", f"{imports:.3f}"]]))


if __name__ == "__main__":
    main()
