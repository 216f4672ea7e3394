"""Images of meshes and of their UVs: cameras, a z-buffer rasterizer, shading, colour maps, layouts.

`scene.render_mesh` renders a mesh with UVs (checkerboard or per-face metric, one view or a
grid); `layout.layout_image` draws the UV layout; `layout.checker_texture` the texture image.
Image files are written by `uvtool.io.image`.
"""
