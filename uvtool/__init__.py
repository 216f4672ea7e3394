"""uvtool: batch UV unwrapping, shape interpolation and deformation of triangle meshes."""

__version__ = "0.1.0"
