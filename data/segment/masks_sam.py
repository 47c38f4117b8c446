"""`masks=sam`: segment-anything's `SamPredictor` on keyframes, OpenCV propagation in between.

The image encoder is the cost (~14 s per frame with vit_b on our CPU), so `set_image` runs only on keyframes:
every `sam.keyframe_stride`-th frame plus the frames a prompt starts on, and only once some object is being
tracked. Encoder calls per camera and episode = len(keyframes(T, stride, prompt frames)), i.e.
ceil(T / stride) when every prompt is at frame 0. Between keyframes masks are propagated (propagate.py); at
a keyframe each object is re-prompted with the box of its propagated mask (or its prompt on the prompt
frame), and of SAM's three candidate masks the one overlapping the propagated mask most is kept, if that
IoU reaches `sam.min_iou` (else the propagated mask stays and the frame is flagged `sam_rejected`).

Prompt file (`sam.prompts`, JSON):

    {"prompts": [
        {"episode": 0,            # episode index, or null = every episode
         "camera": "top",         # camera name (observation.images.<camera>)
         "instance_id": 1,        # 1..255, the id written into the masks
         "name": "red cube",      # optional; names the object in instructions
         "frame": 0,              # optional, default 0: the frame the box/points describe
         "box": [x0, y0, x1, y1], # optional: pixels, x right, y down, x1/y1 exclusive
         "points": [[x, y]],      # optional: pixels
         "point_labels": [1]}     # optional: 1 = on the object, 0 = background; default all 1
    ]}

Each entry needs a box or points. Without a prompt file the boxes of the source's own masks at frame 0
(sim ground truth, or a dataset_key mask) prompt every instance seen there.

Model: vit_b / vit_l / vit_h are built with segment-anything's builders *without* a checkpoint, then
`sam.checkpoint` is read with `torch.load(weights_only=True)` and loaded with `load_state_dict` (no pickled
code runs). `tiny` builds a randomly initialised SAM from the same blocks (ImageEncoderViT, PromptEncoder,
MaskDecoder, TwoWayTransformer) with tiny dimensions; its masks are meaningless, its shapes are real.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from data.segment.config import SamConfig, SegmentConfigError
from data.segment.layout import QualityFlag
from data.segment.propagate import box_mask, box_of, iou, propagate

# --------------------------------------------------------------------------- model


def build_tiny_sam(seed: int = 0):
    """A ~0.1M-parameter SAM (64 px input, 8 px patches) built from segment-anything's own modules."""
    import torch
    from segment_anything.modeling import ImageEncoderViT, MaskDecoder, PromptEncoder, Sam, TwoWayTransformer

    image_size, patch, dim = 64, 8, 16
    torch.manual_seed(seed)
    sam = Sam(
        image_encoder=ImageEncoderViT(
            img_size=image_size, patch_size=patch, embed_dim=dim, depth=2, num_heads=2, mlp_ratio=2.0,
            out_chans=dim, qkv_bias=True, norm_layer=partial(torch.nn.LayerNorm, eps=1e-6),
            use_rel_pos=True, window_size=4, global_attn_indexes=(1,),
        ),
        prompt_encoder=PromptEncoder(
            embed_dim=dim, image_embedding_size=(image_size // patch, image_size // patch),
            input_image_size=(image_size, image_size), mask_in_chans=4,
        ),
        mask_decoder=MaskDecoder(
            num_multimask_outputs=3,
            transformer=TwoWayTransformer(depth=1, embedding_dim=dim, mlp_dim=32, num_heads=2),
            transformer_dim=dim, iou_head_depth=2, iou_head_hidden_dim=16,
        ),
        pixel_mean=[123.675, 116.28, 103.53],
        pixel_std=[58.395, 57.12, 57.375],
    )
    return sam.eval()


def build_sam(cfg: SamConfig, seed: int = 0):
    """The configured SAM on `cfg.device`, weights from `cfg.checkpoint` if given."""
    import torch
    from segment_anything import sam_model_registry

    checkpoint = Path(cfg.checkpoint) if cfg.checkpoint else None
    if checkpoint is None and cfg.model_type != "tiny":
        raise SegmentConfigError(f"segment.sam.checkpoint is required for segment.sam.model_type={cfg.model_type} "
                                 "(a segment-anything .pth file); only `tiny` runs without one")
    if checkpoint is not None and not checkpoint.is_file():
        raise SegmentConfigError(f"segment.sam.checkpoint={str(checkpoint)!r} is not a file")
    model = build_tiny_sam(seed) if cfg.model_type == "tiny" else sam_model_registry[cfg.model_type](checkpoint=None)
    if checkpoint is not None:
        state = torch.load(checkpoint, map_location="cpu", weights_only=True)
        try:
            model.load_state_dict(state)
        except RuntimeError as err:
            first = str(err).splitlines()[0]
            raise SegmentConfigError(f"segment.sam.checkpoint={str(checkpoint)!r} does not fit "
                                     f"segment.sam.model_type={cfg.model_type}: {first}") from err
    return model.to(cfg.device).eval()


# --------------------------------------------------------------------------- prompts


@dataclass
class Prompt:
    instance_id: int
    frame: int = 0
    box: list[float] | None = None
    points: list[list[float]] | None = None
    point_labels: list[int] | None = None
    name: str | None = None

    def prior(self, shape: tuple[int, int]) -> np.ndarray:
        """What the prompt says the mask is: its box, or a small square around each point."""
        if self.box is not None:
            return box_mask(self.box, shape)
        out = np.zeros(shape, dtype=bool)
        for x, y in self.points or []:
            out |= box_mask([x - 2, y - 2, x + 3, y + 3], shape)
        return out


@dataclass
class PromptBook:
    """Prompts by (episode, camera); entries with episode None apply to every episode."""

    entries: list[tuple[int | None, str, Prompt]] = field(default_factory=list)

    def get(self, episode: int, camera: str) -> dict[int, Prompt]:
        out: dict[int, Prompt] = {}
        for ep, cam, prompt in self.entries:  # episode-specific entries override the catch-all ones
            if cam == camera and ep is None:
                out[prompt.instance_id] = prompt
        for ep, cam, prompt in self.entries:
            if cam == camera and ep == episode:
                out[prompt.instance_id] = prompt
        return out

    def names(self) -> dict[int, str]:
        return {p.instance_id: p.name for _, _, p in self.entries if p.name}


def load_prompts(path: str | Path) -> PromptBook:
    path = Path(path)
    if not path.is_file():
        raise SegmentConfigError(f"segment.sam.prompts={str(path)!r} is not a file")
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise SegmentConfigError(f"segment.sam.prompts={str(path)!r} is not JSON: {err}") from err
    if not isinstance(raw, dict) or not isinstance(raw.get("prompts"), list):
        raise SegmentConfigError(f"segment.sam.prompts={str(path)!r} must be an object with a list 'prompts'")
    book = PromptBook()
    for n, entry in enumerate(raw["prompts"]):
        where = f"segment.sam.prompts={str(path)!r}, entry {n}"
        if not isinstance(entry, dict) or "camera" not in entry or "instance_id" not in entry:
            raise SegmentConfigError(f"{where}: needs 'camera' and 'instance_id'")
        inst = entry["instance_id"]
        if not isinstance(inst, int) or not 1 <= inst <= 255:
            raise SegmentConfigError(f"{where}: instance_id={inst!r} must be an integer in 1..255")
        box, points = entry.get("box"), entry.get("points")
        if box is None and not points:
            raise SegmentConfigError(f"{where}: needs a 'box' [x0, y0, x1, y1] or 'points' [[x, y], ...]")
        if box is not None and (len(box) != 4 or not (box[0] < box[2] and box[1] < box[3])):
            raise SegmentConfigError(f"{where}: box={box!r} must be [x0, y0, x1, y1] with x0 < x1, y0 < y1")
        labels = entry.get("point_labels")
        if points and labels is not None and len(labels) != len(points):
            raise SegmentConfigError(f"{where}: point_labels has {len(labels)} entries for {len(points)} points")
        episode = entry.get("episode")
        book.entries.append((None if episode is None else int(episode), str(entry["camera"]), Prompt(
            instance_id=inst, frame=int(entry.get("frame", 0)), box=box, points=points,
            point_labels=labels, name=entry.get("name"))))
    return book


def prompts_from_masks(masks: np.ndarray) -> dict[int, Prompt]:
    """Box prompts at frame 0 for every instance of a (T, H, W) id mask that is visible there."""
    out = {}
    for inst in np.unique(masks[0]):
        if inst:
            out[int(inst)] = Prompt(instance_id=int(inst), frame=0, box=box_of(masks[0] == inst).tolist())
    return out


# --------------------------------------------------------------------------- keyframes and tracking


def keyframes(length: int, stride: int, prompt_frames: list[int]) -> list[int]:
    """Frames the encoder runs on: every `stride`-th frame from the first prompt on, plus the prompt frames."""
    active = [f for f in prompt_frames if 0 <= f < length]
    if not active:
        return []
    first = min(active)
    return sorted({t for t in range(0, length, stride) if t >= first} | set(active))


@dataclass
class SamRun:
    """Masks of one camera of one episode: (T, H, W) uint8, how many encoder calls it took, and flags."""

    masks: np.ndarray
    encoder_calls: int
    keyframes: list[int]
    flags: list[QualityFlag]


class SamSegmenter:
    def __init__(self, cfg: SamConfig, seed: int = 0):
        from segment_anything import SamPredictor

        self.cfg = cfg
        self.predictor = SamPredictor(build_sam(cfg, seed))
        self.encoder_calls = 0

    def _encode(self, image: np.ndarray) -> None:
        import torch

        with torch.inference_mode():
            self.predictor.set_image(image)
        self.encoder_calls += 1

    def _predict(self, prompt_box: np.ndarray | None, prompt: Prompt | None) -> np.ndarray:
        """(3, H, W) bool candidate masks for a box and/or points."""
        import torch

        points = labels = None
        if prompt is not None and prompt.points:
            points = np.asarray(prompt.points, dtype=np.float32)
            labels = np.asarray(prompt.point_labels or [1] * len(points), dtype=np.int64)
        with torch.inference_mode():
            masks, _, _ = self.predictor.predict(point_coords=points, point_labels=labels, box=prompt_box,
                                                 multimask_output=True)
        return masks.astype(bool)

    def segment(self, images: np.ndarray, prompts: dict[int, Prompt], episode: int, camera: str) -> SamRun:
        """images: (T, H, W, 3) uint8."""
        length, h, w = images.shape[:3]
        out = np.zeros((length, h, w), dtype=np.uint8)
        frames = keyframes(length, self.cfg.keyframe_stride, [p.frame for p in prompts.values()])
        keyset = set(frames)
        calls_before = self.encoder_calls
        flags: list[QualityFlag] = []
        tracks: dict[int, np.ndarray] = {}
        for t in range(length):
            if t > 0 and tracks:
                tracks = propagate(images[t - 1], images[t], tracks, self.cfg.propagation)
            if t in keyset:
                self._encode(images[t])
                for inst, prompt in sorted(prompts.items()):
                    if prompt.frame > t:
                        continue
                    starting = prompt.frame == t
                    prior = prompt.prior((h, w)) if starting else tracks.get(inst)
                    if prior is None or not prior.any():
                        continue  # lost: the quality checks flag the empty mask
                    box = np.asarray(prompt.box, np.float32) if starting and prompt.box is not None else box_of(prior)
                    candidates = self._predict(box, prompt if starting else None)
                    scores = [iou(c, prior) for c in candidates]
                    best = int(np.argmax(scores))
                    if scores[best] >= self.cfg.min_iou:
                        tracks[inst] = candidates[best]
                    else:
                        tracks[inst] = prior
                        flags.append(QualityFlag(episode, t, camera, inst, "sam_rejected",
                                                 f"best SAM mask IoU {scores[best]:.2f} with the propagated mask < "
                                                 f"sam.min_iou={self.cfg.min_iou}; kept the propagated mask"))
            for inst in sorted(tracks):  # higher ids drawn last, the same order every frame
                out[t][tracks[inst]] = inst
        calls = self.encoder_calls - calls_before
        assert calls == len(frames), (calls, len(frames))
        return SamRun(out, calls, frames, flags)

