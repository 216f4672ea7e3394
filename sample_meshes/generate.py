"""Generate the project's own sample meshes (procedural, so no licence questions).

    python sample_meshes/generate.py          # (re)write them
    python sample_meshes/generate.py --check  # write only the missing ones
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from uvtool import synthetic  # noqa: E402
from uvtool.io import write_obj  # noqa: E402

MESHES = {
    "bumpy-disk.obj": lambda: synthetic.bumpy_disk(rings=30),
    "planar-disk.obj": lambda: synthetic.planar_disk(rings=12),
    "cylinder-patch.obj": lambda: synthetic.cylinder_patch(40, 20),
    "cone-patch.obj": lambda: synthetic.cone_patch(40, 16),
    "torus.obj": lambda: synthetic.torus(48, 20, noise=0.01),  # closed, genus 1: atlas mode
    # two poses of one bar (same vertices and faces), for `uvtool morph`
    "bar-straight.obj": lambda: synthetic.bar(40, 4)[:2],
    "bar-bent.obj": lambda: _bent_bar(120),
    "bar-twisted.obj": lambda: _twisted_bar(270),
}


def _bent_bar(degrees):
    import numpy as np

    V, F, s = synthetic.bar(40, 4)
    return synthetic.bend_bar(V, s, np.radians(degrees)), F


def _twisted_bar(degrees):
    import numpy as np

    V, F, s = synthetic.bar(40, 4)
    return synthetic.twist_bar(V, s, np.radians(degrees)), F


#: handle files for `uvtool deform` on bar-straight.obj (JSON, see docs/deform.md)
HANDLES = {
    "bar-twist.json": {
        "fixed": [{"halfspace": {"point": [0.05, 0, 0], "normal": [-1, 0, 0]}}],
        "handles": [{"select": {"halfspace": {"point": [0.95, 0, 0], "normal": [1, 0, 0]}},
                     "transform": {"rotate": {"axis": [1, 0, 0], "angle": 180, "center": [0, 0, 0]}}}],
    },
}


def main(check_only=False):
    import json

    for name, doc in HANDLES.items():
        path = os.path.join(HERE, name)
        if not (check_only and os.path.exists(path)):
            with open(path, "w") as fh:
                json.dump(doc, fh, indent=1)
                fh.write("\n")
            print(f"wrote {path}")
    for name, make in MESHES.items():
        path = os.path.join(HERE, name)
        if check_only and os.path.exists(path):
            continue
        V, F = make()
        write_obj(path, V, F, header=f"uvtool sample mesh {name} (sample_meshes/generate.py)")
        print(f"wrote {path}: {len(V)} vertices, {len(F)} faces")


if __name__ == "__main__":
    main("--check" in sys.argv)
