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
