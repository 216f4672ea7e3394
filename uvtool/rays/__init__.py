"""Ray casting against triangle meshes: Embree (through embreex) or a numpy BVH.

`cast` is the one entry point; the backends are a `uvtool.registry.Registry`
(`uvtool.rays.registry.RAY_BACKENDS`) so that `--rays` offers them.
"""
