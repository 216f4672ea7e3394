"""Shape interpolation between poses of one mesh: linear, Poisson (Xu et al. 2005), discrete shells.

`registry.MORPH_METHODS` lists the methods; `common` validates keys and computes blend weights
along paths; `job.morph_files` runs the file-level command.
"""
