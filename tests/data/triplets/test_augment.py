"""Appearance augmentation: where pixels come from (object / background / feathered band), determinism,
exemplar loading, bad input."""

import time

import cv2
import numpy as np
import pytest

from data.triplets.augment import (
    GAIN_RANGE,
    AugmentConfig,
    apply_luminance_gain,
    augment_episode_images,
    augment_frame,
    colour_match_gain,
    composite_object,
    extra_frames,
    feather_alpha,
    load_exemplars,
    random_background,
    recolour_object,
    validate_augment_config,
)

H, W = 96, 128
FEATHER = 3


def _scene(seed=0):
    """A shaded red disc (the object) on a textured grey table."""
    rng = np.random.default_rng(seed)
    image = np.clip(rng.normal(140, 12, (H, W, 3)), 0, 255).astype(np.uint8)
    mask = np.zeros((H, W), np.uint8)
    cv2.circle(mask, (60, 50), 18, 1, -1)
    mask = mask.astype(bool)
    shade = np.linspace(0.6, 1.0, W)[None, :, None]  # left side darker: shading the augmentations must keep
    red = (shade * np.array([210, 40, 30])).astype(np.uint8)
    image = np.where(mask[..., None], np.broadcast_to(red, image.shape), image)
    return image, mask


def _distances(mask):
    m8 = mask.astype(np.uint8)
    inside = cv2.distanceTransform(m8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    outside = cv2.distanceTransform(1 - m8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return inside, outside


def _lab(image):
    return cv2.cvtColor(image.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)


# --- feathering and compositing --------------------------------------------------------------------


def test_feather_alpha_band():
    _, mask = _scene()
    inside, outside = _distances(mask)
    a = feather_alpha(mask, FEATHER)
    assert a.dtype == np.float32 and a.shape == mask.shape
    assert np.all(a[inside > FEATHER + 0.5] == 1.0)
    assert np.all(a[outside > FEATHER + 0.5] == 0.0)
    band = (mask & (inside <= 1)) | (~mask & (outside <= 1))  # the two pixel rings astride the boundary
    assert np.all((a[band] > 0) & (a[band] < 1))
    assert np.all(a[mask & (inside <= 1)] > a[~mask & (outside <= 1)].max())  # inside ring > outside ring
    assert np.array_equal(feather_alpha(mask, 0), mask.astype(np.float32))


def test_composite_without_colour_matching_pastes_exactly():
    image, mask = _scene()
    bg = random_background(np.random.default_rng(3), (H, W))
    out = composite_object(image, mask, bg, FEATHER, colour_match=0.0)
    inside, outside = _distances(mask)
    far_in, far_out = inside > FEATHER + 0.5, outside > FEATHER + 0.5
    assert out.dtype == np.uint8 and out.shape == image.shape
    assert np.array_equal(out[far_in], image[far_in])
    assert np.array_equal(out[far_out], bg[far_out])
    band = ~far_in & ~far_out
    lo = np.minimum(image, bg).astype(int)[band]
    hi = np.maximum(image, bg).astype(int)[band]
    assert np.all((out[band] >= lo) & (out[band] <= hi))  # a convex mix of the two, per channel
    a = feather_alpha(mask, FEATHER)[band][:, None]
    expected = np.rint(a * image[band] + (1 - a) * bg[band])
    assert np.abs(out[band].astype(int) - expected).max() <= 1


def _hue(image, where):
    """HSV hue (degrees) of the pixels ``where``."""
    return cv2.cvtColor(image.astype(np.float32) / 255.0, cv2.COLOR_RGB2HSV)[where][:, 0]


def _hue_diff(a, b):
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def test_composite_colour_matching_scales_light_only():
    image, mask = _scene()
    dark = np.full((H, W, 3), 40, np.uint8)  # darker than the grey table: the object must darken
    gain = colour_match_gain(image, mask, dark, 1.0)
    assert GAIN_RANGE[0] <= gain < 1.0
    out = composite_object(image, mask, dark, FEATHER, colour_match=1.0)
    inside, outside = _distances(mask)
    far_in, far_out = inside > FEATHER + 0.5, outside > FEATHER + 0.5
    # Far inside: exactly the colour-matching transform of the object ...
    matched = np.clip(np.rint(apply_luminance_gain(image, gain)), 0, 255).astype(np.uint8)
    assert np.array_equal(out[far_in], matched[far_in])
    # ... a scale of linear light by `gain` (within uint8 rounding), so the object keeps its hue.
    lin = lambda x: np.where(x / 255 <= 0.04045, x / 255 / 12.92, ((x / 255 + 0.055) / 1.055) ** 2.4)  # noqa: E731
    src, dst = image[far_in].astype(float), out[far_in].astype(float)
    bright = src > 60
    np.testing.assert_allclose(lin(dst)[bright], gain * lin(src)[bright], rtol=0.05)
    assert _hue_diff(_hue(out, far_in), _hue(image, far_in)).max() < 3.0
    assert out[far_in].mean() < image[far_in].mean()
    assert np.array_equal(out[far_out], dark[far_out])
    # Half strength moves half as far; zero strength is the identity.
    assert colour_match_gain(image, mask, dark, 0.5) == pytest.approx(1 + 0.5 * (gain - 1))
    assert colour_match_gain(image, mask, dark, 0.0) == 1.0
    assert np.array_equal(apply_luminance_gain(image, 1.0), image.astype(np.float32))
    bright_bg = np.full((H, W, 3), 250, np.uint8)
    assert colour_match_gain(image, mask, bright_bg, 1.0) > 1.0


# --- backgrounds, recolouring ----------------------------------------------------------------------


def test_random_background_kinds_and_determinism():
    outs = [random_background(np.random.default_rng(s), (H, W, 3)) for s in range(40)]
    for out in outs:
        assert out.shape == (H, W, 3) and out.dtype == np.uint8
    flat = sum(int(np.ptp(o.reshape(-1, 3), axis=0).max() == 0) for o in outs)
    assert 0 < flat < len(outs)  # flat colours and textured ones both occur
    assert np.array_equal(
        random_background(np.random.default_rng(7), (H, W)), random_background(np.random.default_rng(7), (H, W))
    )


def test_random_background_exemplar_crop_is_a_window_of_the_exemplar():
    ex = np.random.default_rng(0).integers(0, 256, (150, 200, 3), dtype=np.uint8)
    for seed in range(5):
        out = random_background(np.random.default_rng(seed), (H, W), [ex], exemplar_prob=1.0)
        # An exact search over every window, not cv2.matchTemplate: its float sum of squared differences
        # is not exactly 0 at the match on every CPU (it failed on an AMD EPYC).
        windows = np.lib.stride_tricks.sliding_window_view(ex, out.shape)[..., 0, :, :, :]
        found = any(bool((windows == cand).all(axis=(-3, -2, -1)).any()) for cand in (out, out[:, ::-1]))
        assert found
        assert not (windows == (out ^ 1)).all(axis=(-3, -2, -1)).any()  # the search can fail


def test_recolour_changes_only_feathered_mask_pixels_and_keeps_shading():
    image, mask = _scene()
    a = feather_alpha(mask, FEATHER)
    inside, _ = _distances(mask)
    far_in = inside > FEATHER + 0.5
    for seed in range(5):
        out = recolour_object(image, mask, np.random.default_rng(seed), FEATHER, max_hue_shift_deg=120)
        assert np.array_equal(out[a == 0], image[a == 0])
        shift = np.random.default_rng(seed).uniform(-120, 120)  # the function's first draw
        assert _hue_diff(_hue(out, far_in), _hue(image, far_in) + shift).max() < 3.0
    # Shading: HSV value (max channel) and saturation unchanged by a hue shift.
    hsv_in = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)[far_in].astype(int)
    hsv_out = cv2.cvtColor(out, cv2.COLOR_RGB2HSV)[far_in].astype(int)
    assert np.abs(hsv_out[:, 2] - hsv_in[:, 2]).max() <= 1
    assert np.abs(hsv_out[:, 1] - hsv_in[:, 1]).max() <= 3
    # Texture overlay: still only the feathered mask, and the hue is what the shift made it.
    tex = recolour_object(image, mask, np.random.default_rng(1), FEATHER, 0.0, texture_prob=1.0, texture_strength=0.5)
    assert np.array_equal(tex[a == 0], image[a == 0])
    assert not np.array_equal(tex[far_in], image[far_in])


def test_small_hue_jitter_keeps_the_colour_name():
    image, mask = _scene()
    inside, _ = _distances(mask)
    far_in = inside > FEATHER + 0.5
    for seed in range(10):
        out = recolour_object(image, mask, np.random.default_rng(seed), FEATHER, max_hue_shift_deg=12.0)
        hue = cv2.cvtColor(out, cv2.COLOR_RGB2HSV_FULL)[far_in][:, 0].astype(float) * 360 / 256
        hue = np.where(hue > 180, hue - 360, hue)  # red straddles 0
        assert np.abs(hue).max() < 20


# --- whole frames ----------------------------------------------------------------------------------


def test_augment_frame_deterministic_and_varied():
    image, mask = _scene()
    cfg = AugmentConfig(ratio=1.0, recolour_prob=0.5, texture_prob=0.5)
    a = augment_frame(image, mask, np.random.default_rng(5), cfg)
    b = augment_frame(image, mask, np.random.default_rng(5), cfg)
    assert a.dtype == np.uint8 and a.shape == image.shape
    assert np.array_equal(a, b)
    outs = [augment_frame(image, mask, np.random.default_rng(s), cfg) for s in range(6)]
    assert len({o.tobytes() for o in outs}) == 6
    for o in outs:
        assert not np.array_equal(o, image)  # never a copy of its source frame
    # With backgrounds only and no colour matching, the object is pasted exactly.
    plain = AugmentConfig(background_prob=1.0, recolour_prob=0.0, colour_match=0.0, feather_px=FEATHER)
    inside, _ = _distances(mask)
    far_in = inside > FEATHER + 0.5
    o = augment_frame(image, mask, np.random.default_rng(2), plain)
    assert np.array_equal(o[far_in], image[far_in])


def test_augment_frame_uses_exemplars(tmp_path):
    for i in range(2):
        cv2.imwrite(str(tmp_path / f"bg{i}.png"), np.full((60, 80, 3), 50 + 100 * i, np.uint8))
    exemplars = load_exemplars(tmp_path, (H, W))
    image, mask = _scene()
    cfg = AugmentConfig(background_prob=1.0, recolour_prob=0.0, exemplar_prob=1.0, colour_match=0.0)
    _, outside = _distances(mask)
    o = augment_frame(image, mask, np.random.default_rng(0), cfg, exemplars)
    far_out = outside > cfg.feather_px + 0.5
    assert np.unique(o[far_out]).tolist() in ([50], [150])


def test_augment_frame_is_fast():
    image, mask = _scene()
    cfg = AugmentConfig(recolour_prob=0.5, texture_prob=0.5)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(50):
        augment_frame(image, mask, rng, cfg)
    assert (time.perf_counter() - start) / 50 < 0.02  # ~1 ms on 2 cores; a loose bound against regressions


def test_extra_frames_ratio():
    rng = np.random.default_rng(0)
    assert extra_frames(0.0, rng) == 0 and extra_frames(2.0, rng) == 2
    draws = [extra_frames(1.25, rng) for _ in range(4000)]
    assert set(draws) == {1, 2} and np.mean(draws) == pytest.approx(1.25, abs=0.03)


# --- exemplars --------------------------------------------------------------------------------------


def test_load_exemplars_reads_rgb_and_covers_size(tmp_path):
    red = np.zeros((40, 50, 3), np.uint8)
    red[..., 0] = 255  # RGB red
    cv2.imwrite(str(tmp_path / "a_red.png"), cv2.cvtColor(red, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(tmp_path / "b_grey.png"), np.full((300, 200), 90, np.uint8))  # single-channel file
    (tmp_path / "notes.txt").write_text("not an image")
    ex = load_exemplars(tmp_path, (H, W))
    assert len(ex) == 2
    assert ex[0].dtype == np.uint8 and ex[0].ndim == 3 and ex[0].shape[2] == 3
    assert np.all(ex[0][..., 0] == 255) and np.all(ex[0][..., 1:] == 0)
    for e in ex:
        assert e.shape[0] >= 1.5 * H - 1 and e.shape[1] >= 1.5 * W - 1
    assert [e.tobytes() for e in ex] == [e.tobytes() for e in load_exemplars(tmp_path, (H, W))]


def test_load_exemplars_errors(tmp_path):
    with pytest.raises(ValueError, match="augment.exemplar_dir"):
        load_exemplars(tmp_path / "missing", (H, W))
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(ValueError, match="augment.exemplar_dir.*no images"):
        load_exemplars(tmp_path, (H, W))
    (tmp_path / "broken.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="broken.png"):
        load_exemplars(tmp_path, (H, W))


# --- bad input --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, setting",
    [
        ({"ratio": -0.5}, "augment.ratio"),
        ({"ratio": float("inf")}, "augment.ratio"),
        ({"recolour_prob": 1.5}, "augment.recolour_prob"),
        ({"feather_px": -1}, "augment.feather_px"),
        ({"max_hue_shift_deg": 200.0}, "augment.max_hue_shift_deg"),
        ({"exemplar_dir": "/nonexistent/exemplars"}, "augment.exemplar_dir"),
    ],
)
def test_bad_settings_name_the_setting(kwargs, setting):
    cfg = AugmentConfig(**kwargs)
    with pytest.raises(ValueError, match=setting):
        validate_augment_config(cfg)
    image, mask = _scene()
    with pytest.raises(ValueError, match=setting):
        augment_frame(image, mask, np.random.default_rng(0), cfg)


def test_bad_shapes_raise():
    image, mask = _scene()
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="mask"):
        composite_object(image, mask[:-1], image, FEATHER)
    with pytest.raises(ValueError, match="background"):
        composite_object(image, mask, image[:, :-1], FEATHER)
    with pytest.raises(ValueError, match="mask"):
        recolour_object(image, mask[:, :-1], rng)
    with pytest.raises(ValueError, match="mask"):
        augment_frame(image, mask[None], rng, AugmentConfig())
    with pytest.raises(ValueError, match="image"):
        augment_frame(image.astype(np.float32), mask, rng, AugmentConfig())
    with pytest.raises(ValueError, match="mask is empty"):
        augment_frame(image, np.zeros_like(mask), rng, AugmentConfig())
    with pytest.raises(ValueError, match="augment.ratio"):
        extra_frames(-1.0, rng)


def test_augment_episode_images_keeps_one_look_and_the_labels_frames():
    from data.segment.layout import EpisodeSegments, Subtask

    image, mask = _scene()
    T = 6
    frames = np.repeat(image[None], T, axis=0)
    ids = np.repeat((mask.astype(np.uint8) * 3)[None], T, axis=0)
    ids[4:] = 0  # the object is gone in the last frames: those stay as they are
    subs = [Subtask(0, "grasp", "grasp the red cube", 0, T - 1, target_id=3, relevant_ids=[3])]
    ep = EpisodeSegments(0, T, "x", subs, [{"instance_id": 3, "name": "red cube"}], "labels")
    images = {"observation.images.top": frames, "observation.images.wrist": frames}
    cfg = AugmentConfig(ratio=1.0)
    out = augment_episode_images(images, {"top": ids}, ep, ["top"], np.random.default_rng(0), cfg)
    top = out["observation.images.top"]
    assert out["observation.images.wrist"] is frames and top.shape == frames.shape
    assert all(np.array_equal(top[t], top[0]) for t in range(4))  # same frame in, same look out
    assert not np.array_equal(top[0], frames[0])
    assert np.array_equal(top[4:], frames[4:])
    assert np.array_equal(images["observation.images.top"], frames)  # inputs untouched
    again = augment_episode_images(images, {"top": ids}, ep, ["top"], np.random.default_rng(0), cfg)
    assert np.array_equal(again["observation.images.top"], top)
    with pytest.raises(ValueError, match="camera 'side'"):
        augment_episode_images(images, {"top": ids}, ep, ["side"], np.random.default_rng(0), cfg)
