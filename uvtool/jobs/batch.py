"""`uvtool batch`: run one subcommand over many files, isolated, in parallel, make-style.

Each job is a separate process (``python -m uvtool SUBCOMMAND ...``), so a crash, a hang
(``timeout``) or an error in one file never touches the others. Jobs come from globs with
an output template, or from a manifest; templates (``{stem}``, ``{name}``, ``{dir}``,
``{ext}``, ``{index}``) are filled in the output path and in the extra arguments. A job whose
outputs are all newer than its inputs is skipped, as make does. Results are reported in
input order, one JSON object per job, whatever the number of workers.
"""

import contextlib
import glob as globmod
import json
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from ..errors import InputError
from ..processes import signal_name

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
        raise InputError(f"bad template {text!r}: {exc} (use {{stem}}, {{name}}, {{dir}}, {{ext}}, {{index}})") from None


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


def jobs_from_globs(command, patterns, output, extra, prints_json=True):
    """Jobs for every file matching the glob patterns (sorted, each once)."""
    files = sorted({f for p in patterns for f in globmod.glob(p, recursive=True) if os.path.isfile(f)})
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


def up_to_date(job):
    """True if every output exists and is newer than every input (make's rule)."""
    if not job.outputs:
        return False
    try:
        newest_in = max(os.path.getmtime(p) for p in job.inputs + job.extra_inputs) if job.inputs else 0.0
        oldest_out = min(os.path.getmtime(p) for p in job.outputs)
    except OSError:
        return False
    return oldest_out >= newest_in


class _Running:
    """The jobs' processes now running, so that a signal to `batch` can stop them all."""

    def __init__(self):
        self.lock = threading.Lock()
        self.procs = {}
        self.stopping = False

    def add(self, job, proc):
        with self.lock:
            if self.stopping:
                _kill_group(proc.pid, signal.SIGKILL)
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
            _kill_group(proc.pid, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for job, proc in running:
            try:
                proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            _kill_group(proc.pid, signal.SIGKILL)
            _remove_partial(job)


def _kill_group(pgid, sig):
    with contextlib.suppress(OSError):
        os.killpg(pgid, sig)


def job_command(job):
    """The job's command line: options first, then ``--`` and the inputs (a file named
    ``-v.obj`` is an input, not an option)."""
    n = len(job.inputs)
    opts = job.args[1 + n:] + (["--json"] if job.prints_json else [])
    tail = ["--"] + job.inputs if n else []
    return [sys.executable, "-m", "uvtool", "-q", job.args[0]] + opts + tail


def run_job(job, timeout=None, env=None, running=None):
    """Run one job in its own process group (session); returns its result record.

    The job's output goes to unnamed temporary files, not pipes: the job's end is its own
    exit, whatever its children do with inherited descriptors; its whole group is then
    killed, so that nothing it started outlives it.
    """
    t0 = time.perf_counter()
    rec = {"index": job.index, "command": job.args[0], "inputs": job.inputs, "outputs": job.outputs,
           "args": job.args[1:]}
    running = running or _Running()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        try:
            for o in job.outputs:  # pipelines expect `mkdir -p` of the output folders
                os.makedirs(os.path.dirname(os.path.abspath(o)), exist_ok=True)
            proc = subprocess.Popen(job_command(job), stdin=subprocess.DEVNULL, stdout=out, stderr=err, env=env,
                                    start_new_session=True, text=True)
        except OSError as exc:
            return dict(rec, status="failed", exit_code=None, error=f"could not start: {exc}", seconds=0.0)
        running.add(job, proc)
        try:
            try:
                code = proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                code = None
            _kill_group(proc.pid, signal.SIGKILL)  # the job's leftovers (none, normally)
            if code is None:
                proc.wait()
        finally:
            running.remove(job)
        seconds = round(time.perf_counter() - t0, 3)
        if code is None:
            _remove_partial(job)
            return dict(rec, status="timeout", exit_code=None, error=f"timed out after {timeout:g} s",
                        seconds=seconds)
        out.seek(0)
        err.seek(0)
        text, lines = out.read(), [ln for ln in err.read().splitlines() if ln.strip()]
    rec.update(exit_code=code, seconds=seconds)
    if code == 0:
        rec["status"] = "ok"
        try:
            rec["report"] = json.loads(text) if text.strip() else None
        except json.JSONDecodeError:
            rec["report"] = None
    elif code < 0:  # died by a signal (a crash, the OOM killer): nothing of it can be trusted
        rec.update(status="failed", signal=signal_name(code), error=f"killed by {signal_name(code)}")
        _remove_partial(job)
    else:
        rec["status"] = "failed"
        rec["error"] = lines[-1] if lines else f"exit code {code}"
    return rec


def _remove_partial(job):
    """A killed job may leave its temporary files (never its outputs, which are renamed last)."""
    for o in job.outputs:
        folder = os.path.dirname(os.path.abspath(o)) or "."
        prefix = "." + os.path.basename(o) + "."
        try:
            for name in os.listdir(folder):
                if name.startswith(prefix):
                    os.unlink(os.path.join(folder, name))
        except OSError:
            pass


def run_batch(jobs, workers=1, timeout=None, force=False, progress=None):
    """Run jobs with `workers` processes at a time; returns the records in job order.

    An exception in the caller's thread while jobs run (SIGTERM, Ctrl-C) stops every running
    job and its group, removes their temporaries and propagates.
    """
    env = dict(os.environ)
    if workers > 1:
        env.setdefault("UVTOOL_WORKERS", "1")  # no nested parallelism: the jobs share the cores
    records = [None] * len(jobs)
    todo = []
    for j in jobs:
        if not force and up_to_date(j):
            records[j.index] = {"index": j.index, "command": j.args[0], "inputs": j.inputs, "outputs": j.outputs,
                                "args": j.args[1:], "status": "skipped", "exit_code": None, "seconds": 0.0}
            if progress:
                progress(records[j.index])
        else:
            todo.append(j)
    running = _Running()

    def one(job):
        if running.stopping:
            return None
        return run_job(job, timeout, env, running)

    pool = ThreadPoolExecutor(max_workers=max(1, int(workers)))
    try:
        for rec in pool.map(one, todo):
            records[rec["index"]] = rec
            if progress:
                progress(rec)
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
