"""`uvtool deform`."""

import logging

import click

from ..deform.registry import DEFORM_METHODS
from .options import INPUT, JSON, REPORT, given, method_option, output_option, print_json, verbosity

log = logging.getLogger("uvtool")


@click.command()
@INPUT
@output_option("mesh")
@click.option("--handles", required=True, type=click.Path(dir_okay=False), metavar="SPEC",
              help="A survey .sel (with its .def beside it) or a JSON/YAML file of fixed regions and handle "
                   "groups (selectors: ids, box, sphere, halfspace, nearest; transforms: translate, rotate, "
                   "scale, matrix). See docs/deform.md.")
@method_option(DEFORM_METHODS, DEFORM_METHODS.help() + ".")
@click.option("--steps", type=click.IntRange(1, 10000), default=1, show_default=True,
              help="Write K frames from rest to the full transform (OUT_0001.obj ...), reusing one "
                   "factorization; angles are split, so a 360-degree turn turns.")
@click.option("--weight", type=click.FloatRange(0, min_open=True), default=None,
              help="Soft constraints with this weight instead of hard ones.")
@click.option("--iterations", type=click.IntRange(1, 10000), default=None,
              help="arap/shells: iterations at most per substep.")
@click.option("--smoothness", type=click.FloatRange(0), default=None, metavar="ALPHA",
              help="arap/shells: weight of the rotation-smoothness (bending) term of SR-ARAP (Levi and "
                   "Gotsman 2014), relative to the surface area; 0 = plain ARAP, which creases under "
                   "large bends. [default: 1e-3]")
@REPORT
@JSON
@verbosity
def deform(input_path, output, handles, method, steps, weight, iterations, smoothness, report, as_json):
    """Deform a mesh by moving handle vertices, keeping fixed ones in place.

    The output keeps the input's vertex order, faces and UVs."""
    from ..jobs.deform import deform_file

    rep = deform_file(input_path, output, handles, method=method, steps=steps, weight=weight, report=report,
                      options=given(iterations=iterations, smoothness=smoothness))
    m = rep["metrics"]
    log.info("%s -> %s: %s, handle residual %.1e, edge length change mean %.4f p99 %.4f, dihedral change "
             "mean %.2f p99 %.2f deg, %.2f s", input_path, output, method, rep["handle_residual"],
             m["edge_length_change_mean"], m["edge_length_change_p99"], m["dihedral_change_mean_deg"],
             m["dihedral_change_p99_deg"], rep["timings"]["total"])
    print_json(rep, as_json)
