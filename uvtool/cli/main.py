"""Entry point: the `uvtool` group, verbosity, and turning errors into exit codes."""

import logging
import sys

import click

from .. import __version__

log = logging.getLogger("uvtool")

#: subcommand name -> "module:function" (imported lazily so --help stays instant)
COMMANDS = {
    "unwrap": "uvtool.cli.unwrap:unwrap",
    "stats": "uvtool.cli.stats:stats",
    "compare": "uvtool.cli.compare:compare",
    "checker-render": "uvtool.cli.render:checker_render",
    "checker-texture": "uvtool.cli.render:checker_texture",
    "layout": "uvtool.cli.render:layout",
    "morph": "uvtool.cli.morph:morph",
    "deform": "uvtool.cli.deform:deform",
    "batch": "uvtool.cli.batch:batch",
}


class LazyGroup(click.Group):
    """A group whose subcommands are imported only when used."""

    def list_commands(self, ctx):
        return sorted(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        import importlib

        mod, func = COMMANDS[name].split(":")
        return getattr(importlib.import_module(mod), func)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="uvtool")
@click.option("-v", "--verbose", count=True, help="More log output on stderr (repeatable).")
@click.option("-q", "--quiet", count=True, help="Less log output on stderr (repeatable).")
@click.pass_context
def cli(ctx, verbose, quiet):
    """UV unwrapping, shape interpolation and deformation of triangle meshes, with images.

    Exit codes: 0 success; 1 processing failed; 2 usage or input error
    (unreadable or invalid file, unsupported topology). Errors are one line on
    stderr; no output file is written on failure.
    """
    level = logging.WARNING - 10 * (verbose - quiet)
    logging.basicConfig(level=max(logging.DEBUG, min(level, logging.CRITICAL)),
                        format="uvtool: %(levelname)s: %(message)s", stream=sys.stderr)
    ctx.obj = {"verbose": verbose - quiet}


def main(argv=None):
    """Console entry point: run the CLI, mapping every failure to one stderr line and an exit code."""
    from ..errors import UvtoolError

    try:
        rv = cli.main(args=argv, prog_name="uvtool", standalone_mode=False)
        if isinstance(rv, int) and not isinstance(rv, bool):  # ctx.exit(code) in a command
            return _exit(rv)
    except click.exceptions.Exit as exc:
        return _exit(exc.exit_code)
    except click.UsageError as exc:  # one line, like every other error
        where = exc.ctx.command_path if exc.ctx else "uvtool"
        click.echo(f"uvtool: error: {exc.format_message()} (see '{where} --help')", err=True)
        return _exit(exc.exit_code)
    except click.ClickException as exc:
        click.echo(f"uvtool: error: {exc.format_message()}", err=True)
        return _exit(exc.exit_code)
    except click.exceptions.Abort:
        click.echo("uvtool: aborted", err=True)
        return _exit(1)
    except UvtoolError as exc:
        click.echo(f"uvtool: error: {exc}", err=True)
        return _exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("uvtool: interrupted", err=True)
        return _exit(130)
    except MemoryError:
        click.echo("uvtool: error: out of memory", err=True)
        return _exit(1)
    except Exception as exc:  # a bug: still one line, the traceback only with -v
        if log.isEnabledFor(logging.DEBUG):
            log.exception("internal error")
        first = str(exc).splitlines()[0] if str(exc) else ""
        click.echo(f"uvtool: internal error: {type(exc).__name__}: {first}", err=True)
        return _exit(1)
    return _exit(0)


def _exit(code):
    return 0 if code is None else int(code)


if __name__ == "__main__":
    sys.exit(main())
