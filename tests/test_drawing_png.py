"""The PNG encoder against OpenImageIO's reader."""

import numpy as np
import OpenImageIO as oiio
import pytest

from usdgarment.drawing.png import png_bytes


@pytest.mark.parametrize("channels", [3, 4])
def test_png_decodes_to_the_same_pixels(tmp_path, channels):
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, size=(17, 23, channels), dtype=np.uint8)
    path = tmp_path / "x.png"
    path.write_bytes(png_bytes(img))
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)  # PNG alpha is straight, keep it so
    back = oiio.ImageInput.open(str(path), config)
    data = back.read_image(format="uint8")
    back.close()
    np.testing.assert_array_equal(np.asarray(data).reshape(img.shape), img)
    assert png_bytes(img) == png_bytes(img.copy())


def test_png_rejects_other_arrays():
    with pytest.raises(ValueError, match="uint8"):
        png_bytes(np.zeros((4, 4), np.uint8))
