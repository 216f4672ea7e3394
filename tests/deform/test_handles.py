"""Handle files and handles (`uvtool.io.handles`, `uvtool.deform.handles`)."""


import numpy as np
import pytest
from conftest import handles_spec, json_file, shared_mesh

from uvtool.deform.handles import transform_at
from uvtool.errors import InputError
from uvtool.io import read_mesh
from uvtool.jobs.deform import read_handles
from uvtool.synthetic import bar

V, F, S = bar(30, 4)  # along x, length 1


def test_json_selectors_and_transforms(tmp_path):
    h = read_handles(handles_spec(tmp_path), V)
    assert np.all(V[h.fixed, 0] <= 0.1) and np.all(V[h.handle_ids, 0] >= 0.9)
    assert len(h.fixed) == np.sum(V[:, 0] <= 0.1)
    T = h.targets(V)
    k = np.searchsorted(h.constrained(), h.handle_ids)
    P = V[h.handle_ids]
    assert np.allclose(T[k], np.c_[P[:, 0], -P[:, 2], P[:, 1]])  # 90 degrees about x
    # fractions split the angle: 360 degrees is not the identity half way
    full = transform_at([("rotate", np.array([1.0, 0, 0]), 2 * np.pi, np.zeros(3))], 0.5)
    assert np.allclose(full[:3, :3], np.diag([1, -1, -1]))
    box = read_handles(json_file(tmp_path, {"handles": [{"select": {"box": {"min": [-1, -1, -1], "max": [0.5, 1, 1]}},
                                                     "transform": [{"translate": [1, 0, 0]}, {"scale": 2}]}]}), V)
    assert np.array_equal(box.handle_ids, np.flatnonzero(V[:, 0] <= 0.5))
    assert np.allclose(box.targets(V), 2 * (V[box.handle_ids] + [1, 0, 0]))
    near = read_handles(json_file(tmp_path, {"handles": [{"select": {"nearest": {"point": [1, 0, 0], "count": 3}},
                                                      "transform": {"matrix": np.eye(4).tolist()}}]}), V)
    assert len(near.handle_ids) == 3


@pytest.mark.parametrize("doc,message", [
    ({"handles": [{"select": {"ids": [0, 99999]}, "transform": {"translate": [1, 0, 0]}}]}, "out of range"),
    ({"handles": [{"select": {"box": {"min": [5, 5, 5], "max": [6, 6, 6]}}, "transform": {"translate": [1, 0, 0]}}]},
     "selects no vertex"),
    ({"handles": [{"select": {"ids": [0]}, "transform": {"matrix": [[1, 0, 0, 0]] * 4}}]}, "not affine"),
    ({"handles": [{"select": {"ids": [0]}, "transform": {"spin": 3}}]}, "unknown transform"),
    ({"handles": [{"select": {"cube": 1}, "transform": {"translate": [1, 0, 0]}}]}, "unknown selector"),
    ({"handles": []}, "non-empty"),
    ({"handles": [{"select": {"ids": [0]}, "transform": {"translate": [1, 0, 0]}}], "extra": 1}, "unknown keys"),
])
def test_bad_handle_files(tmp_path, doc, message):
    with pytest.raises(InputError, match=message):
        read_handles(json_file(tmp_path, doc), V)


def test_survey_files_read_exactly(tmp_path):
    m = read_mesh(shared_mesh("deform/cylinder.off"))
    h = read_handles(shared_mesh("deform/cylinder.sel"), m.V)
    st = np.array([int(x) for x in open(shared_mesh("deform/cylinder.sel")) if not x.startswith("#")])
    assert np.array_equal(h.fixed, np.flatnonzero(st == 0)) and np.array_equal(h.handle_ids, np.flatnonzero(st == 2))
    M = np.array([[float(v) for v in ln.split()] for ln in open(shared_mesh("deform/cylinder.def"))
                  if ln.strip() and not ln.startswith("#")])
    k = np.searchsorted(h.constrained(), h.handle_ids)
    assert np.allclose(h.targets(m.V)[k], m.V[h.handle_ids] @ M[:3, :3].T + M[:3, 3])
    # a .sel whose length does not match the mesh
    (tmp_path / "s.sel").write_text("0\n1\n2\n")
    (tmp_path / "s.def").write_text("\n".join(" ".join(map(str, r)) for r in np.eye(4)))
    with pytest.raises(InputError, match="3 vertex statuses"):
        read_handles(tmp_path / "s.sel", m.V)


