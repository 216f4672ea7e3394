"""Baking: attributes of a detailed surface (HIGH) sampled into the texture atlas of another (LOW).

`texels` finds the surface point of LOW under every texel centre, `core.bake` casts a ray from it
to HIGH along LOW's normal and evaluates the requested maps (`maps.BAKE_MAPS`), `dilate` grows
every map outward from its charts into the gutters.
"""
