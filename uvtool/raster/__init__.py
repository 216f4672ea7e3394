"""Rasterization shared by the atlas checks and the renderer: conservative and pixel-centre
coverage of UV triangles (`coverage`) and the vectorized z-buffer (`zbuffer`), both on
scanline spans (`spans`)."""
