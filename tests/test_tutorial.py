"""The newcomer's path: the README's first two commands and the tutorial, executed as written."""

import os
import re
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT


def _sh_blocks(path):
    return _sh_blocks_text(path.read_text())


def _sh_blocks_text(text):
    return re.findall(r"```sh\n(.*?)```", text, flags=re.S)


def _env():
    # the interpreter running the tests is the venv's: put its bin folder first on PATH
    return dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_readme_first_two_commands():
    first = _sh_blocks(ROOT / "README.md")[0]
    cmds = [ln.split("#")[0].strip() for ln in first.splitlines() if ln.split("#")[0].strip()]
    assert cmds == ["make demo", "make test"]
    if not (ROOT / ".venv" / "bin" / "uvtool").exists():
        pytest.skip("no .venv here: `make demo` would have to install one")
    demo = subprocess.run(["make", "demo"], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert demo.returncode == 0, demo.stdout[-2000:] + demo.stderr[-2000:]
    for f in ("bumpy-disk-slim.obj", "torus-atlas.obj", "torus-render.png", "bar-morph-t05.png", "bar-twist.png"):
        assert (ROOT / "out" / f).exists(), f
    # `make test` is what is running this very test: check what it would do
    dry = subprocess.run(["make", "-n", "test"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert dry.returncode == 0 and "pytest" in dry.stdout


def test_tutorial_runs_as_written():
    script = "set -e\n" + "\n".join(_sh_blocks(ROOT / "docs" / "tutorial.md"))
    if not (ROOT / ".venv" / "bin" / "activate").exists():
        script = script.replace(". .venv/bin/activate", "true")  # uvtool is on PATH already
    shutil.rmtree(ROOT / "out" / "tutorial", ignore_errors=True)
    res = subprocess.run(["bash", "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=900, env=_env())
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    out = ROOT / "out" / "tutorial"
    for f in ("disk.json", "torus-layout.png", "torus-heatmap.png", "torus.png", "torus-stretch.png",
              "frames/frame_0001.obj", "half.png", "twist_0003.obj", "twist.png", "batch.jsonl"):
        assert (out / f).exists(), f


def test_readme_usage_and_images_commands_run():
    """The README's runnable blocks (Usage and Images; the others name your own files)."""
    text = (ROOT / "README.md").read_text()
    blocks = []
    for heading in ("## Usage", "### Images"):
        rest = text[text.index(heading):]
        blocks.append(_sh_blocks_text(rest)[0])
    script = "set -e\nmkdir -p out\nuvtool unwrap sample_meshes/torus.obj -o out/torus-atlas.obj\n" + "\n".join(blocks)
    res = subprocess.run(["bash", "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=900, env=_env())
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    for f in ("bumpy-uv.obj", "cone-uv.ply", "torus-uv.glb", "torus-xatlas.obj", "torus-compare.md",
              "torus.png", "stretch.png", "layout.png", "t-layout.png", "t-heat.png", "checker.png"):
        assert (ROOT / "out" / f).exists(), f

