"""Tests for the preview rasteriser (usdgarment.preview.render)."""

import numpy as np
import pytest

from usdgarment.preview import render, save_png

SQUARE_V = np.array([[0.0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0]])
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])
BOUNDS = ((-10.0, -10.0, -10.0), (20.0, 20.0, 10.0))


def _covered(img, background=255):
    return np.any(img != background, axis=2)


def test_unit_square_lands_where_expected():
    # bounds 30 cm wide over 100 px with a 5 % margin: 3 cm = 9 px per 3 cm -> 3 px/cm
    img = render([(SQUARE_V, SQUARE_F, (1.0, 0.0, 0.0))], size=(100, 100), bounds=BOUNDS)
    assert img.shape == (100, 100, 3) and img.dtype == np.uint8
    mask = _covered(img)
    scale = 0.9 * 100 / 30.0
    # world x in [0, 10] -> pixel columns; world y up -> rows downwards
    x0 = (0 - 5) * scale + 50
    x1 = (10 - 5) * scale + 50
    y0 = 50 - (10 - 5) * scale
    y1 = 50 - (0 - 5) * scale
    cols = np.flatnonzero(mask.any(axis=0))
    rows = np.flatnonzero(mask.any(axis=1))
    assert abs(cols[0] + 0.5 - x0) <= 1 and abs(cols[-1] + 0.5 - x1) <= 1
    assert abs(rows[0] + 0.5 - y0) <= 1 and abs(rows[-1] + 0.5 - y1) <= 1
    # the whole box is filled (no cracks along the shared diagonal)
    assert mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1].all()
    # only red, shaded: green and blue stay zero where covered
    assert np.all(img[mask][:, 1:] == 0)


def test_views_orient_as_documented():
    # a small triangle at +X appears on the right in front, on the left from the back
    tri = np.array([[8.0, 0, 0], [10, 0, 0], [9, 2, 0]])
    F = np.array([[0, 1, 2]])
    b = ((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))
    front = _covered(render([(tri, F, (0, 0, 1))], size=(64, 64), bounds=b))
    back = _covered(render([(tri, F, (0, 0, 1))], size=(64, 64), bounds=b, view="back"))
    assert np.flatnonzero(front.any(axis=0)).min() > 32
    assert np.flatnonzero(back.any(axis=0)).max() < 32
    # side view looks along -X: a triangle at +Z (the body's front) lands on the left
    triz = tri[:, [2, 1, 0]]
    side = _covered(render([(triz, F, (0, 0, 1))], size=(64, 64), bounds=b, view="side"))
    assert np.flatnonzero(side.any(axis=0)).max() < 32
    # top view: +Z (the front) at the bottom of the image
    trizy = np.array([[0.0, 0, 8], [2, 0, 10], [0, 0, 10]])
    top = _covered(render([(trizy, F, (0, 0, 1))], size=(64, 64), bounds=b, view="top"))
    assert np.flatnonzero(top.any(axis=1)).min() > 32


@pytest.mark.parametrize("order", [(0, 1), (1, 0)])
def test_nearer_triangle_wins(order):
    far = (SQUARE_V + [0, 0, -5.0], SQUARE_F, (1.0, 0.0, 0.0))
    near = (SQUARE_V + [0, 0, 5.0], SQUARE_F, (0.0, 1.0, 0.0))
    meshes = [(far, near)[i] for i in order]
    img = render(meshes, size=(80, 80), bounds=BOUNDS)
    mask = _covered(img)
    assert mask.sum() > 100
    px = img[mask]
    assert np.all(px[:, 0] == 0) and np.all(px[:, 1] > 0)
    # from the back the other one is nearer
    img = render(meshes, size=(80, 80), bounds=BOUNDS, view="back")
    px = img[_covered(img)]
    assert np.all(px[:, 1] == 0) and np.all(px[:, 0] > 0)


def test_per_face_colours_and_lines_on_top():
    cols = np.array([[1.0, 0, 0], [0, 0, 1.0]])
    line = (np.array([[0.0, 5, 0], [10, 5, 0]]), (0.0, 1.0, 0.0))
    img = render([(SQUARE_V, SQUARE_F, cols)], size=(90, 90), bounds=BOUNDS, lines=[line])
    mask = _covered(img)
    px = img[mask]
    green = (px[:, 1] == 255) & (px[:, 0] == 0) & (px[:, 2] == 0)
    assert green.any() and (px[:, 0] > 0).any() and (px[:, 2] > 0).any()
    # the line is 2 px thick: the rows holding pure green
    rows = np.flatnonzero((np.all(img == [0, 255, 0], axis=2)).any(axis=1))
    assert len(rows) == 2


def test_fit_without_bounds_and_empty_input():
    img = render([(SQUARE_V * 100, SQUARE_F, (0.5, 0.5, 0.5))], size=(50, 40))
    assert img.shape == (40, 50, 3) and _covered(img).any()
    blank = render([], size=(8, 8), background=(0, 0, 0))
    assert np.all(blank == 0)


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="view"):
        render([(SQUARE_V, SQUARE_F, (1, 0, 0))], view="diagonal")
    with pytest.raises(ValueError, match="meshes"):
        render([(SQUARE_V, SQUARE_F + 10, (1, 0, 0))])
    with pytest.raises(ValueError, match="meshes"):
        render([(SQUARE_V * np.nan, SQUARE_F, (1, 0, 0))])
    with pytest.raises(ValueError, match="colour"):
        render([(SQUARE_V, SQUARE_F, np.ones((3, 3)))])


def test_save_png_round_trip(tmp_path):
    import OpenImageIO as oiio

    img = render([(SQUARE_V, SQUARE_F, (0.2, 0.4, 0.8))], size=(20, 30))
    path = tmp_path / "p.png"
    save_png(path, img)
    back = oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8)
    np.testing.assert_array_equal(back, img)
