"""`uvtool compare`."""

import click

from .options import INPUT, JSON, PADDING, REPORT, RESOLUTION, print_json, verbosity


@click.command()
@INPUT
@RESOLUTION
@PADDING
@click.option("--atlas", is_flag=True, help="Make an atlas with uvtool even for a single disk.")
@click.option("--xatlas-timeout", type=click.FloatRange(0, min_open=True), default=600, show_default=True,
              help="Seconds before the xatlas subprocess is stopped.")
@REPORT
@click.option("--markdown", "md_path", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Also write the table as Markdown.")
@JSON
@verbosity
def compare(input_path, resolution, padding, atlas, xatlas_timeout, report, md_path, as_json):
    """Unwrap INPUT with uvtool and with xatlas; print time, charts, flips, overlaps,
    mirrored charts, stretch, distortion, utilization and seam length side by side.

    xatlas runs in a subprocess: a crash or timeout is reported in its row.
    Exit code 0 when uvtool succeeded (whatever xatlas did); nothing is written when it failed.
    """
    from ..errors import InputError
    from ..jobs.compare import compare_file, format_text

    res = compare_file(input_path, resolution=resolution, padding=padding, atlas=atlas,
                       xatlas_timeout=xatlas_timeout, report=report, markdown=md_path)
    click.echo(format_text([res]), err=as_json)
    if res["rows"][0]["error"]:
        raise InputError(res["rows"][0]["error"], input_path)
    print_json(res, as_json)
