"""`masks=sam` with a tiny randomly initialised SAM: shapes, keyframe logic, propagation, checkpoints."""

import json
import math

import numpy as np
import pytest
import torch

from data.segment import SamConfig, SegmentConfig, SegmentConfigError, segment_dataset
from data.segment.layout import read_episode_masks, read_segments
from data.segment.masks_sam import SamSegmenter, build_sam, build_tiny_sam, keyframes, load_prompts
from data.segment.propagate import box_of, propagate


def test_tiny_sam_end_to_end_keyframes(tabletop, tmp_path):
    """Prompts from the ground truth's frame-0 boxes; the encoder runs ceil(T / stride) times per camera."""
    root = tabletop("pick_place")
    stride = 7
    cfg = SegmentConfig(masks="sam", sam=SamConfig(model_type="tiny", keyframe_stride=stride))
    summary = segment_dataset(tmp_path / "seg", cfg, root, debug=True)
    episodes = read_segments(tmp_path / "seg")
    expected = sum(math.ceil(ep.length / stride) for ep in episodes) * len(summary["cameras"])
    print(
        f"tiny SAM: {summary['sam_encoder_calls']} encoder calls for {summary['frames']} frames x "
        f"{len(summary['cameras'])} cameras (stride {stride})"
    )
    assert summary["sam_encoder_calls"] == expected
    assert summary["sam"]["encoder_calls_per_frame"] == pytest.approx(expected / (summary["frames"] * 2))
    for ep in episodes:
        masks = read_episode_masks(tmp_path / "seg", ep.episode_index)
        assert {cam: m.shape for cam, m in masks.items()} == {c: (ep.length, 96, 128) for c in ("top", "wrist")}
        assert all(m.dtype == np.uint8 for m in masks.values())


def test_keyframes_include_prompt_frames():
    assert keyframes(20, 5, [0]) == [0, 5, 10, 15]
    assert keyframes(20, 5, [3]) == [3, 5, 10, 15]  # nothing to track before the first prompt
    assert keyframes(20, 5, [25]) == []


def _translated_square(n=12, step=(3, 1), textured=False):
    rng = np.random.default_rng(0)
    images, truth = [], []
    for t in range(n):
        img = (90 + rng.integers(0, 20, (96, 128, 3))).astype(np.uint8)
        x, y = 20 + step[0] * t, 30 + step[1] * t
        img[y : y + 20, x : x + 20] = rng.integers(100, 255, (20, 20, 3)) if textured else (200, 40, 40)
        m = np.zeros((96, 128), bool)
        m[y : y + 20, x : x + 20] = True
        images.append(img)
        truth.append(m)
    return np.stack(images), np.stack(truth)


# Box tracking is exact on a plain square; dense flow needs texture (a plain interior has no flow), so it is
# tested on a textured one, to within a pixel or two after 11 frames.
@pytest.mark.parametrize(
    "mode, textured, tol", [("track", False, 0), ("track", True, 0), ("flow", True, 2), ("translate", True, 2)]
)
def test_propagation_follows_a_translated_square(mode, textured, tol):
    images, truth = _translated_square(textured=textured)
    masks = {1: truth[0]}
    for t in range(1, len(images)):
        masks = propagate(images[t - 1], images[t], masks, mode)
    np.testing.assert_allclose(box_of(masks[1]), box_of(truth[-1]), atol=tol)
    assert abs(int(masks[1].sum()) - int(truth[-1].sum())) <= 0.1 * truth[-1].sum()


def test_sam_run_propagates_between_keyframes(tmp_path):
    """One keyframe (stride > T): every later mask is the propagated one, following the square."""
    images, truth = _translated_square()
    prompts_file = tmp_path / "prompts.json"
    prompts_file.write_text(
        json.dumps(
            {
                "prompts": [
                    {
                        "episode": None,
                        "camera": "top",
                        "instance_id": 1,
                        "box": box_of(truth[0]).tolist(),
                        "name": "red square",
                    }
                ]
            }
        )
    )
    book = load_prompts(prompts_file)
    # min_iou=1: SAM's (random) mask is never good enough, so the prompt box starts the track
    segmenter = SamSegmenter(SamConfig(model_type="tiny", keyframe_stride=100, min_iou=1.0))
    run = segmenter.segment(images, book.get(5, "top"), episode=5, camera="top")
    assert run.encoder_calls == 1 and run.keyframes == [0]
    assert [f.reason for f in run.flags] == ["sam_rejected"]
    np.testing.assert_array_equal(run.masks == 1, truth)
    assert book.names() == {1: "red square"}


def test_checkpoint_round_trip(tmp_path):
    model = build_tiny_sam(seed=1)
    path = tmp_path / "tiny.pth"
    torch.save(model.state_dict(), path)
    loaded = build_sam(SamConfig(model_type="tiny", checkpoint=str(path)), seed=2)  # other random init
    for name, value in model.state_dict().items():
        torch.testing.assert_close(loaded.state_dict()[name], value, rtol=0, atol=0)
    assert not torch.equal(
        build_tiny_sam(seed=2).state_dict()["mask_decoder.iou_token.weight"],
        model.state_dict()["mask_decoder.iou_token.weight"],
    )


def test_checkpoint_errors(tmp_path):
    with pytest.raises(SegmentConfigError, match="segment.sam.checkpoint is required for segment.sam.model_type=vit_b"):
        build_sam(SamConfig(model_type="vit_b"))
    with pytest.raises(SegmentConfigError, match="segment.sam.checkpoint='.*missing.pth' is not a file"):
        build_sam(SamConfig(model_type="tiny", checkpoint=str(tmp_path / "missing.pth")))
    wrong = tmp_path / "wrong.pth"
    torch.save({"nothing": torch.zeros(1)}, wrong)
    with pytest.raises(SegmentConfigError, match="does not fit segment.sam.model_type=tiny"):
        build_sam(SamConfig(model_type="tiny", checkpoint=str(wrong)))


def test_prompt_file_errors(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps({"prompts": [{"camera": "top", "instance_id": 1}]}))
    with pytest.raises(SegmentConfigError, match="entry 0: needs a 'box'"):
        load_prompts(path)
    path.write_text(json.dumps({"prompts": [{"camera": "top", "instance_id": 1, "box": [5, 5, 2, 9]}]}))
    with pytest.raises(SegmentConfigError, match=r"entry 0: box=\[5, 5, 2, 9\]"):
        load_prompts(path)
