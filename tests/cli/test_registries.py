"""Every CLI choice list, default and method help comes from its registry, and an option a
method does not declare is refused with a clear error (no file written)."""

import click
import pytest
from conftest import run

from uvtool.cli.commands import COMMANDS, load_command
from uvtool.deform.registry import DEFORM_METHODS
from uvtool.errors import InputError
from uvtool.io.formats import IMAGE_FORMATS, MESH_WRITERS
from uvtool.metrics.registry import FACE_METRICS
from uvtool.morph.registry import MORPH_METHODS
from uvtool.param.registry import METHODS
from uvtool.registry import Registry, UnknownName


def option(command, name):
    cmd = load_command(command)
    return next(p for p in cmd.params if name in getattr(p, "opts", ()))


@pytest.mark.parametrize("command, name, registry, extra", [
    ("unwrap", "--method", METHODS, ["xatlas"]),
    ("morph", "--method", MORPH_METHODS, []),
    ("deform", "--method", DEFORM_METHODS, []),
    ("checker-render", "--color-by", FACE_METRICS, []),
    ("layout", "--color-by", FACE_METRICS, []),
])
def test_choices_are_the_registry(command, name, registry, extra):
    opt = option(command, name)
    assert list(opt.type.choices) == list(registry) + extra
    if command in ("morph", "deform", "layout"):
        assert opt.default == registry.default


@pytest.mark.parametrize("command, kind", [("unwrap", MESH_WRITERS), ("deform", MESH_WRITERS),
                                           ("checker-render", IMAGE_FORMATS), ("layout", IMAGE_FORMATS),
                                           ("checker-texture", IMAGE_FORMATS)])
def test_output_extensions_are_the_format_table(command, kind):
    help_text = option(command, "--output").help
    for ext in kind:
        assert ext in help_text


def test_batch_runs_every_command_but_itself():
    opt = load_command("batch").params[0]
    assert list(opt.type.choices) == [c for c in COMMANDS if c != "batch"]


def test_shared_options_are_declared_once():
    # the same help in every command that has it (batch's --report is its JSON-lines log)
    for name in ("--resolution", "--padding", "--report", "--json"):
        seen = [(c, option(c, name)) for c in COMMANDS if c != "batch" and any(name in getattr(p, "opts", ())
                                                               for p in load_command(c).params)]
        assert len(seen) >= 2, name
        helps = {o.help for _, o in seen}
        assert len(helps) == 1, (name, helps)


def test_registry_refuses_undeclared_options_and_unknown_names():
    assert METHODS.default == "slim" and "boundary" in METHODS["harmonic"].options
    with pytest.raises(InputError, match="'lscm' does not take iterations"):
        METHODS.check_options("lscm", {"iterations": 3})
    METHODS.check_options("slim", {"iterations": 3})
    with pytest.raises(UnknownName, match="unknown morph method 'nope'; use one of linear, poisson, shells"):
        MORPH_METHODS["nope"]
    assert isinstance(UnknownName("x"), KeyError)  # mapping code (`.get`) still works
    assert MORPH_METHODS.get("nope") is None
    with pytest.raises(ValueError):
        Registry("x", [METHODS["lscm"], METHODS["lscm"]])


def test_every_entry_loads_its_target():
    for reg in (METHODS, MORPH_METHODS, DEFORM_METHODS, FACE_METRICS, MESH_WRITERS):
        for name, entry in reg.items():
            assert callable(entry.load()) or hasattr(entry.load(), "compute"), name


@pytest.mark.parametrize("args, message", [
    (["unwrap", "{disk}", "-o", "{out}.obj", "-m", "lscm", "--iterations", "5"], "does not take iterations"),
    (["unwrap", "{disk}", "-o", "{out}.obj", "-m", "slim", "--boundary", "square"], "does not take boundary"),
    (["unwrap", "{disk}", "-o", "{out}.obj", "-m", "xatlas", "--iterations", "5"], "xatlas does not take"),
    (["morph", "{disk}", "{disk}", "-o", "{out}", "-m", "poisson", "--iterations", "3"], "does not take iterations"),
    (["morph", "{disk}", "{disk}", "-o", "{out}", "-m", "linear", "--shell-lambda", "2"], "does not take lam"),
    (["deform", "{bar}", "-o", "{out}.obj", "--handles", "{handles}", "-m", "laplacian", "--smoothness", "0"],
     "does not take smoothness"),
])
def test_an_option_the_method_does_not_take_is_an_error(tmp_path, capfd, args, message):
    from conftest import ROOT

    subs = {"disk": ROOT / "sample_meshes" / "planar-disk.obj", "bar": ROOT / "sample_meshes" / "bar-straight.obj",
            "handles": ROOT / "sample_meshes" / "bar-twist.json", "out": tmp_path / "o"}
    code, _, err = run(capfd, *[a.format(**subs) for a in args])
    assert code == 2, err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not any(tmp_path.iterdir())


def test_verbosity_after_the_command(tmp_path, capfd, caplog):
    from conftest import ROOT

    src = ROOT / "sample_meshes" / "bumpy-disk.obj"
    code, _, _ = run(capfd, "unwrap", src, "-o", tmp_path / "a.obj", "-v")
    assert code == 0 and any(r.levelname == "INFO" and r.name == "uvtool" for r in caplog.records)
    caplog.clear()
    code, _, _ = run(capfd, "-v", "unwrap", src, "-o", tmp_path / "b.obj", "-q")
    assert code == 0 and not any(r.levelname == "INFO" and r.name == "uvtool" for r in caplog.records)


def test_help_lists_the_registry_summaries():
    cmd = load_command("morph")
    text = cmd.get_help(click.Context(cmd, info_name="morph"))
    for name in MORPH_METHODS:
        assert name in text
