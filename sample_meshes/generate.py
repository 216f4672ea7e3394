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
}


def main(check_only=False):
    for name, make in MESHES.items():
        path = os.path.join(HERE, name)
        if check_only and os.path.exists(path):
            continue
        V, F = make()
        write_obj(path, V, F, header=f"uvtool sample mesh {name} (sample_meshes/generate.py)")
        print(f"wrote {path}: {len(V)} vertices, {len(F)} faces")


if __name__ == "__main__":
    main("--check" in sys.argv)
