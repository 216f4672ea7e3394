"""The CLI reference (docs/cli.md), generated from the click commands themselves.

    python -m uvtool.cli.reference > docs/cli.md

A test regenerates it and compares, so the page cannot drift from the code.
"""

import click

from .main import COMMANDS, cli


def _help(cmd, name, parent):
    ctx = click.Context(cmd, info_name=name, parent=parent, terminal_width=100, max_content_width=100,
                        **cmd.context_settings)
    return cmd.get_help(ctx)


def reference():
    """Markdown of `uvtool --help` and every subcommand's ``--help``."""
    root = click.Context(cli, info_name="uvtool", terminal_width=100, max_content_width=100, **cli.context_settings)
    parts = ["# CLI reference", "",
             "Generated from the commands' own help (`python -m uvtool.cli.reference > docs/cli.md`;",
             "`tests/test_docs.py` checks that this page is current).", "",
             "## uvtool", "", "```text", cli.get_help(root), "```", ""]
    for name in sorted(COMMANDS):
        cmd = cli.get_command(root, name)
        parts += [f"## uvtool {name}", "", "```text", _help(cmd, name, root), "```", ""]
    return "\n".join(parts)


if __name__ == "__main__":
    print(reference(), end="")
