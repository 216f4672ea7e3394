"""Robustness: the reader and every subcommand on random and corrupted meshes (hypothesis)."""

import json
import math
import os
import tempfile

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from uvtool.cli.main import main
from uvtool.errors import InputError
from uvtool.io import read_mesh

EXAMPLES = 60


finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)


special = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 0.0])


coord = st.one_of(finite, finite, finite, special)


@st.composite
def obj_text(draw):
    """OBJ text: random vertices (some non-finite or huge), faces with indices in and out of
    range (negative ones too), optional UVs, then maybe truncated or spliced with garbage."""
    n = draw(st.integers(0, 25))
    kind = draw(st.sampled_from(["random", "random", "random", "collinear", "duplicates", "one"]))
    if kind == "collinear":
        t = draw(st.lists(finite, min_size=n, max_size=n))
        V = [(x, 2 * x, -x) for x in t]
    elif kind == "duplicates":
        p = (draw(finite), draw(finite), draw(finite))
        V = [p] * n
    elif kind == "one":
        V, n = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], 3
    else:
        # a fifth of the meshes get non-finite or huge coordinates somewhere
        c = coord if draw(st.integers(0, 4)) == 0 else finite
        V = [tuple(draw(c) for _ in range(3)) for _ in range(n)]
    m = draw(st.integers(0, 30)) if kind != "one" else 1
    # a fifth of the meshes may index out of range (or use negative, relative OBJ indices)
    if n and draw(st.integers(0, 4)):
        idx = st.integers(1, n)
    else:
        idx = st.integers(-n - 2, n + 2) if n else st.integers(-2, 2)
    F = [(1, 2, 3)] if kind == "one" else [tuple(draw(idx) for _ in range(3)) for _ in range(m)]
    lines = [f"v {x!r} {y!r} {z!r}".replace("nan", "nan").replace("inf", "inf") for x, y, z in V]
    with_uv = draw(st.booleans())
    if with_uv:
        lines += [f"vt {draw(finite) / 1e3!r} {draw(finite) / 1e3!r}" for _ in range(max(n, 1))]
    for f in F:
        if with_uv:
            lines.append("f " + " ".join(f"{i}/{i}" for i in f))
        else:
            lines.append("f " + " ".join(str(i) for i in f))
    text = "\n".join(lines) + "\n"
    cut = draw(st.sampled_from(["none", "none", "none", "truncate", "garbage"]))
    if cut == "truncate" and text:
        text = text[:draw(st.integers(0, len(text)))]
    elif cut == "garbage":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.sampled_from(["\x00\x01\xff", "f a b c\n", "v 1 2\n", "f 1 2\n", "\u2603"])) + text[at:]
    return text


def _check_mesh(path):
    try:
        m = read_mesh(path, with_uv=True)
    except InputError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return None
    assert len(m.V) and np.isfinite(m.V).all()
    assert m.F.ndim == 2 and m.F.shape[1] == 3 and m.F.min() >= 0 and m.F.max() < len(m.V)
    return m


# derandomize: the same examples on every run, so CI is reproducible (change the seed by editing)
_cfg = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
                database=None)


@_cfg
@given(obj_text())
def test_reader_gives_a_valid_mesh_or_a_clear_error(text):
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "m.obj")
        with open(p, "w", encoding="utf-8", errors="surrogateescape") as fh:
            fh.write(text)
        _check_mesh(p)


