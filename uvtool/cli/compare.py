"""`uvtool compare`."""

import json

import click

from .options import INPUT


@click.command()
@INPUT
@click.option("--resolution", type=click.IntRange(64, 16384), default=2048, show_default=True)
@click.option("--padding", type=click.IntRange(0, 64), default=4, show_default=True)
@click.option("--atlas", is_flag=True, help="Make an atlas with uvtool even for a single disk.")
@click.option("--xatlas-timeout", type=click.FloatRange(0, min_open=True), default=600, show_default=True,
              help="Seconds before the xatlas subprocess is stopped.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Write the results as JSON.")
@click.option("--markdown", "md_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Write the table as Markdown.")
def compare(input_path, resolution, padding, atlas, xatlas_timeout, json_path, md_path):
    """Unwrap INPUT with uvtool and with xatlas; print time, charts, flips, overlaps,
    mirrored charts, stretch, distortion, utilization and seam length side by side.

    xatlas runs in a subprocess: a crash or timeout is reported in its row.
    Exit code 0 when uvtool succeeded (whatever xatlas did).
    """
    from ..compare import compare_file, format_markdown, format_text
    from ..errors import InputError
    from ..io import atomic_write, check_output_path

    for p in (json_path, md_path):
        if p:
            check_output_path(p)
    res = compare_file(input_path, resolution=resolution, padding=padding, atlas=atlas,
                       xatlas_timeout=xatlas_timeout)
    click.echo(format_text([res]))
    ours = res["rows"][0]
    if ours["error"]:  # nothing written when uvtool itself failed
        raise InputError(ours["error"], input_path)
    if json_path:
        with atomic_write(json_path) as fh:
            json.dump(res, fh, indent=2, sort_keys=True)
            fh.write("\n")
    if md_path:
        with atomic_write(md_path) as fh:
            fh.write(format_markdown([res]))
