"""Options shared by several commands, each declared once, and the verbosity flags every
command accepts after its name too."""

import logging
import os
import sys

import click

INPUT = click.argument("input_path", metavar="INPUT", type=click.Path(dir_okay=False))


def _formats(kind):
    from ..io.formats import IMAGE_FORMATS, MESH_WRITERS

    return list(MESH_WRITERS) if kind == "mesh" else list(IMAGE_FORMATS)


def output_option(kind="mesh"):
    """``-o/--output`` of a mesh or image file, its extension (from the IO format table) and
    folder checked before any work starts."""
    exts = _formats(kind)

    def check(ctx, param, value):
        ext = os.path.splitext(value)[1].lower()
        if ext not in exts:
            raise click.BadParameter(f"{value!r}: unsupported extension {ext or '(none)'!r}; use {', '.join(exts)}")
        if os.path.isdir(value):
            raise click.BadParameter(f"{value!r} is a directory")
        folder = os.path.dirname(os.path.abspath(value))
        if not os.path.isdir(folder):
            raise click.BadParameter(f"{value!r}: folder {folder!r} does not exist")
        return value

    return click.option("-o", "--output", required=True, callback=check, metavar="OUT",
                        help=f"Output file ({', '.join(exts)}), written atomically.")


RESOLUTION = click.option("--resolution", type=click.IntRange(64, 16384), default=2048, show_default=True,
                          help="Texture size in pixels (square): for an atlas the grid of the padding, of the "
                               "pixel-level overlap check and of utilization; for bake the maps' size "
                               "(512-8192 typical).")
PADDING = click.option("--padding", type=click.IntRange(0, 64), default=4, show_default=True,
                       help="Pixels kept free between charts; charts closer than this count as overlapping.")
REPORT = click.option("--report", type=click.Path(dir_okay=False), default=None, metavar="JSON",
                      help="Also write the report as a JSON file.")
JSON = click.option("--json", "as_json", is_flag=True, help="Print the report as JSON on stdout.")


def method_option(registry, help_text, short="-m"):
    """``-m/--method`` whose choices and default are the registry's (`uvtool.registry.Registry`)."""
    return click.option(short, "--method", type=click.Choice(list(registry)), default=registry.default,
                        show_default=True, help=help_text)


def given(**options):
    """The options the user gave (not None), as a dict: the method checks them against its
    declared options."""
    return {k: v for k, v in options.items() if v is not None}


def print_json(rep, as_json):
    """The report on stdout when ``--json`` is given."""
    if as_json:
        import json

        click.echo(json.dumps(rep, indent=2, sort_keys=True))


def set_verbosity(ctx, delta):
    """Add `delta` to the verbosity of the whole run and set the log level from it."""
    root = ctx.find_root()
    root.obj = root.obj or {}
    root.obj["verbose"] = root.obj.get("verbose", 0) + delta
    level = logging.WARNING - 10 * root.obj["verbose"]
    logging.getLogger().setLevel(max(logging.DEBUG, min(level, logging.CRITICAL)))


def _count(delta):
    def callback(ctx, param, value):
        if value:
            set_verbosity(ctx, delta * value)
    return callback


def verbosity(f):
    """``-v``/``-q`` after the subcommand's name, as before it (``uvtool unwrap -q ...``)."""
    f = click.option("-q", "--quiet", count=True, expose_value=False, callback=_count(-1),
                     help="Less log output on stderr (repeatable).")(f)
    return click.option("-v", "--verbose", count=True, expose_value=False, callback=_count(1),
                        help="More log output on stderr (repeatable).")(f)


class FaceProgress:
    """A progress line on stderr for work counted in faces, shown only on a terminal.

    A context manager yielding a callback ``progress(done)``, or None when stderr is not a
    terminal or the command runs with ``-q``: silence in pipelines and logs.
    """

    def __init__(self, ctx, label):
        root = ctx.find_root().obj or {}
        self.enabled = sys.stderr.isatty() and root.get("verbose", 0) >= 0
        self.label = label
        self.shown = False
        self.last = 0.0

    def __enter__(self):
        return self.update if self.enabled else None

    def update(self, done):
        import time

        now = time.monotonic()
        if now - self.last >= 0.1:  # at most ten redraws a second
            click.echo(f"\r{self.label}: {int(done):,} faces in accepted charts", err=True, nl=False)
            self.shown, self.last = True, now

    def __exit__(self, *exc):
        if self.shown:
            click.echo("", err=True)
        return False
