"""`uvtool batch`: run one subcommand over many files, isolated, in parallel, make-style.

Each job is a separate process (``python -m uvtool SUBCOMMAND ...``), so a crash, a hang
(``timeout``) or an error in one file never touches the others. Jobs come from globs with
an output template, or from a manifest; templates (``{stem}``, ``{name}``, ``{dir}``,
``{ext}``, ``{index}``) are filled in the output path and in the extra arguments. A job whose
outputs are all newer than its inputs and were made by the same command, arguments and uvtool
version (the job's stamp, a hidden ``.NAME.uvtool-stamp.json`` beside its first output) is
skipped. Results are reported in input order, one JSON object per job, whatever the number of
workers and wherever they run (`uvtool.jobs.cluster` runs the same jobs on a Dask cluster,
in warm workers). Paths may be fsspec URLs (`uvtool.io.remote`): a job then runs on local
copies and its outputs are committed to their URLs when it succeeds.
"""

import contextlib
import glob as globmod
import json
import os
import posixpath
import shlex
import signal
import subprocess
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from ..errors import InputError, UvtoolError
from ..io import remote
from ..processes import cpu_share
from .runner import KILL, STABLE_FIELDS, _remove_partial, base_record, job_command, run_staged  # noqa: F401


@dataclass
class Job:
    """One run of a subcommand: inputs (first is the main one), outputs, all arguments.

    ``prints_json``: the subcommand prints its report with ``--json`` (stats prints it anyway).
    """

    index: int
    inputs: list
    outputs: list
    args: list
    extra_inputs: list = field(default_factory=list)  # files the job reads besides inputs (handles)
    prints_json: bool = True


def _fill(text, path, index):
    stem, ext = os.path.splitext(os.path.basename(path))
    try:
        return text.format(stem=stem, name=os.path.basename(path), dir=os.path.dirname(path) or ".",
                           ext=ext, index=index)
    except (KeyError, IndexError, ValueError) as exc:
        raise InputError(f"bad template {text!r}: {exc} "
                         "(use {stem}, {name}, {dir}, {ext}, {index})") from None


def _outputs_in(args):
    """The output files named in a subcommand's arguments (-o/--output, --report, images)."""
    out = []
    flags = {"-o", "--output", "--report", "--layout", "--heatmap", "--chart-ids", "--markdown"}
    for k, a in enumerate(args[:-1]):
        if a in flags:
            out.append(args[k + 1])
    return out


def _inputs_in(args):
    flags = {"--handles"}
    return [args[k + 1] for k, a in enumerate(args[:-1]) if a in flags]


def _glob(pattern):
    if remote.is_url(pattern):
        return remote.glob(pattern)
    return [f for f in globmod.glob(pattern, recursive=True) if os.path.isfile(f)]


def jobs_from_globs(command, patterns, output, extra, prints_json=True):
    """Jobs for every file matching the glob patterns (sorted, each once)."""
    files = sorted({f for p in patterns for f in _glob(p)})
    if not files:
        raise InputError(f"no file matches {' '.join(patterns)}")
    jobs = []
    for i, f in enumerate(files):
        args = [_fill(a, f, i) for a in extra]
        if output is not None:
            args = ["-o", _fill(output, f, i)] + args
        full = [command, f] + args
        jobs.append(Job(i, [f], _outputs_in(full), full, _inputs_in(full), prints_json))
    return jobs


