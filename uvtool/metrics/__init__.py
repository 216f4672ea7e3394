"""Distortion metrics of a UV map (from the per-face singular values of its Jacobian), of atlases
and of deformations; `registry.FACE_METRICS` lists the per-face ones."""