def test_yaml_handles_equal_json(tmp_path):
    j = read_handles(handles_spec(tmp_path, angle=40), V)
    y = tmp_path / "h.yaml"
    y.write_text("fixed:\n  - halfspace: {point: [0.1, 0, 0], normal: [-1, 0, 0]}\nhandles:\n"
                 "  - select: {halfspace: {point: [0.9, 0, 0], normal: [1, 0, 0]}}\n"
                 "    transform: {rotate: {axis: [1, 0, 0], angle: 40, center: [0, 0, 0]}}\n")
    h = read_handles(y, V)
    assert np.array_equal(h.constrained(), j.constrained()) and np.allclose(h.targets(V), j.targets(V))
    (tmp_path / "bad.yaml").write_text("fixed: [unclosed\n")
    with pytest.raises(InputError, match="invalid YAML"):
        read_handles(tmp_path / "bad.yaml", V)


ALIAS_BOMB = "\n".join(["a: &a [x, x, x, x, x, x, x, x, x]"] +
                       [f"{c}: &{c} [{', '.join('*' + p for _ in range(9))}]"
                        for p, c in zip("abcdefgh", "bcdefghi")] + ["fixed: *i", "handles: []"]) + "\n"


@pytest.mark.parametrize("name, text, message", [
    ("bomb.yaml", ALIAS_BOMB, "aliases"),
    ("deep.json", "[" * 100000 + "]" * 100000, "nested more than"),
    ("deep.yaml", "[" * 5000 + "]" * 5000, "nested more than"),
    ("huge-id.json", '{"handles": [{"select": {"ids": [1e30]}, "transform": {"translate": [0, 0, 1]}}]}',
     "out of range"),
    ("big-id.json", '{"handles": [{"select": {"ids": [100000000000000000000000]}, "transform": {"translate": [0, 0, 1]}}]}',
     "out of range"),
    ("float-id.json", '{"handles": [{"select": {"ids": [2.5]}, "transform": {"translate": [0, 0, 1]}}]}',
     "must be an integer"),
    ("radius.json", '{"handles": [{"select": {"sphere": {"center": [1, 0, 0], "radius": "big"}}, '
                    '"transform": {"translate": [0, 0, 1]}}]}', "sphere radius must be a finite number"),
    ("count.json", '{"handles": [{"select": {"nearest": {"point": [1, 0, 0], "count": null}}, '
                   '"transform": {"translate": [0, 0, 1]}}]}', "nearest count must be an integer"),
    ("angle.json", '{"handles": [{"select": {"ids": [1]}, "transform": {"rotate": {"axis": [1, 0, 0], '
                   '"angle": "90"}}}]}', "rotate angle (degrees) must be a finite number"),
])
def test_hostile_handle_files_are_refused_quickly_and_small(tmp_path, name, text, message):
    """Each is refused with exit 2 and one line, in a child process limited to 1 GB and 20 s (the
    alias bomb is 0.5 KB; expanded it would be gigabytes)."""
    import resource
    import subprocess
    import sys

    from conftest import SAMPLES

    spec = tmp_path / name
    spec.write_text(text)
    out = tmp_path / "o.obj"

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    r = subprocess.run([sys.executable, "-m", "uvtool", "deform", str(SAMPLES / "bar-straight.obj"), "-o", str(out),
                        "--handles", str(spec), "-m", "laplacian"], capture_output=True, text=True, timeout=20,
                       preexec_fn=limit)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not out.exists()