def jobs_from_manifest(command, path, extra, takes_input=True, prints_json=True):
    """Jobs from a manifest: JSON lines ``{"inputs": [...] or "input": ..., "output": ...,
    "args": [...]}``, or plain lines ``INPUT [OUTPUT] [ARGS ...]`` (shell quoting); ``#``
    comments and blank lines are skipped. Extra arguments are appended to every job.
    `takes_input`: the command's first argument is an input file (a line needs one)."""
    try:
        with open(path) as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read manifest: {exc}", path) from None
    jobs = []
    for ln, line in enumerate(lines, 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if s.startswith("{"):
            try:
                d = json.loads(s)
            except json.JSONDecodeError as exc:
                raise InputError(f"line {ln}: invalid JSON: {exc}", path) from None
            inputs = d.get("inputs") or ([d["input"]] if "input" in d else [])
            output, args = d.get("output"), [str(a) for a in d.get("args", [])]
        else:
            try:
                parts = shlex.split(s)
            except ValueError as exc:
                raise InputError(f"line {ln}: {exc}", path) from None
            inputs, output, args = parts[:1], (parts[1] if len(parts) > 1 else None), parts[2:]
        if not inputs and takes_input:
            raise InputError(f"line {ln}: no input", path)
        i = len(jobs)
        main = inputs[0] if inputs else path
        args = [_fill(a, main, i) for a in args + list(extra)]
        full = [command] + [str(x) for x in inputs] + (["-o", _fill(output, main, i)] if output else []) + args
        jobs.append(Job(i, [str(x) for x in inputs], _outputs_in(full), full, _inputs_in(full), prints_json))
    if not jobs:
        raise InputError("the manifest lists no job", path)
    return jobs


def stamp_path(job):
    """The job's stamp: a hidden JSON file beside its first output (None without outputs)."""
    if not job.outputs:
        return None
    first = job.outputs[0].rstrip("/")
    join, split = (posixpath.join, posixpath.split) if remote.is_url(first) else (os.path.join, os.path.split)
    folder, name = split(first)
    return join(folder, f".{name}.uvtool-stamp.json")


def stamp(job):
    """What made the job's outputs: uvtool's version and the full command line (a dict)."""
    import uvtool

    return {"uvtool": uvtool.__version__, "args": list(job.args)}


def write_stamp(job):
    """Record that the job's outputs were made by its command, arguments and this uvtool."""
    path = stamp_path(job)
    if path is not None:
        remote.write_text(path, json.dumps(stamp(job), sort_keys=True) + "\n")


def up_to_date(job):
    """True if every output exists, is newer than every input (make's rule), and the job's
    stamp says the same command, arguments and uvtool version made them."""
    if not job.outputs:
        return False
    try:
        newest_in = max(remote.modified(p) for p in job.inputs + job.extra_inputs) if job.inputs else 0.0
        oldest_out = min(remote.modified(p) for p in job.outputs)
        made_by = json.loads(remote.read_text(stamp_path(job)))
    except (OSError, ValueError):
        return False
    return oldest_out >= newest_in and made_by == stamp(job)


class _Running:
    """The jobs' processes now running, so that a signal to `batch` can stop them all."""

    def __init__(self):
        self.lock = threading.Lock()
        self.procs = {}
        self.stopping = False

    def add(self, job, proc):
        with self.lock:
            if self.stopping:
                _kill_tree(proc)
            self.procs[job.index] = (job, proc)

    def remove(self, job):
        with self.lock:
            self.procs.pop(job.index, None)

    def stop(self, grace=3.0):
        """Ask every running job to stop (SIGTERM: it removes its temporaries), then kill what is left."""
        with self.lock:
            self.stopping = True
            running = list(self.procs.values())
        for _, proc in running:
            _kill_tree(proc, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for job, proc in running:
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            _kill_tree(proc)
            _remove_partial(job)


def _kill_tree(proc, sig=KILL):
    """Signal a job's whole process group (POSIX: it runs in its own session), or only the
    job where there are no groups (Windows: its children end with it, `die_with_parent`)."""
    with contextlib.suppress(OSError):
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, sig)
        elif sig == KILL:
            proc.kill()
        else:
            proc.terminate()


class _Subprocess:
    """Runs a staged job as ``python -m uvtool`` in its own process group (session).

    The job's output goes to unnamed temporary files, not pipes: the job's end is its own
    exit, whatever its children do with inherited descriptors; its whole group is then
    killed, so that nothing it started outlives it.
    """

    def __init__(self, timeout, env, running):
        self.timeout, self.env, self.running = timeout, env, running

    def __call__(self, job, env):
        with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
            try:
                proc = subprocess.Popen(job_command(job), stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                        env=dict(self.env or os.environ, **env), start_new_session=True, text=True)
            except OSError as exc:
                return 127, "", f"could not start: {exc}"
            self.running.add(job, proc)
            try:
                try:
                    code = proc.wait(timeout=self.timeout)
                except subprocess.TimeoutExpired:
                    code = None
                _kill_tree(proc)  # the job's leftovers (none, normally)
                if code is None:
                    proc.wait()
            finally:
                self.running.remove(job)
            out.seek(0)
            err.seek(0)
            return code, out.read(), err.read()


def run_job(job, timeout=None, env=None, running=None):
    """Run one job in a process of its own; returns its result record."""
    return run_staged(job, _Subprocess(timeout, env, running or _Running()), timeout)


def run_batch(jobs, workers=1, timeout=None, force=False, progress=None, cluster=None, retries=0,
              job_workers=None):
    """Run jobs, `workers` at a time or on a Dask cluster; returns the records in job order.

    Parameters
    ----------
    jobs : list of Job
    workers : int
        Jobs at a time on this machine, each in a process of its own (without `cluster`).
    timeout : float, optional
        Seconds after which a job is killed (status ``timeout``).
    force : bool
        Run up-to-date jobs too.
    progress : callable, optional
        Called with each record as it is known.
    cluster : str, optional
        ``local:N`` or a scheduler's address: the jobs run in warm workers there
        (`uvtool.jobs.cluster`), with the same records.
    retries : int
        Times a job lost with its worker (killed, out of memory) is run again (cluster only).
    job_workers : int, optional
        Each job's own pool (``UVTOOL_WORKERS``); default `uvtool.processes.cpu_share`
        of `workers` (1 on a cluster: each worker thread runs a job).

    An exception in the caller's thread while jobs run (SIGTERM, Ctrl-C) stops every running
    job and its group, removes their temporaries and propagates.
    """
    if job_workers is None:
        job_workers = 1 if cluster else cpu_share(workers)
    records = [None] * len(jobs)
    by_index = {j.index: j for j in jobs}
    todo = []
    for j in jobs:
        if not force and up_to_date(j):
            records[j.index] = dict(base_record(j), status="skipped", exit_code=None, seconds=0.0)
            if progress:
                progress(records[j.index])
        else:
            todo.append(j)

    def done(rec):
        records[rec["index"]] = rec
        if rec["status"] == "ok":
            with contextlib.suppress(UvtoolError):  # no stamp: the job is redone next time, no harm
                write_stamp(by_index[rec["index"]])
        if progress:
            progress(rec)

    if cluster:
        from .cluster import run_on_cluster

        for rec in run_on_cluster(cluster, todo, timeout, {"UVTOOL_WORKERS": str(job_workers)}, retries):
            done(rec)
        return records
    env = dict(os.environ, UVTOOL_WORKERS=str(job_workers))
    running = _Running()

    def one(job):
        if running.stopping:
            return None
        return run_job(job, timeout, env, running)

    pool = ThreadPoolExecutor(max_workers=max(1, int(workers)))
    try:
        for rec in pool.map(one, todo):
            done(rec)
    except BaseException:
        running.stop()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return records


def summary(records):
    """Counts per status and the total time."""
    out = {"jobs": len(records)}
    for s in ("ok", "skipped", "failed", "timeout"):
        out[s] = sum(r["status"] == s for r in records)
    out["seconds"] = round(sum(r.get("seconds", 0.0) for r in records), 3)
    return out
