"""The OFF reader (`uvtool.io.off`): held to its header's counts, indices checked before arrays."""

import numpy as np
import pytest
import trimesh

from uvtool.errors import InputError
from uvtool.io import read_mesh
from uvtool.synthetic import torus


def _write(tmp_path, text, name="m.off"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_matches_trimesh_on_a_written_mesh(tmp_path):
    V, F = torus(12, 8)
    p = tmp_path / "t.off"
    trimesh.Trimesh(V, F, process=False).export(p)
    m = read_mesh(p)
    ref = trimesh.load(p, process=False)
    assert np.array_equal(m.F, np.asarray(ref.faces)) and np.allclose(m.V, ref.vertices)


def test_comments_colours_polygons_and_counts_on_the_keyword_line(tmp_path):
    p = _write(tmp_path, "COFF 5 2 0  # counts here\n# a comment\n0 0 0 255 0 0 255\n1 0 0 1 2 3 4\n1 1 0 0 0 0 0\n"
                         "0 1 0 0 0 0 0\n\n2 2 1 0 0 0 0\n4 0 1 2 3 255 255 255\n3 0 2 4\n")
    m = read_mesh(p)
    assert m.F.tolist() == [[0, 1, 2], [0, 2, 3], [0, 2, 4]]  # the quad fan-triangulated, in file order
    assert m.V.shape == (5, 3) and m.V[4].tolist() == [2, 2, 1]


@pytest.mark.parametrize("text, message", [
    ("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n", "file ends after 1 of 2 faces"),
    ("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n", "file ends after 3 of 4 vertices"),
    ("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n", "data after the last face on line 8"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "has 2 of 3 corners"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 " + "1" * 31 + "\n", "out of range on line 6"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "face index -1 out of range"),
    ("OFF\n3 -1 0\n", "negative face count"),
    ("OFF\nthree 1 0\n", "is not an integer"),
    ("4OFF\n3 1 0\n", "not an OFF file"),
    ("OFF\n3 1 0\n0 0 zero\n1 0 0\n0 1 0\n3 0 1 2\n", "malformed vertex line"),
])
def test_bodies_that_disagree_with_the_header_are_refused(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        read_mesh(_write(tmp_path, text))


def test_a_huge_count_in_a_small_file_allocates_nothing(tmp_path):
    """The counts are never used to size an array: the body runs out first."""
    p = _write(tmp_path, "OFF\n100000000000 100000000000 0\n0 0 0\n")
    with pytest.raises(InputError, match="file ends after 1 of 100000000000 vertices"):
        read_mesh(p)
