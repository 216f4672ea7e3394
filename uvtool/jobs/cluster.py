"""`uvtool batch --cluster`: the batch's jobs on a Dask distributed cluster, in warm workers.

``local:N`` starts a `distributed.LocalCluster` of N single-threaded worker processes here;
``tcp://HOST:PORT`` joins a scheduler started with ``dask scheduler`` and its ``dask worker``s.
Each job is one Dask task, which runs the job in a fork of the worker's warm zygote
(`uvtool.jobs.warm`): a job that crashes or hangs ends its own child and is reported as in
local mode, and the worker goes on. A worker that dies itself (the OOM killer, a lost
machine) is restarted by its nanny; the job it was running is lost with it, and is run again
up to ``retries`` times before it is reported failed. The scheduler must not retry it on its
own (``distributed.scheduler.allowed-failures: 0``, set here for ``local:N``), so that no job
runs more often than asked. Records come back as jobs finish; `run_batch` puts them in input
order.
"""

import asyncio
import contextlib
import logging
import uuid

from ..errors import InputError
from .runner import base_record
from .warm import run_job_warm, worker_facts

log = logging.getLogger("uvtool")

#: the extra that brings Dask distributed
EXTRA = "pip install 'uvtool[cluster]'"
#: seconds to wait for a scheduler to answer and for its first worker
CONNECT_TIMEOUT = 30.0
#: scheduler and worker settings that make one job one task on one worker thread, run once
CONFIG = {
    "distributed.worker.daemon": False,  # jobs are child processes of the worker
    "distributed.scheduler.allowed-failures": 0,  # a lost job is retried by `run_on_cluster`, counted
    "distributed.scheduler.worker-saturation": 1.0,  # no job waits on a worker that may die: none is lost
}


def parse_spec(spec):
    """``("local", N)`` or ``("address", "tcp://HOST:PORT")``; InputError otherwise."""
    spec = str(spec).strip()
    if spec.startswith("local:"):
        n = spec[len("local:"):]
        if not n.isdigit() or int(n) < 1:
            raise InputError(f"--cluster {spec}: local:N needs a number of workers N >= 1")
        return "local", int(n)
    if "://" in spec and spec.split("://", 1)[1]:
        return "address", spec
    raise InputError(f"--cluster {spec}: give local:N or a scheduler address tcp://HOST:PORT")


def check_spec(spec):
    """`parse_spec`, and Dask distributed importable: before any job is made."""
    _distributed()
    return parse_spec(spec)


def _distributed():
    try:
        import dask
        import distributed
    except ImportError:
        raise InputError(f"--cluster needs Dask distributed: {EXTRA}") from None
    return dask, distributed


class WarmWorkers:
    """Starts the warm zygote on every worker as it joins (restarted ones too), in the background."""

    name = "uvtool-warm"

    def setup(self, worker=None):
        import threading

        from .warm import context

        threading.Thread(target=context, daemon=True, name="uvtool-warm-up").start()


@contextlib.contextmanager
def connect(spec):
    """A `distributed.Client` for `spec` (`parse_spec`), its cluster closed at the end if started here."""
    kind, value = parse_spec(spec)
    dask, distributed = _distributed()
    if not log.isEnabledFor(logging.DEBUG):  # the scheduler's and nannies' news are for -vv; uvtool says what matters
        logging.getLogger("distributed").setLevel(logging.ERROR)
    with dask.config.set(CONFIG), contextlib.ExitStack() as stack:
        if kind == "local":
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=value, threads_per_worker=1, processes=True, dashboard_address=":0",
                silence_logs=logging.ERROR))
            client = stack.enter_context(distributed.Client(cluster))
        else:
            try:
                client = stack.enter_context(distributed.Client(value, timeout=CONNECT_TIMEOUT))
            except (OSError, TimeoutError) as exc:
                raise InputError(f"--cluster {value}: cannot reach the scheduler: {exc}") from None
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
            except TimeoutError:
                raise InputError(f"--cluster {value}: no worker joined the scheduler in "
                                 f"{CONNECT_TIMEOUT:g} s") from None
        log.info("cluster %s: dashboard %s", spec, client.dashboard_link)
        _check_workers(client, spec)
        client.register_plugin(_plugin(distributed)(), name=WarmWorkers.name)
        yield client


def _plugin(distributed):
    """`WarmWorkers` as the `distributed.WorkerPlugin` that `register_plugin` expects."""
    return type("WarmWorkersPlugin", (WarmWorkers, distributed.WorkerPlugin), {})


def _check_workers(client, spec):
    """Refuse workers that run another uvtool or cannot start children; warn if the scheduler retries."""
    from .. import __version__

    for addr, facts in sorted(client.run(worker_facts).items()):
        if facts["uvtool"] != __version__:
            raise InputError(f"--cluster {spec}: worker {addr} runs uvtool {facts['uvtool']}, this is {__version__}")
        if facts["daemon"]:
            raise InputError(f"--cluster {spec}: worker {addr} is a daemonic process and cannot run jobs: start "
                             "workers with DASK_DISTRIBUTED__WORKER__DAEMON=False")
    allowed = client.run_on_scheduler(_allowed_failures)
    if allowed:
        log.warning("the scheduler itself reruns a job lost with its worker %d times (allowed-failures); "
                    "start it with DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0", allowed)


def _allowed_failures(dask_scheduler=None):
    return int(getattr(dask_scheduler, "allowed_failures", 0))


def run_on_cluster(spec, jobs, timeout=None, env=None, retries=0):
    """Run `jobs` on the cluster `spec`; yields each job's record as it finishes.

    A job lost with its worker is submitted again, up to `retries` times, then reported
    ``failed`` with the reason; every other record is the one `uvtool.jobs.batch.run_job`
    gives. Leaving early (an interrupt) cancels the jobs not finished.
    """
    if not jobs:
        return
    dask, distributed = _distributed()
    run = uuid.uuid4().hex[:8]
    with connect(spec) as client:
        attempts = {}
        by_key = {}  # the jobs not finished, by their task's key
        live = {}

        def submit(job):
            attempts[job.index] = attempts.get(job.index, 0) + 1
            key = f"uvtool-job-{run}-{job.index}-{attempts[job.index]}"
            by_key[key] = job
            # earlier jobs first, as in local mode; each job once (pure=False), on any worker
            live[key] = client.submit(run_job_warm, job, timeout, env, key=key, pure=False,
                                      priority=len(jobs) - job.index)
            return live[key]

        pending = distributed.as_completed([submit(j) for j in jobs])
        try:
            for fut in pending:
                job = by_key.pop(fut.key)
                live.pop(fut.key)
                try:
                    rec = fut.result()
                except distributed.KilledWorker as exc:
                    if attempts[job.index] <= retries:
                        log.warning("%s: lost with its worker, run again (%d of %d)", " ".join(job.inputs),
                                    attempts[job.index], retries)
                        pending.add(submit(job))
                        continue
                    rec = _lost(job, exc, attempts[job.index])
                except (Exception, asyncio.CancelledError) as exc:  # cancelled elsewhere, or a bug: that job only
                    rec = _lost(job, exc, attempts[job.index])
                fut.release()
                yield rec
        finally:
            if live:
                client.cancel(list(live.values()), force=True)


def _lost(job, exc, attempts):
    """The record of a job whose task failed without a result (its worker died, an internal error)."""
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        times = "once" if attempts == 1 else f"{attempts} times"
        error = f"lost with its worker (killed, or out of memory) {times}"
    else:
        error = f"internal error: {type(exc).__name__}: {exc}"
    return dict(base_record(job), status="failed", exit_code=None, error=error, seconds=0.0)
