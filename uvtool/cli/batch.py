"""`uvtool batch`."""

import json
import logging
import sys

import click

from .commands import COMMANDS, load_command
from .options import verbosity

log = logging.getLogger("uvtool")

#: what batch can run: every command but itself
BATCH_COMMANDS = [c for c in COMMANDS if c != "batch"]


def _shape(command):
    """Whether a command takes an input file first, and whether it has ``--json``."""
    cmd = load_command(command)
    takes_input = bool(cmd.params) and isinstance(cmd.params[0], click.Argument)
    return takes_input, any("--json" in p.opts for p in cmd.params if isinstance(p, click.Option))


@click.command(context_settings={"ignore_unknown_options": True})
@click.argument("command", type=click.Choice(BATCH_COMMANDS))
@click.argument("extra", nargs=-1, type=click.UNPROCESSED, metavar="[-- ARGS...]")
@click.option("-g", "--glob", "patterns", multiple=True, metavar="PATTERN",
              help="Input files (repeatable; ** recurses). Each file is one job.")
@click.option("--manifest", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Jobs, one per line: 'INPUT [OUTPUT] [ARGS...]' or JSON {\"inputs\": [...], \"output\": ..., "
                   "\"args\": [...]}.")
@click.option("-o", "--output", default=None, metavar="TEMPLATE",
              help="Output path per input, e.g. 'out/{stem}-uv.obj' ({stem}, {name}, {dir}, {ext}, {index}).")
@click.option("-j", "--jobs", type=click.IntRange(1, 256), default=1, show_default=True,
              help="Jobs at a time, each in a process of its own (with --cluster, the workers' threads decide).")
@click.option("--timeout", type=click.FloatRange(0, min_open=True), default=None, metavar="SECONDS",
              help="Kill a job that runs longer (it counts as failed).")
@click.option("--report", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Per-job results as JSON lines (in input order) and a last summary line.")
@click.option("--force", is_flag=True, help="Run up-to-date jobs too.")
@click.option("--workers", type=click.IntRange(1, 256), default=None, metavar="N",
              help="Each job's own worker processes (UVTOOL_WORKERS). Default: the CPUs shared among "
                   "--jobs (1 to 4), 1 under make -j or on a cluster.")
@click.option("--cluster", default=None, metavar="SPEC",
              help="Run the jobs on Dask distributed, in warm workers: local:N (N worker processes here) or "
                   "tcp://HOST:PORT (a running scheduler). Needs uvtool[cluster]; see docs/batch.md.")
@click.option("--retries", type=click.IntRange(0, 100), default=0, show_default=True, metavar="K",
              help="With --cluster: run a job lost with its worker (killed, out of memory) up to K more times.")
@verbosity
@click.pass_context
def batch(ctx, command, extra, patterns, manifest, output, jobs, timeout, report, force, workers, cluster, retries):
    """Run COMMAND over many files: one isolated process per file, --jobs at a time.

    Arguments after -- go to every job (templates filled), e.g.

        uvtool batch unwrap -g 'meshes/*.obj' -o 'out/{stem}.obj' -j 2 -- --resolution 1024

    A job is skipped when its outputs all exist, are newer than its inputs and were made by
    the same command, arguments and uvtool version (a hidden .NAME.uvtool-stamp.json beside
    the first output). Paths may be fsspec URLs (file://, s3://, gs://).
    Exit code: 0 if every job succeeded or was skipped, 1 if any failed or timed out,
    2 for a usage error.
    """
    from ..jobs.batch import jobs_from_globs, jobs_from_manifest, run_batch, summary
    from ..io import write_lines

    extra = [a for a in extra if a != "--"] if extra[:1] == ("--",) else list(extra)
    if bool(patterns) == bool(manifest):
        raise click.UsageError("give --glob patterns or a --manifest (one of them)")
    if cluster:
        from ..jobs.cluster import check_spec

        check_spec(cluster)  # a bad spec, or no Dask, before any job is made
    elif retries:
        raise click.UsageError("--retries needs --cluster (a local job is never lost with its worker)")
    from ..jobs.report import check_outputs

    check_outputs(report, inputs=[manifest] if manifest else [])  # before any job runs
    takes_input, has_json = _shape(command)
    job_list = (jobs_from_globs(command, patterns, output, extra, prints_json=has_json) if patterns
                else jobs_from_manifest(command, manifest, extra, takes_input=takes_input, prints_json=has_json))
    bar = None
    quiet = (ctx.find_root().obj or {}).get("verbose", 0) < 0
    if sys.stderr.isatty() and not quiet:
        bar = click.progressbar(length=len(job_list), label=f"uvtool batch {command}", file=sys.stderr)
        bar.__enter__()

    def progress(rec):
        if bar is not None:
            bar.update(1)
        if rec["status"] in ("failed", "timeout"):
            status = f"failed ({rec['signal']})" if rec.get("signal") else rec["status"]
            log.warning("%s: %s: %s", " ".join(rec["inputs"]) or "(no input)", status, rec.get("error", ""))

    try:
        records = run_batch(job_list, workers=jobs, timeout=timeout, force=force, progress=progress, cluster=cluster,
                            retries=retries, job_workers=workers)
    finally:
        if bar is not None:
            bar.__exit__(None, None, None)
    summ = summary(records)
    if report:
        write_lines(report, [json.dumps(r, sort_keys=True) for r in records] +
                    [json.dumps({"summary": summ}, sort_keys=True)])
    click.echo(f"uvtool batch {command}: {summ['jobs']} jobs, {summ['ok']} ok, {summ['skipped']} skipped, "
               f"{summ['failed']} failed, {summ['timeout']} timed out", err=True)
    if summ["failed"] or summ["timeout"]:
        ctx.exit(1)
