"""The `stats` job: the metrics of the UVs stored in a mesh file."""

from ..errors import InputError
from ..io import read_mesh
from ..metrics.atlas import atlas_measures
from .report import Clock, check_outputs, finish, header, transactional


@transactional
def stats_file(path, resolution=2048, padding=4, report=None):
    """Metrics of the UVs stored in a mesh file (the unwrap report's keys), as a dict.

    Parameters
    ----------
    path : path
        Any mesh file with texture coordinates.
    resolution, padding : int
        Pixel grid and padding of the overlap and utilization measures.
    report : path, optional
        Also write the dict as JSON.
    """
    clock = Clock()
    check_outputs(report, inputs=(path,))
    mesh = read_mesh(path, with_uv=True)
    if mesh.UV is None:
        raise InputError("no texture coordinates (vt) in file", path)
    metrics, pixel, _ = atlas_measures(mesh.V, mesh.F, mesh.UV, mesh.FUV, resolution, padding)
    metrics.update(overlapping_pixels=pixel["overlapping_pixels"], utilization=pixel["utilization"])
    rep = header("stats", input=str(path), faces=int(len(mesh.F)), uv_vertices=int(len(mesh.UV)),
                 resolution=resolution, padding=padding, metrics=metrics)
    return finish(rep, clock, report)
