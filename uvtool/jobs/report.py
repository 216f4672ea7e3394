"""What every job's report shares: the header, stage timings, JSON-ready values, writing it.

A report is a plain dict, written with sorted keys (`uvtool.io.write_json`) so that reruns
give identical bytes except for the timings.
"""

import time

import numpy as np

from .. import __version__
from ..io import check_output_path, write_json


class Clock:
    """Wall-clock seconds of a job's stages, in the order they ran.

    ``lap(name)`` closes the stage running since the previous lap (or the start);
    ``timings()`` is the dict of stages plus ``total`` (seconds since the start).
    """

    def __init__(self):
        self.start = self.t = time.perf_counter()
        self.stages = {}

    def lap(self, name):
        now = time.perf_counter()
        self.stages[name] = round(now - self.t, 6)
        self.t = now

    def timings(self):
        return dict(self.stages, total=round(time.perf_counter() - self.start, 6))


def header(command, **fields):
    """The first keys of every report: uvtool's version, the command, then `fields`."""
    return {"uvtool_version": __version__, "command": command, **fields}


def file_header(command, **sources):
    """The comment block written at the top of text outputs: ``uvtool VERSION COMMAND`` and
    one ``key: value`` line per source."""
    return "\n".join([f"uvtool {__version__} {command}"] + [f"{k}: {v}" for k, v in sources.items()])


def check_outputs(*paths):
    """Raise InputError before any work if an output path cannot be written (None: not asked for)."""
    for p in paths:
        if p is not None and p != "":
            check_output_path(p)


def finish(report, clock, path=None):
    """Add the clock's timings to `report`, write it to `path` (if given) and return it."""
    report["timings"] = clock.timings()
    if path:
        write_json(path, report)
    return report


def jsonable(obj):
    """`obj` with numpy scalars and arrays as Python numbers and lists, non-finite floats as None."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
