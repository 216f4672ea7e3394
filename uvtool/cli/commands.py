"""The table of subcommands: name -> ``"module:function"`` of its click command, imported only
when used (so that ``uvtool --help`` stays instant). `main`, `batch` and the CLI reference
read it."""

COMMANDS = {
    "unwrap": "uvtool.cli.unwrap:unwrap",
    "stats": "uvtool.cli.stats:stats",
    "compare": "uvtool.cli.compare:compare",
    "checker-render": "uvtool.cli.render:checker_render",
    "checker-texture": "uvtool.cli.render:checker_texture",
    "layout": "uvtool.cli.render:layout",
    "morph": "uvtool.cli.morph:morph",
    "deform": "uvtool.cli.deform:deform",
    "transfer": "uvtool.cli.transfer:transfer",
    "bake": "uvtool.cli.bake:bake",
    "geometry-image": "uvtool.cli.geometry_image:geometry_image",
    "batch": "uvtool.cli.batch:batch",
}


def load_command(name):
    """The click command of a subcommand name, or None."""
    import importlib

    if name not in COMMANDS:
        return None
    mod, func = COMMANDS[name].split(":")
    return getattr(importlib.import_module(mod), func)
