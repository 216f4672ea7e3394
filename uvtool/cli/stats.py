"""`uvtool stats`."""

import json

import click

from .options import INPUT, PADDING, REPORT, RESOLUTION, verbosity


@click.command()
@INPUT
@RESOLUTION
@PADDING
@REPORT
@verbosity
def stats(input_path, resolution, padding, report):
    """Print the metrics of a mesh's UVs as JSON (any mesh file with texture coordinates):
    distortion, charts, flips, mirrored charts, seams, pixel overlaps, utilization."""
    from ..jobs.stats import stats_file

    click.echo(json.dumps(stats_file(input_path, resolution, padding, report=report), indent=2, sort_keys=True))
