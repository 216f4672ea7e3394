"""Options shared by several commands."""

import os

import click

INPUT = click.argument("input_path", metavar="INPUT", type=click.Path(dir_okay=False))


def output_option(exts):
    """``-o/--output`` with the allowed extensions checked before any work starts."""

    def check(ctx, param, value):
        ext = os.path.splitext(value)[1].lower()
        if ext not in exts:
            raise click.BadParameter(f"{value!r}: unsupported extension {ext or '(none)'!r}; use {', '.join(exts)}")
        if os.path.isdir(value):
            raise click.BadParameter(f"{value!r} is a directory")
        folder = os.path.dirname(os.path.abspath(value))
        if not os.path.isdir(folder):
            raise click.BadParameter(f"{value!r}: folder {folder!r} does not exist")
        return value

    return click.option("-o", "--output", required=True, callback=check, metavar="OUT",
                        help=f"Output file ({', '.join(exts)}), written atomically.")


def report_option():
    return click.option("--report", type=click.Path(dir_okay=False), default=None, metavar="JSON",
                        help="Also write a JSON report (repairs, topology, metrics, timings).")


class FaceProgress:
    """A progress line on stderr for work counted in faces, shown only on a terminal.

    A context manager yielding a callback ``progress(done)``, or None when stderr is not a
    terminal or the command runs with ``-q``: silence in pipelines and logs.
    """

    def __init__(self, ctx, label):
        import sys

        root = ctx.find_root().obj or {}
        self.enabled = sys.stderr.isatty() and root.get("verbose", 0) >= 0
        self.label = label
        self.shown = False
        self.last = 0.0

    def __enter__(self):
        return self.update if self.enabled else None

    def update(self, done):
        import time

        now = time.monotonic()
        if now - self.last >= 0.1:  # at most ten redraws a second
            click.echo(f"\r{self.label}: {int(done):,} faces in accepted charts", err=True, nl=False)
            self.shown, self.last = True, now

    def __exit__(self, *exc):
        if self.shown:
            click.echo("", err=True)
        return False
