"""Shared fixtures: paths to the shared real-world meshes (skipped cleanly when absent)."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED_MESHES = pathlib.Path(os.environ.get("UVTOOL_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))


def shared_mesh(rel):
    """Path of a mesh in ../shared/meshes, or skip the test when the folder is absent."""
    p = SHARED_MESHES / rel
    if not p.exists():
        pytest.skip(f"shared mesh {rel} not available")
    return p


def shared_meshes(folder):
    """Sorted mesh files in a ../shared/meshes subfolder ([] when absent)."""
    d = SHARED_MESHES / folder
    if not d.is_dir():
        return []
    return sorted(p for p in d.iterdir() if p.suffix.lower() in {".obj", ".off", ".ply", ".stl", ".glb", ".gltf"})


def run(capfd, *args):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    from uvtool.cli.main import main

    code = main([os.fspath(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err
