"""`uvtool stats`."""

import json

import click

from .options import INPUT


@click.command()
@INPUT
def stats(input_path):
    """Print the distortion metrics of a mesh's UVs as JSON (any OBJ with vt)."""
    from ..unwrap import stats_file

    click.echo(json.dumps(stats_file(input_path), indent=2, sort_keys=True))
