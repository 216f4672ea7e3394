"""Image files (`uvtool.io.image`)."""

import numpy as np
import pytest

from uvtool.errors import InputError
from uvtool.io.image import read_image, to_uint8, write_image


def test_image_io_formats_and_atomicity(tmp_path):
    img = np.random.default_rng(0).uniform(size=(20, 30, 3))
    for ext in (".png", ".tif", ".jpg"):
        write_image(tmp_path / f"a{ext}", img)
        back = read_image(tmp_path / f"a{ext}")
        assert back.shape == (20, 30, 3) and back.dtype == np.uint8
        if ext != ".jpg":
            assert np.array_equal(back, to_uint8(img))
    write_image(tmp_path / "a.exr", img)
    assert np.allclose(read_image(tmp_path / "a.exr"), img, atol=1e-6)
    a, b = tmp_path / "x.png", tmp_path / "y.png"
    write_image(a, img)
    write_image(b, img)
    assert a.read_bytes() == b.read_bytes()
    with pytest.raises(InputError):
        write_image(tmp_path / "a.bmp", img)
    with pytest.raises(InputError):
        write_image(tmp_path / "missing" / "a.png", img)
    with pytest.raises(Exception):
        write_image(tmp_path / "bad.png", np.zeros((4, 4, 7)))  # no format takes 7 channels
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["a.png", "a.tif", "a.jpg", "a.exr", "x.png", "y.png"])
