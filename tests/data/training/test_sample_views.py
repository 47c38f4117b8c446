"""Per-sample views: random shift bounds, registered focus masks, views from instance masks."""

import numpy as np
import pytest

from data.training.sample_views import check_shift_pad, focus_masks, random_shift, view_of_frame


def _dot_image(h=24, w=32, y=10, x=12):
    image = np.zeros((3, h, w), dtype=np.uint8)
    image[:, y, x] = 255
    return image


@pytest.mark.parametrize("pad", [1, 2, 4])
def test_random_shift_moves_content_by_at_most_pad_pixels_and_masks_move_with_it(pad):
    rng = np.random.default_rng(0)
    moves = set()
    for _ in range(1000):
        image = _dot_image()
        mask = (image[:1] > 0).astype(np.uint8)
        shifted, shifted_mask = random_shift([image, mask], pad, rng)
        assert shifted.shape == image.shape and shifted_mask.shape == mask.shape
        ys, xs = np.nonzero(shifted[0] == 255)
        assert len(ys) == 1, "a dot well inside the image stays one dot"
        dy, dx = int(ys[0]) - 10, int(xs[0]) - 12
        assert abs(dy) <= pad and abs(dx) <= pad
        assert np.array_equal(np.argwhere(shifted_mask[0]), [[ys[0], xs[0]]])
        moves.add((dy, dx))
    # Every offset in the square is reachable (not a constant shift).
    assert len(moves) == (2 * pad + 1) ** 2


def test_random_shift_pad_zero_is_the_identity_and_edges_are_replicated():
    image = np.arange(3 * 6 * 8, dtype=np.uint8).reshape(3, 6, 8)
    assert random_shift([image], 0, np.random.default_rng(0))[0] is image
    shifted = random_shift([image], 3, np.random.default_rng(5))[0]
    # Whatever the offset, every value comes from the image (edge replication, no zeros invented).
    assert set(np.unique(shifted)) <= set(np.unique(image))


@pytest.mark.parametrize("bad", [-1, 1.5, True, 100])
def test_shift_pad_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="shift_pad"):
        check_shift_pad(bad, (96, 128))


def test_views_and_focus_masks_from_instance_ids():
    frame = np.full((3, 32, 32), 100, dtype=np.uint8)
    instances = np.zeros((32, 32), dtype=np.uint8)
    instances[4:8, 4:8] = 1  # target
    instances[20:28, 20:28] = 2  # receptacle
    instances[4:8, 24:28] = 3  # distractor
    focus = focus_masks(instances, (1, 2))
    assert focus.shape == (2, 32, 32) and focus[0].sum() == 16 and focus[1].sum() == 64
    assert focus_masks(instances, (1, 0))[1].sum() == 0  # an empty slot is an empty mask

    full, same = view_of_frame(frame, instances, [1, 2], "full", focus)
    assert full is frame and same is focus
    masked, masked_focus = view_of_frame(frame, instances, [1, 2], "masked", focus)
    assert masked[:, 4:8, 24:28].max() == 0 and masked[:, 4:8, 4:8].min() == 100  # distractor gone, target kept
    assert masked_focus is focus  # masking moves no pixel
    crop, crop_focus = view_of_frame(frame, instances, [1], "crop", focus)
    assert crop.shape == frame.shape and crop_focus.shape == focus.shape
    # The crop zooms on the target: its mask now covers much more of the image, centred.
    assert crop_focus[0].sum() >= 3 * focus[0].sum()
    ys, xs = np.nonzero(crop_focus[0])
    assert abs(ys.mean() - 15.5) < 2 and abs(xs.mean() - 15.5) < 2
    # Nothing relevant in view: the crop falls back to the full frame.
    none, none_focus = view_of_frame(frame, np.zeros_like(instances), [1], "crop", focus)
    assert none is frame and none_focus is focus
