"""Running one batch job, wherever it runs: its command line, local copies of its URL paths,
and its result record from its exit code and output (`uvtool.jobs.batch` runs it in a process
of its own, `uvtool.jobs.warm` in a fork of a warm process)."""

import contextlib
import dataclasses
import json
import os
import posixpath
import signal
import sys
import tempfile
import time

from ..errors import UvtoolError
from ..io import remote
from ..processes import signal_name
from .report import SOURCE_NAMES_ENV

#: what ends a job's process group; Windows has no SIGKILL (nor process groups)
KILL = getattr(signal, "SIGKILL", signal.SIGTERM)
#: the fields of a record that never change between runs (`seconds` and `report` hold timings)
STABLE_FIELDS = ("index", "command", "inputs", "outputs", "args", "status", "exit_code", "error", "signal")


def job_command(job):
    """The job's command line: options first, then ``--`` and the inputs (a file named
    ``-v.obj`` is an input, not an option)."""
    n = len(job.inputs)
    opts = job.args[1 + n:] + (["--json"] if job.prints_json else [])
    tail = ["--"] + job.inputs if n else []
    return [sys.executable, "-m", "uvtool", "-q", job.args[0]] + opts + tail


def base_record(job):
    """The fields of a job's record known before it runs."""
    return {"index": job.index, "command": job.args[0], "inputs": job.inputs, "outputs": job.outputs,
            "args": job.args[1:]}


@contextlib.contextmanager
def staged(job):
    """The job with its URL paths replaced by local ones (URL inputs fetched), and that map.

    Plain paths are kept: a shared filesystem needs no copy. The local copies live in a
    temporary folder removed at the end of the block, so `job_record` (which commits the
    outputs to their URLs) runs inside it.
    """
    urls = list(dict.fromkeys(p for p in job.inputs + job.extra_inputs + job.outputs if remote.is_url(p)))
    if not urls:
        yield job, {}
        return
    with tempfile.TemporaryDirectory(prefix="uvtool-job-") as d:
        local = {}
        for k, u in enumerate(urls):  # one folder per URL: two URLs may end in the same name
            os.mkdir(os.path.join(d, str(k)))
            local[u] = os.path.join(d, str(k), posixpath.basename(u.rstrip("/")))
        for u in dict.fromkeys(job.inputs + job.extra_inputs):
            if u in local:
                remote.fetch(u, local[u])

        def sub(paths):
            return [local.get(p, p) for p in paths]

        yield dataclasses.replace(job, inputs=sub(job.inputs), outputs=sub(job.outputs),
                                  extra_inputs=sub(job.extra_inputs), args=sub(job.args)), local


def job_record(job, ljob, local, code, text, err, timeout, seconds):
    """A finished job's record (the same for a job run in a process of its own or in a warm worker).

    Parameters
    ----------
    job, ljob : Job
        The job as given, and as run (`staged`: URLs replaced by local paths).
    local : dict
        URL -> local path of `staged`; the outputs are committed to their URLs on success.
    code : int or None
        The exit code (negative: killed by that signal), None when it timed out.
    text, err : str
        What the job printed on stdout (its JSON report) and on stderr.
    timeout : float or None
    seconds : float
    """
    rec = dict(base_record(job), exit_code=code, seconds=seconds)
    if code is None:
        _remove_partial(ljob)
        return dict(rec, status="timeout", error=f"timed out after {timeout:g} s")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if code == 0:
        for u, p in local.items():  # the report names the URLs, not the local copies
            text = text.replace(json.dumps(p)[1:-1], json.dumps(u)[1:-1])
        try:
            for o in job.outputs:
                if o in local:
                    remote.commit(local[o], o)
        except UvtoolError as exc:
            return dict(rec, status="failed", exit_code=exc.exit_code, error=f"uvtool: error: {exc}")
        rec["status"] = "ok"
        try:
            rec["report"] = json.loads(text) if text.strip() else None
        except json.JSONDecodeError:
            rec["report"] = None
    elif code < 0:  # died by a signal (a crash, the OOM killer): nothing of it can be trusted
        rec.update(status="failed", signal=signal_name(code), error=f"killed by {signal_name(code)}")
        _remove_partial(ljob)
    else:
        rec["status"] = "failed"
        rec["error"] = lines[-1] if lines else f"exit code {code}"
    return rec


def make_output_folders(job):
    """Pipelines expect `mkdir -p` of the output folders (URLs get theirs when committed)."""
    for o in job.outputs:
        if not remote.is_url(o):
            os.makedirs(os.path.dirname(os.path.abspath(o)), exist_ok=True)


def run_staged(job, run, timeout=None):
    """`run(ljob, env)` -> (code, stdout, stderr) on the staged job; its record (a failed fetch: failed).

    `env` holds what the job's environment needs besides the runner's own: the URLs of its
    local copies (`SOURCE_NAMES_ENV`)."""
    t0 = time.perf_counter()
    try:
        with staged(job) as (ljob, local):
            make_output_folders(ljob)
            env = {SOURCE_NAMES_ENV: json.dumps({p: u for u, p in local.items()})} if local else {}
            code, text, err = run(ljob, env)
            return job_record(job, ljob, local, code, text, err, timeout, round(time.perf_counter() - t0, 3))
    except UvtoolError as exc:  # an input URL that cannot be read, as the job would say it
        return dict(base_record(job), status="failed", exit_code=exc.exit_code, error=f"uvtool: error: {exc}",
                    seconds=round(time.perf_counter() - t0, 3))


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
