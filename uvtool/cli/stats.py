"""`uvtool stats`."""

import json

import click

from .options import INPUT


@click.command()
@INPUT
@click.option("--resolution", type=click.IntRange(64, 16384), default=2048, show_default=True,
              help="Pixel grid of the overlap and utilization measures.")
@click.option("--padding", type=click.IntRange(0, 64), default=4, show_default=True,
              help="Charts closer than this many pixels count as overlapping.")
def stats(input_path, resolution, padding):
    """Print the metrics of a mesh's UVs as JSON (any mesh file with texture coordinates):
    distortion, charts, flips, mirrored charts, seams, pixel overlaps, utilization."""
    from ..unwrap import stats_file

    click.echo(json.dumps(stats_file(input_path, resolution, padding), indent=2, sort_keys=True))
