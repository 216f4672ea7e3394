"""`compare`: uvtool and xatlas on the same input, same resolution and padding, same metrics.

Both run through `unwrap_file` (xatlas in a subprocess, so its crashes become
a row with an error instead of killing the comparison); outputs go to a
temporary folder that is removed afterwards.
"""

import os
import tempfile
import time

from ..errors import UvtoolError
from ..io import write_text
from .report import Clock, check_outputs, finish, header, transactional

#: Columns of the table: (key, header, format).
COLUMNS = [
    ("time_s", "time s", "{:.2f}"),
    ("charts", "charts", "{:d}"),
    ("flipped", "flipped", "{:d}"),
    ("overlapping_pixels", "overlap px", "{:d}"),
    ("mirrored_charts", "mirrored", "{:d}"),
    ("degenerate_uv", "collapsed", "{:d}"),
    ("stretch_l2", "L2", "{:.3f}"),
    ("stretch_linf", "Linf", "{:.2f}"),
    ("area_distortion_mean", "area", "{:.3f}"),
    ("conformal_mean", "conformal", "{:.3f}"),
    ("utilization", "util", "{:.3f}"),
    ("seam_length_relative", "seam", "{:.2f}"),
]

_COMPUTE_STAGES = ("repair", "parameterize", "segment", "pack")


def _row(tool, rep=None, error=None, wall=None):
    row = {"tool": tool, "error": error, "wall_s": wall}
    if rep is None:
        row.update({k: None for k, _, _ in COLUMNS})
        return row
    m = rep["metrics"]
    if rep["mode"] == "xatlas":
        t = rep["method_info"].get("seconds")
    else:
        t = sum(v for k, v in rep["timings"].items() if k in _COMPUTE_STAGES)
    row.update({k: m.get(k) for k, _, _ in COLUMNS})
    # xatlas: its own chart count (faces it left out, collapsed onto a point, are no charts)
    charts = rep["method_info"].get("chart_count", rep["charts"]) if rep["mode"] == "xatlas" else rep["charts"]
    row.update(time_s=t, charts=charts, utilization=rep["utilization"], mode=rep["mode"], method=rep["method"])
    return row


@transactional
def compare_file(inp, resolution=2048, padding=4, atlas=False, method=None, xatlas_timeout=600,
                 max_stretch=None, report=None, markdown=None):
    """Run uvtool and xatlas on one mesh file; returns ``{"input", "rows": [uvtool, xatlas], ...}``.

    ``time_s`` is the computation alone: uvtool's repair, segmentation and
    packing stages; xatlas's own call (timed inside its worker). Reading,
    measuring and writing are the same code for both and are left out.
    An error of one tool (bad input, crash, timeout) fills its row's ``error``. `report` and
    `markdown` are paths of the JSON result and of the table as Markdown, written only when
    uvtool's own run succeeded.
    """
    from .unwrap import unwrap_file

    check_outputs(report, markdown, inputs=(inp,))
    clock = Clock()
    rows = []
    with tempfile.TemporaryDirectory(prefix="uvtool-compare-") as tmp:
        for tool in ("uvtool", "xatlas"):
            out = os.path.join(tmp, tool + ".obj")
            t0 = time.perf_counter()
            try:
                if tool == "uvtool":
                    rep = unwrap_file(inp, out, method=method, atlas=atlas, resolution=resolution,
                                      padding=padding, max_stretch=max_stretch)
                else:
                    rep = unwrap_file(inp, out, method="xatlas", resolution=resolution, padding=padding,
                                      xatlas_timeout=xatlas_timeout)
                rows.append(_row(tool, rep, wall=time.perf_counter() - t0))
            except UvtoolError as exc:
                rows.append(_row(tool, error=exc.message, wall=time.perf_counter() - t0))
    res = header("compare", input=str(inp), resolution=resolution, padding=padding, rows=rows)
    if rows[0]["error"]:
        return finish(res, clock)
    if markdown:
        write_text(markdown, format_markdown([res]))
    return finish(res, clock, report)


def _fmt(v, fmt):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v)
    try:
        return fmt.format(v)
    except (ValueError, TypeError):
        return str(v)


def table_rows(results):
    """Header and text cells for a list of compare_file results."""
    head = ["mesh", "tool"] + [h for _, h, _ in COLUMNS]
    body = []
    for res in results:
        name = os.path.basename(res["input"])
        for row in res["rows"]:
            if row["error"]:
                cells = [name, row["tool"], "error: " + row["error"]] + [""] * (len(COLUMNS) - 1)
            else:
                cells = [name, row["tool"]] + [_fmt(row[k], f) for k, _, f in COLUMNS]
            body.append(cells)
    return head, body


def format_text(results):
    head, body = table_rows(results)
    widths = [max(len(r[i]) for r in [head] + [b for b in body if not b[2].startswith("error")] or [head])
              for i in range(len(head))]
    lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    for b in body:
        if b[2].startswith("error"):
            lines.append("  ".join([b[0].rjust(widths[0]), b[1].rjust(widths[1]), b[2]]))
        else:
            lines.append("  ".join(c.rjust(w) for c, w in zip(b, widths)))
    return "\n".join(lines)


def format_markdown(results):
    head, body = table_rows(results)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(c.replace("|", "/") for c in b) + " |" for b in body]
    return "\n".join(lines) + "\n"
