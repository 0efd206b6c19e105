"""The drawing sheet: page mm <-> world cm for the front and the (mirrored) back view."""

import numpy as np
import pytest

from usdgarment.drawing import Sheet, sheet_for_body


def test_page_and_world_are_inverse_on_both_views():
    sheet = Sheet(60.0, -10.0, 180.0)
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(-60, 60, 50), rng.uniform(-10, 180, 50)])
    for side in ("front", "back"):
        Q = sheet.to_page(P, side)
        np.testing.assert_allclose(sheet.to_world(Q, side), P, atol=1e-12)
        assert sheet.in_view(Q, side).all()
        assert set(sheet.side_at(Q)) == {side}


def test_one_user_unit_is_one_mm_and_the_back_view_is_mirrored():
    sheet = Sheet(60.0, -10.0, 180.0)
    P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    F = sheet.to_page(P, "front")
    B = sheet.to_page(P, "back")
    np.testing.assert_allclose(F[1] - F[0], [10.0, 0.0])  # +1 cm X: 10 mm to the right
    np.testing.assert_allclose(F[2] - F[0], [0.0, -10.0])  # +1 cm Y: 10 mm up (y down)
    np.testing.assert_allclose(B[1] - B[0], [-10.0, 0.0])  # back view: +X to the left
    np.testing.assert_allclose(B[2] - B[0], [0.0, -10.0])
    np.testing.assert_allclose(F[0], [sheet.front_x0, sheet.y0])
    # the two views do not overlap and both lie on the page
    xf, yf, w, h = sheet.view_box("front")
    xb, yb, _, _ = sheet.view_box("back")
    assert xf + w < xb and xb + w < sheet.width and yf + h < sheet.height


def test_sheet_for_body_rounds_out_to_10_cm_with_ease():
    P = np.array([[-49.6, 0.15, -7.0], [49.6, 166.7, 34.0]])
    sheet = sheet_for_body(P)
    assert (sheet.x_half, sheet.y_lo, sheet.y_hi) == (60.0, -10.0, 180.0)
    # a body a little different gets the same sheet
    assert sheet_for_body(P * 1.004) == sheet
    with pytest.raises(ValueError, match="points"):
        sheet_for_body(np.zeros((0, 3)))
