"""Texture atlases: topology pre-processing, segmentation into charts, checks, packing.

The door the jobs use: `build_atlas` (segment, flatten, pack a mesh), `pack_single_chart`
(one disk's flattening placed like an atlas) and `single_chart_problem` (its checks).
"""

from .pipeline import (
    CHART_METHOD,
    CHART_OPTIONS,
    HARD_ANGLE,
    MAX_STRETCH,
    Atlas,
    build_atlas,
    pack_single_chart,
    single_chart_problem,
)

__all__ = ["CHART_METHOD", "CHART_OPTIONS", "HARD_ANGLE", "MAX_STRETCH", "Atlas", "build_atlas", "pack_single_chart",
           "single_chart_problem"]