def _run(capfd, args):
    code = main([os.fspath(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err


def _clear(code, err, outputs):
    """The CLI's contract for one run."""
    assert code in (0, 1, 2), code
    assert "internal error" not in err and "Traceback" not in err, err
    if code != 0:
        lines = [ln for ln in err.splitlines() if ln.startswith("uvtool: error:")]
        assert len(lines) == 1, err
        for o in outputs:
            assert not os.path.exists(o), o
    for o in outputs:
        d = os.path.dirname(o)
        assert not [f for f in os.listdir(d) if f.startswith(".") and f.endswith((".tmp", ".png", ".obj"))], \
            "temporary file left behind"


COMMANDS = ["unwrap", "stats", "checker-render", "layout", "morph", "deform"]


#: these start processes (xatlas, batch jobs): fewer examples
SUBPROCESS_COMMANDS = ["compare", "batch"]


SUBPROCESS_EXAMPLES = 15


@pytest.mark.parametrize("command", COMMANDS)
@_cfg
@given(text=obj_text())
def test_every_subcommand_on_random_meshes(capfd, command, text):
    _fuzz_one(capfd, command, text)


@pytest.mark.parametrize("command", SUBPROCESS_COMMANDS)
@settings(_cfg, max_examples=SUBPROCESS_EXAMPLES)
@given(text=obj_text())
def test_subprocess_commands_on_random_meshes(capfd, command, text):
    _fuzz_one(capfd, command, text)


def _fuzz_one(capfd, command, text):
    if True:
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "m.obj")
            with open(p, "w", encoding="utf-8", errors="surrogateescape") as fh:
                fh.write(text)
            outs = []
            if command == "unwrap":
                outs = [os.path.join(d, "o.obj")]
                args = ["unwrap", p, "-o", outs[0], "--resolution", "128", "--padding", "1"]
            elif command == "stats":
                args = ["stats", p, "--resolution", "64"]
            elif command == "checker-render":
                outs = [os.path.join(d, "r.png")]
                args = ["checker-render", p, "-o", outs[0], "--size", "32", "--aa", "1"]
            elif command == "layout":
                outs = [os.path.join(d, "l.png")]
                args = ["layout", p, "-o", outs[0], "--size", "32", "--aa", "1"]
            elif command == "morph":
                outs = [os.path.join(d, "frames")]
                args = ["morph", p, p, "-o", outs[0], "--frames", "2"]
            elif command == "compare":  # runs xatlas too, in its own process
                outs = [os.path.join(d, "c.json")]
                args = ["compare", p, "--resolution", "64", "--padding", "1", "--json", outs[0], "--xatlas-timeout", "20"]
            elif command == "batch":  # one job through the batch runner (a separate process)
                outs = [os.path.join(d, "b.obj")]
                args = ["batch", "unwrap", "-g", p, "-o", outs[0], "--", "--resolution", "64", "--padding", "1"]
            else:
                h = os.path.join(d, "h.json")
                with open(h, "w") as fh:
                    json.dump({"fixed": [{"ids": [0]}], "handles": [{"select": {"ids": [1]},
                                                                    "transform": {"translate": [0, 0, 1]}}]}, fh)
                outs = [os.path.join(d, "d.obj")]
                args = ["deform", p, "-o", outs[0], "--handles", h, "-m", "bilaplacian"]
            code, out, err = _run(capfd, args)
            event(f"exit {code}")
            if command == "batch":  # the job's own error is in the report; batch itself says "failed"
                assert code in (0, 1) and "internal error" not in err and "Traceback" not in err, err
                if code:
                    assert not os.path.exists(outs[0])
                return
            _clear(code, err, outs)
            if code == 0 and command == "stats":
                json.loads(out)
            if code == 0 and command in ("unwrap", "deform"):
                assert _check_mesh(outs[0]) is not None


def test_a_million_duplicate_vertices(capfd, tmp_path):
    """Not random: a stress case, a 22 MB OBJ whose million vertices all coincide."""
    n = 999_999
    p = tmp_path / "dup.obj"
    idx = np.arange(1, n + 1).reshape(-1, 3)
    with open(p, "w") as fh:
        fh.write("v 0.5 0.25 1.0\n" * n)
        fh.write("".join(f"f {a} {b} {c}\n" for a, b, c in idx))
    m = read_mesh(p)
    assert len(m.V) == n and len(m.F) == n // 3  # read as it is: order and count kept
    out = tmp_path / "o.obj"
    code, _, err = _run(capfd, ["unwrap", p, "-o", out])
    assert code == 2 and "all vertices coincide" in err and not out.exists()
