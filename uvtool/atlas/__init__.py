"""Texture atlases: topology pre-processing, segmentation into charts, checks, packing."""
