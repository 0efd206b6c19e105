"""The template's pictures of the body: framing on the sheet and the traced outline."""

import numpy as np

from usdgarment.drawing import body_pictures, mask_outline, sheet_for_body


def _area(P):
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def test_outline_of_a_disk_is_one_loop_of_its_area_near_its_circle():
    j, i = np.mgrid[0:120, 0:100]
    mask = (i + 0.5 - 50) ** 2 + (j + 0.5 - 60) ** 2 <= 30**2
    loops = mask_outline(mask)
    assert len(loops) == 1
    r = np.linalg.norm(loops[0] - [50.0, 60.0], axis=1)
    assert np.abs(r - 30).max() < 1.0  # within a pixel of the circle
    assert abs(_area(loops[0]) - np.pi * 30**2) / (np.pi * 30**2) < 0.02


def test_outline_keeps_separate_blobs_and_drops_specks():
    mask = np.zeros((40, 60), bool)
    mask[5:20, 5:20] = True
    mask[25:35, 30:55] = True
    mask[2, 50] = True  # a speck
    loops = mask_outline(mask)
    assert len(loops) == 2
    assert sorted(round(_area(L) / 10) for L in loops) == sorted([round(225 / 10), 25])


def test_pictures_span_the_view_and_cover_the_body(capsule_arrays):
    V, F = capsule_arrays.points, capsule_arrays.faces
    sheet = sheet_for_body(V)
    front, back = body_pictures(V, F, sheet, px_per_cm=2.0)
    h, w = front.image.shape[:2]
    assert (w, h) == (round(2 * sheet.x_half * 2), round((sheet.y_hi - sheet.y_lo) * 2))
    # the body's top (its highest vertex) is on the covered row nearest to it
    alpha = front.image[..., 3] > 0
    rows = np.flatnonzero(alpha.any(axis=1))
    top_cm = sheet.y_hi - rows.min() / 2.0
    assert abs(top_cm - V[:, 1].max()) < 1.0
    # the back view is the front view mirrored (the body is symmetric in X)
    assert np.mean(alpha == (back.image[..., 3] > 0)[:, ::-1]) > 0.99
    # outlines lie on the body's side of the sheet, in page mm
    x, y, vw, vh = sheet.view_box("front")
    P = np.vstack(front.outline)
    assert (P[:, 0] > x).all() and (P[:, 0] < x + vw).all() and (P[:, 1] > y).all()
