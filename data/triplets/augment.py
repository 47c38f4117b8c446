"""Object-level appearance augmentation (paper 002 §3.3): extra frames that keep the task-relevant
object(s) where they are and change what surrounds them, or the object's own look.

The paper composites the object onto randomised backgrounds with matting and colour matching, and adds
web-retrieved exemplars; here backgrounds are procedural (flat, gradient, noise, checker) or random crops
of images in a local folder the user points to (``AugmentConfig.exemplar_dir``; nothing is downloaded).
The object is never moved or resized, so each extra frame keeps its source frame's instruction and
action labels exactly. Every random choice comes from the ``rng`` passed in: same rng state, same frame.

    exemplars = load_exemplars(cfg.exemplar_dir, (96, 128)) if cfg.exemplar_dir else None
    for _ in range(extra_frames(cfg.ratio, rng)):
        new = augment_frame(image, relevant_mask, rng, cfg, exemplars)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from data.keys import image_key
from data.segment.layout import EpisodeSegments
from data.triplets.sample_augment import random_background as procedural_background

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".webp")
# Width (px) of the ring around the mask whose colour statistics stand for the object's surroundings.
RING_PX = 6
# Bounds of the luminance gain of colour matching: a black or white background must not turn the object
# black or white.
GAIN_RANGE = (0.7, 1.4)


@dataclass
class AugmentConfig:
    """Settings of appearance augmentation (used by the triplets stage; off by default)."""

    # Extra augmented frames per original frame; fractional values add one more with that probability
    # (0.5 = every other frame on average). 0 = off.
    ratio: float = 0.0
    # A local folder of background / texture images (png, jpg, jpeg, bmp, webp); None = procedural only.
    exemplar_dir: str | None = None
    # When exemplars are loaded: probability that a background is a crop of one (else procedural).
    exemplar_prob: float = 0.5
    # Half-width (px) of the soft edge of the object mask, centred on the mask boundary. Ground-truth
    # masks are exact but the rendered edge pixels are mixtures of object and table; 0 = hard edge.
    feather_px: int = 2
    # Probability that the object is put on a new background (at least one change is always made).
    background_prob: float = 0.8
    # Strength (0..1) of colour matching: the object's light is scaled by the brightness ratio of the new
    # background to its old surroundings, this much of the way (0 = the pixels are pasted unchanged).
    colour_match: float = 0.5
    # Probability of a hue jitter of the object, and its largest shift in degrees. Kept small by default:
    # instructions name colours ("the red cube"), and a large shift would turn the red cube orange or
    # blue under an unchanged instruction. Raise it for data whose instructions name no colours.
    recolour_prob: float = 0.3
    max_hue_shift_deg: float = 12.0
    # Probability of a texture overlay on the object (luminance only, so the colour name still holds),
    # and its strength (0..1).
    texture_prob: float = 0.2
    texture_strength: float = 0.35


def validate_augment_config(cfg: AugmentConfig) -> None:
    """Raises ValueError naming the setting (``augment.<name>``) and what is allowed."""
    if not (isinstance(cfg.ratio, int | float) and math.isfinite(cfg.ratio) and cfg.ratio >= 0):
        raise ValueError(f"triplets.augment.ratio={cfg.ratio!r} must be a finite number >= 0 (0 = off)")
    for name in ("exemplar_prob", "background_prob", "colour_match", "recolour_prob", "texture_prob",
                 "texture_strength"):
        value = getattr(cfg, name)
        if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
            raise ValueError(f"triplets.augment.{name}={value!r} must be in [0, 1]")
    if not isinstance(cfg.feather_px, int) or isinstance(cfg.feather_px, bool) or cfg.feather_px < 0:
        raise ValueError(f"triplets.augment.feather_px={cfg.feather_px!r} must be an integer >= 0")
    if not (isinstance(cfg.max_hue_shift_deg, int | float) and 0.0 <= cfg.max_hue_shift_deg <= 180.0):
        raise ValueError(f"triplets.augment.max_hue_shift_deg={cfg.max_hue_shift_deg!r} must be in [0, 180]")
    if cfg.exemplar_dir is not None and not Path(cfg.exemplar_dir).is_dir():
        raise ValueError(f"triplets.augment.exemplar_dir={cfg.exemplar_dir!r} is not a folder")


def extra_frames(ratio: float, rng: np.random.Generator) -> int:
    """How many augmented frames to make for one original frame: floor(ratio), plus one with
    probability frac(ratio)."""
    if not (math.isfinite(ratio) and ratio >= 0):
        raise ValueError(f"triplets.augment.ratio={ratio!r} must be a finite number >= 0")
    whole = int(math.floor(ratio))
    return whole + int(rng.random() < ratio - whole)


def _check_pair(image: np.ndarray, mask: np.ndarray, name: str = "image") -> None:
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"{name}: expected (H, W, 3) uint8, got {image.dtype} {image.shape}")
    if mask.shape != image.shape[:2]:
        raise ValueError(f"mask: shape {mask.shape} does not match {name} (H, W) = {image.shape[:2]}")


def _as_bool_mask(mask: np.ndarray) -> np.ndarray:
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ValueError(f"mask: expected (H, W), got {mask.shape}")
    return mask.astype(bool, copy=False)


def feather_alpha(mask: np.ndarray, feather_px: int) -> np.ndarray:
    """Soft alpha (H, W) float32 in [0, 1] of a (H, W) bool mask: 1 where a pixel is more than
    ``feather_px`` px inside the boundary, 0 where more than ``feather_px`` px outside, a linear ramp
    of the signed distance to the boundary in between (0.5 at the boundary). 0 = the mask itself."""
    mask = _as_bool_mask(mask)
    if feather_px < 0:
        raise ValueError(f"feather_px={feather_px} must be >= 0")
    if feather_px == 0 or not mask.any() or mask.all():
        return mask.astype(np.float32)
    m8 = mask.astype(np.uint8)
    # Euclidean distance from each pixel centre to the nearest pixel of the other side; the boundary lies
    # half a pixel before that, hence the -0.5 (the two pixels astride the boundary get ±0.5).
    inside = cv2.distanceTransform(m8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    outside = cv2.distanceTransform(1 - m8, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    signed = np.where(mask, inside - 0.5, 0.5 - outside)
    return np.clip(0.5 + signed / (2.0 * feather_px), 0.0, 1.0).astype(np.float32)


def _linear(image: np.ndarray) -> np.ndarray:
    """sRGB uint8 (or float 0..255) → linear-light float32 in 0..1."""
    c = np.asarray(image, dtype=np.float32) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def _srgb(linear: np.ndarray) -> np.ndarray:
    """Linear-light 0..1 → sRGB float32 in 0..255 (clipped to the gamut)."""
    c = np.clip(linear, 0.0, 1.0)
    return (255.0 * np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)).astype(np.float32)


def _luminance(image: np.ndarray, where: np.ndarray) -> float:
    lin = _linear(image[where])
    return float((lin @ np.array([0.2126, 0.7152, 0.0722], np.float32)).mean())  # Rec. 709 Y


def colour_match_gain(image: np.ndarray, mask: np.ndarray, background: np.ndarray, strength: float = 0.5) -> float:
    """Light-intensity gain that carries the object from its old surroundings to the new background:
    linear RGB' = gain * linear RGB, gain = 1 + strength * (clip(Y_new / Y_old, GAIN_RANGE) - 1), Y the
    mean luminance of a ring of RING_PX px around the mask in ``image`` (old) and ``background`` (new).

    Why this and not a Reinhard transfer (matching LAB mean and std of all channels): the object's
    colour is its identity (the instruction says "red cube") and Reinhard would pull it towards the
    background's colour. A scale of linear light is what a brighter or dimmer lamp does: the object's
    chromaticity and shading pattern are kept, only its brightness follows the scene, and a bright object
    on a dark scene (or the reverse) is what makes a composite look pasted. The clip and ``strength`` < 1
    hedge that background albedo and light cannot be told apart: a black cloth is not a dark room.
    """
    mask = _as_bool_mask(mask)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * RING_PX + 1, 2 * RING_PX + 1))
    ring = cv2.dilate(mask.astype(np.uint8), kernel).astype(bool) & ~mask
    if strength == 0 or not ring.any():
        return 1.0
    ratio = _luminance(background, ring) / max(_luminance(image, ring), 1e-4)
    return 1.0 + strength * (float(np.clip(ratio, *GAIN_RANGE)) - 1.0)


def apply_luminance_gain(image: np.ndarray, gain: float) -> np.ndarray:
    """(H, W, 3) float32 sRGB in 0..255 of ``image`` (H, W, 3) uint8 with its linear light scaled by
    ``gain`` (clipped to the gamut); gain 1 returns the pixels unchanged exactly."""
    if gain == 1.0:
        return image.astype(np.float32)
    return _srgb(gain * _linear(image))


def _blend(front: np.ndarray, back: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    a = alpha[..., None]
    out = a * front.astype(np.float32) + (1.0 - a) * back.astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def composite_object(image: np.ndarray, mask: np.ndarray, background: np.ndarray, feather_px: int = 2,
                     colour_match: float = 0.5) -> np.ndarray:
    """The masked object(s) of ``image`` on ``background``, soft-edged and colour matched.

    image, background: (H, W, 3) uint8; mask: (H, W) bool (the task-relevant set). Returns (H, W, 3)
    uint8 = rint(alpha * M(image) + (1 - alpha) * background), alpha = feather_alpha(mask, feather_px),
    M = apply_luminance_gain(., colour_match_gain(image, mask, background, colour_match)). So pixels with
    alpha 1 (more than feather_px inside) are rint(M(image)): the original under a brighter or dimmer
    light, chromaticity kept; pixels with alpha 0 are the background exactly.
    """
    mask = _as_bool_mask(mask)
    _check_pair(image, mask)
    _check_pair(background, mask, "background")
    gain = colour_match_gain(image, mask, background, colour_match)
    return _blend(apply_luminance_gain(image, gain), background, feather_alpha(mask, feather_px))


def random_background(rng: np.random.Generator, shape: tuple[int, ...], exemplars: list[np.ndarray] | None = None,
                      exemplar_prob: float = 0.5) -> np.ndarray:
    """A random (H, W, 3) uint8 background for ``shape`` = (H, W) or (H, W, 3): with probability
    ``exemplar_prob`` (when exemplars are given) a random crop of one (random flip), else one of
    data.triplets.sample_augment.BACKGROUNDS: flat colour, gradient, smooth noise, checker."""
    h, w = int(shape[0]), int(shape[1])
    if exemplars and rng.random() < exemplar_prob:
        src = exemplars[int(rng.integers(len(exemplars)))]
        if src.shape[0] < h or src.shape[1] < w:
            src = _cover(src, (h, w), 1.0)
        y0 = int(rng.integers(src.shape[0] - h + 1))
        x0 = int(rng.integers(src.shape[1] - w + 1))
        crop = src[y0:y0 + h, x0:x0 + w]
        return np.ascontiguousarray(crop[:, ::-1] if rng.random() < 0.5 else crop)
    # The procedural kinds are the training set's (sample_augment.py): one implementation, a tiny random image
    # resized; this stage writes into what it gets, hence the copy.
    return np.ascontiguousarray(procedural_background(rng, (h, w)))


def _pattern(rng: np.random.Generator, shape: tuple[int, int], exemplars: list[np.ndarray] | None) -> np.ndarray:
    """(H, W) float32 texture in [0, 1]: the luminance of a random background, stretched to full range."""
    bg = random_background(rng, shape, exemplars, exemplar_prob=0.5)
    t = cv2.cvtColor(bg, cv2.COLOR_RGB2GRAY).astype(np.float32)
    lo, hi = float(t.min()), float(t.max())
    if hi - lo < 1.0:  # a flat background has no texture: use stripes instead
        yy, xx = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float32)
        period = rng.uniform(4, 12)
        return 0.5 + 0.5 * np.sin(2 * np.pi * (xx + yy) / period).astype(np.float32)
    return (t - lo) / (hi - lo)


def recolour_object(image: np.ndarray, mask: np.ndarray, rng: np.random.Generator, feather_px: int = 2,
                    max_hue_shift_deg: float = 12.0, texture_prob: float = 0.0, texture_strength: float = 0.35,
                    exemplars: list[np.ndarray] | None = None) -> np.ndarray:
    """A recoloured / textured variant of the masked object(s), shading kept; the rest of the image kept.

    image: (H, W, 3) uint8; mask: (H, W) bool. The object's hue (HSV) is shifted by a random angle in
    [-max_hue_shift_deg, max_hue_shift_deg] with saturation and value unchanged (so shading stays);
    with probability ``texture_prob`` its value is further modulated by a random pattern,
    V' = V * (1 + texture_strength * (2 P - 1)). Blended in with feather_alpha(mask, feather_px): pixels
    with alpha 0 are unchanged exactly. Returns (H, W, 3) uint8.
    """
    mask = _as_bool_mask(mask)
    _check_pair(image, mask)
    hsv = cv2.cvtColor(image.astype(np.float32) / 255.0, cv2.COLOR_RGB2HSV)  # H in degrees 0..360
    shift = rng.uniform(-max_hue_shift_deg, max_hue_shift_deg)
    hsv[..., 0] = np.mod(hsv[..., 0] + shift, 360.0)
    if rng.random() < texture_prob:
        p = _pattern(rng, mask.shape, exemplars)
        hsv[..., 2] = np.clip(hsv[..., 2] * (1.0 + texture_strength * (2.0 * p - 1.0)), 0.0, 1.0)
    new = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB) * 255.0
    return _blend(new, image, feather_alpha(mask, feather_px))


def augment_frame(image: np.ndarray, mask: np.ndarray, rng: np.random.Generator, cfg: AugmentConfig,
                  exemplars: list[np.ndarray] | None = None) -> np.ndarray:
    """One augmented (H, W, 3) uint8 frame of ``image`` (H, W, 3) uint8 around ``mask`` (H, W) bool
    (the task-relevant set): recolour with ``cfg.recolour_prob`` (texture inside with
    ``cfg.texture_prob``), new background with ``cfg.background_prob``; if neither was drawn, a new
    background (an extra frame identical to its source would add nothing). An empty mask raises: the
    caller counts such frames (the object is not visible) instead of making pure-background frames."""
    validate_augment_config(cfg)
    mask = _as_bool_mask(mask)
    _check_pair(image, mask)
    if not mask.any():
        raise ValueError("mask is empty: no task-relevant pixels to augment around")
    recolour = rng.random() < cfg.recolour_prob
    background = rng.random() < cfg.background_prob or not recolour
    out = image
    if recolour:
        out = recolour_object(out, mask, rng, cfg.feather_px, cfg.max_hue_shift_deg, cfg.texture_prob,
                              cfg.texture_strength, exemplars)
    if background:
        bg = random_background(rng, image.shape, exemplars, cfg.exemplar_prob)
        # The gain is read in the ring around the mask, which recolouring touched at most in its feather band.
        out = composite_object(out, mask, bg, cfg.feather_px, cfg.colour_match)
    return out


def augment_episode_images(images: Mapping[str, np.ndarray], masks: Mapping[str, np.ndarray],
                           episode: EpisodeSegments, cameras: Sequence[str], rng: np.random.Generator,
                           cfg: AugmentConfig, exemplars: list[np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """An augmented copy of one episode's camera frames, for an extra episode with the same labels.

    images: image key (``observation.images.<cam>``) → (T, H, W, 3) uint8; masks: camera → (T, H, W)
    instance ids; cameras: the cameras to augment (others are passed through). At frame t the mask is
    the task-relevant set of the sub-task running then (``relevant_ids``, else its target). One look
    (background, hue shift, texture) is drawn per camera and kept for the whole episode: a background
    that changed every frame would flicker, which no real scene does and video codecs encode badly.
    Frames whose relevant set has no pixels, or that lie in no sub-task, are kept as they are (the
    segment quality checks already flag empty masks). Returns a new dict; the inputs are not modified.
    """
    out = dict(images)
    for cam in cameras:
        key = image_key(cam)
        if key not in images or cam not in masks:
            raise ValueError(f"episode {episode.episode_index}: camera '{cam}' needs images under '{key}' and "
                             f"masks; have images {sorted(images)}, masks {sorted(masks)}")
        frames, ids = images[key], masks[cam]
        if ids.shape != frames.shape[:3]:
            raise ValueError(f"episode {episode.episode_index}: masks for '{cam}' are {ids.shape}, images under "
                             f"'{key}' {frames.shape}")
        look = int(rng.integers(2**63))
        new = frames.copy()
        for t in range(len(frames)):
            try:
                sub = episode.subtask_at(t)
            except IndexError:
                continue
            mask = np.isin(ids[t], sub.relevant_ids or [sub.target_id])
            if mask.any():
                # The same seed every frame: the same draws, hence the same look across the episode.
                new[t] = augment_frame(frames[t], mask, np.random.default_rng(look), cfg, exemplars)
        out[key] = new
    return out


def _cover(image: np.ndarray, size: tuple[int, int], scale: float) -> np.ndarray:
    """``image`` resized (aspect kept) so that it covers ``scale`` x (H, W)."""
    h, w = size
    f = max(scale * h / image.shape[0], scale * w / image.shape[1])
    new = (max(w, round(image.shape[1] * f)), max(h, round(image.shape[0] * f)))
    interp = cv2.INTER_AREA if f < 1 else cv2.INTER_LINEAR
    return cv2.resize(image, new, interpolation=interp)


def load_exemplars(directory: str | Path, size: tuple[int, int], scale: float = 1.5) -> list[np.ndarray]:
    """RGB uint8 images of ``directory`` (files ending in IMAGE_EXTENSIONS, sorted by name), each resized
    with its aspect kept to cover ``scale`` x ``size`` = (H, W), so random crops of (H, W) show a part of
    the image rather than all of it. Raises ValueError naming ``augment.exemplar_dir`` when the folder
    is missing or holds no readable image."""
    root = Path(directory)
    if not root.is_dir():
        raise ValueError(f"triplets.augment.exemplar_dir={str(directory)!r} is not a folder")
    files = sorted(p for p in root.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_EXTENSIONS)
    if not files:
        raise ValueError(f"triplets.augment.exemplar_dir={str(directory)!r} holds no images; allowed extensions: "
                         f"{', '.join(IMAGE_EXTENSIONS)}")
    out = []
    for path in files:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)  # grey and RGBA files come back as 3-channel BGR
        if bgr is None:
            raise ValueError(f"triplets.augment.exemplar_dir={str(directory)!r}: cannot read image {path.name}")
        out.append(np.ascontiguousarray(_cover(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), size, scale)))
    return out
