"""Jobs in a warm process: uvtool imported once, each job a fresh fork of that process.

A job in a process of its own pays the interpreter's start and uvtool's imports (numpy,
scipy, the library: about a second) before any work. Here a single-threaded zygote (the
standard library's forkserver) imports all of it once, and every job is a child forked from
it that runs ``python -m uvtool ...`` as a subprocess would, with its stdout and stderr in
files: the same exit codes, messages and bytes, and the same isolation (a job that
segfaults, runs out of memory or hangs ends its own child, never the caller). A timed-out job
is killed with its whole process group. Where fork is missing (Windows) each job is spawned:
correct, only not warm.

The caller must be allowed to have children: a Dask worker must not be a daemonic process
(``distributed.worker.daemon: false``; `uvtool.jobs.cluster` checks it).
"""

import contextlib
import multiprocessing
import os
import pkgutil
import runpy
import sys
import tempfile
import threading

from .runner import KILL, job_command, run_staged

#: imported by the zygote besides all of uvtool: what commands load lazily (a missing one is skipped)
THIRD_PARTY = ["numpy", "scipy.sparse", "scipy.sparse.linalg", "scipy.sparse.csgraph", "scipy.spatial",
               "trimesh", "OpenImageIO", "PIL.Image", "yaml", "qdldl", "click"]
#: modules of uvtool the zygote does not import: entry points, and those that run the zygote
NOT_PRELOADED = {"uvtool.__main__", "uvtool.jobs.warm", "uvtool.jobs.cluster", "uvtool.cli.reference",
                 "uvtool.baselines.xatlas_worker"}

_LOCK = threading.Lock()
_CONTEXT = []


def preload_modules():
    """Every module of uvtool but `NOT_PRELOADED`, and `THIRD_PARTY`, as import names."""
    import uvtool

    names = [m.name for m in pkgutil.walk_packages(uvtool.__path__, "uvtool.") if m.name not in NOT_PRELOADED]
    return THIRD_PARTY + ["uvtool"] + sorted(names)


def context():
    """The multiprocessing context jobs start from: a forkserver with uvtool preloaded
    (started on first use, once per process), or spawn where there is no fork."""
    with _LOCK:
        if not _CONTEXT:
            if "forkserver" in multiprocessing.get_all_start_methods():
                ctx = multiprocessing.get_context("forkserver")
                ctx.set_forkserver_preload(preload_modules())
                from multiprocessing import forkserver

                forkserver.ensure_running()  # now, not in the first job's time
            else:
                ctx = multiprocessing.get_context("spawn")
            _CONTEXT.append(ctx)
        return _CONTEXT[0]


def _child(argv, out_path, err_path, env):
    """In the job's child: its own group, stdout and stderr to files, then ``python -m uvtool``."""
    import gc

    from ..processes import die_with_parent

    # the zygote's objects (every module) are never garbage: keep the collector from walking
    # them at every full collection (and from touching their pages, shared with the zygote)
    gc.freeze()
    if hasattr(os, "setsid"):
        os.setsid()  # a group of its own: a timeout kills what the job started too
    # SIGINT stays the job's own (uvtool's main turns it into a clean stop, as in a subprocess)
    die_with_parent(ignore_interrupt=False)
    os.environ.update(env)
    for fd, path in ((1, out_path), (2, err_path)):
        f = os.open(path, os.O_WRONLY | os.O_TRUNC)
        os.dup2(f, fd)
        os.close(f)
    sys.argv = ["uvtool"] + list(argv)
    runpy.run_module("uvtool", run_name="__main__", alter_sys=True)  # ends in sys.exit(code)


class _Forked:
    """Runs a staged job in a child of the warm zygote; (exit code or None on timeout, stdout, stderr)."""

    def __init__(self, timeout, env):
        self.timeout, self.env = timeout, dict(env or {})

    def __call__(self, job, env):
        ctx = context()
        with tempfile.TemporaryDirectory(prefix="uvtool-warm-") as d:
            out, err = os.path.join(d, "out"), os.path.join(d, "err")
            for p in (out, err):
                open(p, "w").close()
            argv = job_command(job)[3:]  # after "python -m uvtool"
            proc = ctx.Process(target=_child, args=(argv, out, err, dict(self.env, **env)), daemon=False,
                               name=f"uvtool-job-{job.index}")
            try:
                proc.start()
            except OSError as exc:
                return 127, "", f"could not start: {exc}"
            try:
                proc.join(self.timeout)
                code = proc.exitcode
                _kill_group(proc)  # on a timeout the job, else its leftovers (none, normally)
                proc.join()
            finally:
                if proc.exitcode is None:  # the caller is unwinding (an interrupt): take the job along
                    _kill_group(proc)
                    proc.join()
                proc.close()
            with open(out) as fo, open(err) as fe:
                return code, fo.read(), fe.read()


def _kill_group(proc):
    with contextlib.suppress(OSError, ValueError):
        proc.kill()  # the job itself, even before it made its group
    if hasattr(os, "killpg"):
        with contextlib.suppress(OSError):
            os.killpg(proc.pid, KILL)


def run_job_warm(job, timeout=None, env=None):
    """Run one job in a child of this process's warm zygote; returns the record `run_job` gives.

    Parameters
    ----------
    job : uvtool.jobs.batch.Job
    timeout : float, optional
        Seconds after which the job's process group is killed (status ``timeout``).
    env : dict, optional
        Variables set in the job's environment (``UVTOOL_WORKERS``).
    """
    return run_staged(job, _Forked(timeout, env), timeout)


def worker_facts():
    """What `uvtool.jobs.cluster` checks on each worker: uvtool's version, and whether the
    process may start children (a daemonic process may not)."""
    from .. import __version__

    return {"uvtool": __version__, "daemon": bool(multiprocessing.current_process().daemon)}
