"""`uvtool unwrap`."""

import json
import logging

import click

from ..param.registry import METHODS
from .options import INPUT, output_option, report_option

log = logging.getLogger("uvtool")


def _method_names():
    return sorted(METHODS)


@click.command()
@INPUT
@output_option([".obj", ".ply"])
@click.option("-m", "--method", type=click.Choice(_method_names()), default="slim", show_default=True,
              help="Flattening method (see docs/methods.md).")
@click.option("--boundary", type=click.Choice(["circle", "square"]), default="circle", show_default=True,
              help="Convex boundary shape for fixed-boundary methods (tutte, harmonic, mean-value).")
@click.option("--iterations", type=click.IntRange(1, 10000), default=None,
              help="Maximum iterations of iterative methods (arap, slim, scp).")
@report_option()
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON on stdout.")
def unwrap(input_path, output, method, boundary, iterations, report, as_json):
    """Flatten a mesh with one boundary loop into [0,1]^2.

    The output keeps the input's vertices exactly (order, count, values); UVs
    are written as vt with f v/vt (OBJ) or texture coordinates (PLY).
    """
    import os

    from ..unwrap import unwrap_file

    if report and os.path.abspath(report) == os.path.abspath(output):
        raise click.UsageError("--report must not be the output mesh")

    rep = unwrap_file(input_path, output, method=method, boundary=boundary, iterations=iterations, report=report)
    for r in rep["repairs"]:
        log.warning("%s: repaired: %s (%d)", input_path, r["detail"], r["count"])
    m = rep["metrics"]
    log.info("%s -> %s: %s, %d faces, L2 stretch %s, flipped %d, %.3f s", input_path, output, method,
             m["faces"], m["stretch_l2"], m["flipped"], rep["timings"]["total"])
    if as_json:
        click.echo(json.dumps(rep, indent=2, sort_keys=True))
