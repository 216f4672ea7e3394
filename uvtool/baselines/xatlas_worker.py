"""Child process that runs xatlas once: ``python -m uvtool.baselines.xatlas_worker < IN.npz > OUT.npz``.

Kept apart from the caller because xatlas can crash the interpreter
(segmentation fault) on valid meshes; see :func:`uvtool.baselines.xatlas.run_xatlas`.
Imports only numpy and xatlas, so that start-up is quick.

The arrays travel through the pipes, not files, so that a killed run leaves nothing
behind; the worker dies with its caller (`uvtool.processes.die_with_parent`). IN.npz (on
stdin) holds ``V`` (n, 3) and ``F`` (m, 3); OUT.npz (on stdout) receives the raw xatlas
output (``vmapping``, ``indices``, ``uvs`` normalized by the atlas size,
``atlas_index`` and ``chart_index`` per output vertex with -1 for none) and
the scalars ``chart_count``, ``atlas_count``, ``width``, ``height``,
``texels_per_unit``, ``utilization`` (per atlas page) and ``seconds``.

The environment variable ``UVTOOL_XATLAS_WORKER_FAULT`` (``segv`` or ``hang``)
makes the worker crash or hang on purpose; it exists for the tests of the
caller's error paths.
"""

import argparse
import os
import signal
import sys
import time

import numpy as np

FAULT_ENV = "UVTOOL_XATLAS_WORKER_FAULT"
#: the caller's pid, so that a caller killed before the worker started is noticed too
PARENT_ENV = "UVTOOL_XATLAS_PARENT"
#: exit status when xatlas.AddMesh rejects the mesh
EXIT_REJECTED = 3


def _fault():
    fault = os.environ.get(FAULT_ENV, "")
    if fault == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
    elif fault == "hang":
        while True:
            time.sleep(60)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m uvtool.baselines.xatlas_worker")
    ap.add_argument("--resolution", type=int, default=2048)
    ap.add_argument("--padding", type=int, default=4)
    args = ap.parse_args(argv)
    # never outlive the caller (a spinning xatlas would burn a core for nothing)
    from uvtool.processes import die_with_parent

    die_with_parent(int(os.environ.get(PARENT_ENV) or os.getppid()))

    # the result goes to the original stdout; anything xatlas prints goes to stderr
    result = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    import io

    import xatlas

    with np.load(io.BytesIO(sys.stdin.buffer.read())) as z:
        V = np.ascontiguousarray(z["V"], dtype=np.float32)
        F = np.ascontiguousarray(z["F"], dtype=np.uint32)
    _fault()
    atlas = xatlas.Atlas()
    try:
        atlas.add_mesh(V, F)
    except RuntimeError as exc:  # xatlas rejected the mesh: an input problem
        print(exc, file=sys.stderr)
        return EXIT_REJECTED
    # xatlas defaults except the two packing options we expose
    pack = xatlas.PackOptions()
    pack.resolution = args.resolution
    pack.padding = args.padding
    t0 = time.perf_counter()
    atlas.generate(xatlas.ChartOptions(), pack)
    seconds = time.perf_counter() - t0
    vmapping, indices, uvs = atlas.get_mesh(0)
    atlas_index, chart_index = atlas.get_mesh_vertex_assignment(0)
    pages = int(atlas.atlas_count)
    buf = io.BytesIO()
    np.savez(
        buf,
        vmapping=vmapping, indices=indices, uvs=uvs,
        # xatlas marks "no atlas / no chart" with uint32(-1); store -1
        atlas_index=np.where(atlas_index == 0xFFFFFFFF, -1, atlas_index.astype(np.int64)),
        chart_index=np.where(chart_index == 0xFFFFFFFF, -1, chart_index.astype(np.int64)),
        chart_count=int(atlas.chart_count), atlas_count=pages,
        width=int(atlas.width), height=int(atlas.height),
        texels_per_unit=float(atlas.texels_per_unit),
        utilization=np.array([atlas.get_utilization(i) for i in range(pages)], dtype=np.float64),
        seconds=seconds,
    )
    result.write(buf.getbuffer())
    result.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
