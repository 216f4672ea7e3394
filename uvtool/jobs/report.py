"""What every job's report shares: the header, stage timings, JSON-ready values, writing it.

A report is a plain dict, written with sorted keys (`uvtool.io.write_json`) so that reruns
give identical bytes except for the timings.
"""

import functools
import time

import numpy as np

from .. import __version__
from ..errors import InputError
from ..io import check_output_path, write_json
from ..io.atomic import output_transaction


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


#: set by `uvtool batch` for a job it runs on local copies of URLs: JSON {local path: URL}, so
#: that outputs name their sources as given (the same bytes wherever the copies were made)
SOURCE_NAMES_ENV = "UVTOOL_SOURCE_NAMES"


def file_header(command, **sources):
    """The comment block written at the top of text outputs: ``uvtool VERSION COMMAND`` and
    one ``key: value`` line per source."""
    import json
    import os

    names = json.loads(os.environ.get(SOURCE_NAMES_ENV) or "{}")
    return "\n".join([f"uvtool {__version__} {command}"] +
                     [f"{k}: {names.get(str(v), v)}" for k, v in sources.items()])


def check_outputs(*paths, inputs=()):
    """Raise InputError before any work if an output path cannot be written, names the same
    file as another output or as an input (None: not asked for)."""
    import os

    seen = {os.path.realpath(p): p for p in inputs if p}
    for p in paths:
        if p is None or p == "":
            continue
        check_output_path(p)
        real = os.path.realpath(p)
        if real in seen:
            raise InputError(f"is also {'an input' if seen[real] in inputs else 'another output'} "
                             f"({seen[real]}): refusing to overwrite it", p)
        seen[real] = p


def transactional(job):
    """Run a job function inside `uvtool.io.atomic.output_transaction`: every file it writes
    appears when it returns, or none does when it fails."""
    @functools.wraps(job)
    def run(*args, **kwargs):
        with output_transaction():
            return job(*args, **kwargs)
    return run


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
