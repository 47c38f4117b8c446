import numpy as np
import pytest

from data.triplets.views import FILLS, crop_box, crop_view, masked_view


def _scene(h=96, w=128, seed=0):
    rng = np.random.default_rng(seed)
    image = rng.integers(1, 256, (h, w, 3), dtype=np.uint8)
    keep = np.zeros((h, w), dtype=bool)
    keep[30:50, 70:95] = True
    return image, keep


@pytest.mark.parametrize("fill", FILLS)
def test_masked_keeps_inside_exactly(fill):
    image, keep = _scene()
    out = masked_view(image, keep, fill, np.random.default_rng(1))
    np.testing.assert_array_equal(out[keep], image[keep])
    assert not np.array_equal(out[~keep], image[~keep])


def test_black_fill_is_zero_outside():
    image, keep = _scene()
    out = masked_view(image, keep, "black")
    assert (out[~keep] == 0).all()


def test_mean_fill_is_the_frame_mean():
    image, keep = _scene()
    out = masked_view(image, keep, "mean")
    expected = image.reshape(-1, 3).mean(0).round()
    np.testing.assert_array_equal(out[~keep], np.broadcast_to(expected, out[~keep].shape))


def test_unknown_fill_names_the_setting():
    image, keep = _scene()
    with pytest.raises(ValueError, match="triplets.fill='grey' is not a fill; allowed: black, mean, blur, noise"):
        masked_view(image, keep, "grey")


def test_crop_window_contains_the_object_and_is_square():
    _, keep = _scene()
    top, left, side = crop_box(keep, margin=0.25)
    rows, cols = np.flatnonzero(keep.any(1)), np.flatnonzero(keep.any(0))
    assert top <= rows[0] and rows[-1] < top + side
    assert left <= cols[0] and cols[-1] < left + side
    assert side == int(np.ceil(25 * 1.5))


def test_crop_view_shows_the_object_at_camera_resolution():
    image, keep = _scene()
    box = crop_box(keep, margin=0.0)
    out = crop_view(image, box, (96, 128))
    assert out.shape == (96, 128, 3)
    # With no margin the window is the object's box padded to a square: its centre is object pixels.
    top, left, side = box
    centre = image[top + side // 2, left + side // 2]
    np.testing.assert_allclose(out[48, 64].astype(int), centre.astype(int), atol=60)


def test_crop_past_the_border_is_padded_not_shifted():
    image = np.full((96, 128, 3), 200, np.uint8)
    keep = np.zeros((96, 128), bool)
    keep[0:40, 0:40] = True  # touches the top-left corner
    top, left, side = crop_box(keep, margin=0.25)
    assert top < 0 and left < 0  # the window extends past the image, the object stays inside it
    out = crop_view(image, (top, left, side), (64, 64))
    assert (out[:3, :3] == 0).all() and (out[-3:, -3:] == 200).all()


def test_empty_mask_has_no_box():
    assert crop_box(np.zeros((8, 8), bool)) is None
