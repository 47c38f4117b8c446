"""Per-sample augmentation of the fit training set (issue 25): what a frame looks like changes, never what it shows.

Paper 002 §3.3 keeps the task-relevant object and varies everything around it; stage=triplets does that by writing
extra episodes. Here it is done in memory, per training sample, from the instance masks the training set already
holds, so every epoch sees new looks and nothing is written. The operations (`fit.data.augment.ops`, applied in this
order, each to a sample with probability `fit.data.augment.prob`):

    background   the table, sky and distractors replaced by a random procedural background (flat, gradient,
                 smooth noise, checker); the sub-task's relevant objects and the robot are kept
    table        the table recoloured (random colour, often textured) with its shading and shadows kept; in a
                 share `robot_table` of them the colour is the robot's own (its mean colour in that frame), so
                 the gripper slot must find the gripper by its shape on a table of its tone. Why: under the
                 `table` preset's dark table the gripper slot's keypoint was 5-11 px off where the target's was
                 under 1 px (table 1's jitter cell): the grey gripper on a dark table is what no training frame
                 showed. The robot's colour is read from the training frame's own mask, never from a preset.
    distractors  the other objects recoloured, and up to `blobs` random blobs drawn on the table; a new colour is
                 never near the target's own hue (the instruction names it: "the red cube")
    lookalikes   the other movable objects of another shape recoloured to the target's own colour (shading
                 kept), so that the sample shows "the red cube" beside a red cylinder: the instruction's shape
                 word must be read, not only its colour. Why: the failed episodes' first estimate lands on an
                 object of the target's colour and another shape (scripts/diagnose_failures.py), and `background`
                 / `distractors` remove such look-alikes from the samples they touch. The look-alikes survive
                 `background` and `distractors` (they are kept and not recoloured away). Needs the objects' colour
                 and shape in stage=segment's output (the tabletop's collect writes them).
    photometric  the whole frame's exposure, contrast, white balance and a smooth light gradient (every camera
                 of a sample the same light; identity-keeping: the relative colours of objects survive)
    geometric    per camera a small rotation, scale, shift and perspective (a re-mounted camera); the focus masks
                 move with the pixels, the 3-D position targets do not (the objects did not move)

The three object-level operations need the instance masks of stage=segment (`keep` below); `photometric` and
`geometric` work on any dataset. The ranges are generic camera and illumination variation chosen here, never read
from the evaluation presets (data/sim/shifts.py); their defaults are the fields below. Training samples only:
validation samples, evaluation and inference never run any of it.

Every random choice comes from the `rng` passed in (the training set's per-(seed, epoch, sample) stream), so a
resumed fit draws the same looks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from data.errors import ConfigError
from data.keys import ROBOT_INSTANCE

AUGMENT_OPS = ("background", "table", "distractors", "lookalikes", "photometric", "geometric")
OBJECT_OPS = ("background", "table", "distractors", "lookalikes")  # these read the instance masks
KEY = "fit.data.augment"
# A new distractor / blob hue keeps at least this far (degrees) from the target's hue; below MIN_SATURATION the
# target is grey / white / black and its "colour" is its lightness, so new colours are then saturated ones.
HUE_GAP_DEG = 45.0
MIN_SATURATION = 0.25


@dataclass
class SampleAugmentConfig:
    """`fit.data.augment.*`: which operations (AUGMENT_OPS), how often, how strong. Empty `ops` = off."""

    ops: list[str] = field(default_factory=list)
    prob: float = 0.5  # per operation and sample
    # photometric: exposure, a gain drawn log-uniformly in [lo, hi]: a camera's auto-exposure and a lamp's
    # dimmer span more than a stop either way, darkening more often than not (highlights clip)
    brightness: list[float] = field(default_factory=lambda: [0.4, 1.4])
    contrast: float = 0.3  # photometric: contrast factor in [1 - c, 1 + c] about the frame's mean
    # photometric: white balance along the warm-cool axis, red and blue gains exp(+-a) with a in [-t, t] (a lamp
    # from ~3000 K to daylight moves red / blue by about this much), then a small free tint per channel
    temperature: float = 0.3
    tint: float = 0.06  # photometric: per-channel gain in [1 - t, 1 + t]
    shading: float = 0.35  # photometric: a linear light gradient across the frame, from 1 - s to 1 + s
    rotate_deg: float = 5.0  # geometric: in-plane rotation in [-r, r] degrees
    scale: float = 0.08  # geometric: zoom in [1 - s, 1 + s]
    translate: float = 0.06  # geometric: shift in [-t, t] of the image side
    perspective: float = 0.04  # geometric: each corner moved by up to this fraction of the side
    blobs: int = 3  # distractors: up to this many random blobs drawn on the table
    robot_table: float = 0.0  # table: the share of recolours in the robot's own colour (0 = off, as before)

    @property
    def enabled(self) -> bool:
        return bool(self.ops)

    @property
    def needs_masks(self) -> bool:
        return any(op in OBJECT_OPS for op in self.ops)


_STRENGTH_LIMITS = {  # name -> largest allowed value (all >= 0)
    "prob": 1.0,
    "contrast": 0.9,
    "temperature": 1.0,
    "tint": 0.5,
    "shading": 0.9,
    "rotate_deg": 45.0,
    "scale": 0.5,
    "translate": 0.25,
    "perspective": 0.2,
    "robot_table": 1.0,
}


def validate_sample_augment(cfg: SampleAugmentConfig) -> None:
    """ConfigError naming the first bad `fit.data.augment.*` setting and what is allowed."""
    ops = list(cfg.ops)
    for op in ops:
        if op not in AUGMENT_OPS:
            raise ConfigError(f"{KEY}.ops: '{op}' is not an augmentation; allowed: {', '.join(AUGMENT_OPS)}")
    if len(set(ops)) != len(ops):
        raise ConfigError(f"{KEY}.ops={ops} names an augmentation twice")
    for name, limit in _STRENGTH_LIMITS.items():
        value = getattr(cfg, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not (0 <= value <= limit):
            raise ConfigError(f"{KEY}.{name}={value!r} is out of range; allowed: a number in [0, {limit}]")
    gain = list(cfg.brightness)
    if len(gain) != 2 or not all(isinstance(g, int | float) and not isinstance(g, bool) for g in gain) or not (
        0 < gain[0] <= gain[1] <= 4
    ):
        raise ConfigError(f"{KEY}.brightness={gain} is out of range; allowed: [lo, hi] with 0 < lo <= hi <= 4")
    if isinstance(cfg.blobs, bool) or not isinstance(cfg.blobs, int) or not 0 <= cfg.blobs <= 10:
        raise ConfigError(f"{KEY}.blobs={cfg.blobs!r} is out of range; allowed: an integer in 0..10")
    if cfg.robot_table > 0 and "table" not in ops:  # it shares out the `table` draws: without them it would do nothing
        raise ConfigError(
            f"{KEY}.robot_table={cfg.robot_table} paints a share of the `table` recolours, but {KEY}.ops={ops} has no "
            "table; allowed: add table to ops, or robot_table=0"
        )


# ----------------------------------------------------------------------------------------------- object level
def keep_mask(instances: np.ndarray, relevant_ids: list[int]) -> np.ndarray:
    """(H, W) bool: the pixels object-level augmentation never changes, the relevant objects and the robot."""
    return np.isin(instances, [*relevant_ids, ROBOT_INSTANCE])


def luminance(image: np.ndarray) -> np.ndarray:
    """(H, W) float32 luma (0..255) of an (H, W, 3) uint8 RGB image."""
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32)


def _relative(lum: np.ndarray, where: np.ndarray) -> np.ndarray:
    """`lum` over its mean on `where` (1 = the surface's own tone; shadows below, highlights above), in [0, 2]."""
    ref = float(lum[where].mean()) if where.any() else 1.0
    return np.clip(lum * (1.0 / max(ref, 1.0)), 0.0, 2.0)


def _hsv_colour(hue_deg: float, sat: float, val: float) -> np.ndarray:
    pixel = np.array([[[hue_deg, sat, val]]], np.float32)
    return cv2.cvtColor(pixel, cv2.COLOR_HSV2RGB)[0, 0] * 255.0


def target_colour(image: np.ndarray, target: np.ndarray) -> np.ndarray | None:
    """The target's mean colour (3,) float32 in 0..255, or None where it is not in view: recolour_objects paints
    it scaled by each pixel's luminance relative to the painted object's mean, so a look-alike gets the target's
    colour under its own shading."""
    if not target.any():
        return None
    return image[target].astype(np.float32).mean(0)


def target_hue(image: np.ndarray, target: np.ndarray) -> tuple[float, float] | None:
    """(mean hue in degrees, mean saturation) of the target's pixels, or None where it is not in view."""
    if not target.any():
        return None
    rgb = image[target].astype(np.float32).mean(0) / 255.0
    hsv = cv2.cvtColor(rgb[None, None, :], cv2.COLOR_RGB2HSV)[0, 0]
    return float(hsv[0]), float(hsv[1])


def safe_colour(rng: np.random.Generator, reference: tuple[float, float] | None) -> np.ndarray:
    """A random RGB colour (3,) float32 in 0..255 that cannot be mistaken for the target's (see HUE_GAP_DEG)."""
    sat, val = rng.uniform(0.3, 1.0), rng.uniform(0.25, 1.0)
    if reference is None:
        return _hsv_colour(rng.uniform(0, 360), sat, val)
    hue, ref_sat = reference
    if ref_sat < MIN_SATURATION:
        return _hsv_colour(rng.uniform(0, 360), rng.uniform(0.6, 1.0), val)
    offset = rng.uniform(HUE_GAP_DEG, 360 - HUE_GAP_DEG)
    return _hsv_colour((hue + offset) % 360, sat, val)


BACKGROUNDS = ("flat", "gradient", "noise", "checker")


def random_background(rng: np.random.Generator, hw: tuple[int, int]) -> np.ndarray:
    """A random (H, W, 3) uint8 background: a flat colour, a bilinear gradient between 4 corner colours, smooth noise
    or a checker board. Each is a tiny random image resized (bilinear, cubic or nearest), a few microseconds per
    sample where data/triplets/augment.py's full-size version (for written triplets) takes a millisecond."""
    h, w = hw
    kind = BACKGROUNDS[int(rng.integers(len(BACKGROUNDS)))]
    if kind == "flat":
        return np.broadcast_to(rng.integers(0, 256, 3, dtype=np.uint8), (h, w, 3))
    if kind == "gradient":
        return cv2.resize(rng.integers(0, 256, (2, 2, 3), dtype=np.uint8), (w, h), interpolation=cv2.INTER_LINEAR)
    if kind == "noise":
        cells = int(rng.integers(3, 12))
        small = rng.integers(0, 256, (cells, max(2, cells * w // h), 1), dtype=np.uint8).astype(np.float32) / 255.0
        t = np.clip(cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC), 0, 1)[..., None]
        a, b = rng.integers(0, 256, (2, 3)).astype(np.float32)
        return (a + t * (b - a)).astype(np.uint8)
    cell = int(rng.integers(4, max(5, min(h, w) // 3)))
    rows, cols = -(-h // cell) + 1, -(-w // cell) + 1
    board = (np.add.outer(np.arange(rows), np.arange(cols)) % 2).astype(bool)
    colours = rng.integers(0, 256, (2, 3), dtype=np.uint8)
    tiles = np.where(board[..., None], colours[0], colours[1])
    big = cv2.resize(tiles, (cols * cell, rows * cell), interpolation=cv2.INTER_NEAREST)
    oy, ox = (int(v) for v in rng.integers(0, cell, 2))
    return big[oy : oy + h, ox : ox + w]


def replace_background(image: np.ndarray, keep: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(H, W, 3) uint8 with every pixel outside `keep` taken from a random procedural background."""
    background = random_background(rng, image.shape[:2])
    return np.where(keep[..., None], image, background)


def recolour_table(image: np.ndarray, table: np.ndarray, rng: np.random.Generator,
                   reference: tuple[float, float] | None, lum: np.ndarray | None = None,
                   robot_colour: np.ndarray | None = None) -> np.ndarray:
    """The `table` pixels (no object, not the robot) in a new colour, often textured, with their shading kept:
    new = colour * texture * (luminance / the table's mean luminance), so shadows stay shadows. robot_colour (3,):
    paint the table that colour (a camouflage draw, see `robot_table`) instead of a random one."""
    if not table.any():
        return image
    lum = luminance(image) if lum is None else lum
    factor = _relative(lum, table)
    if robot_colour is not None:
        colour = robot_colour.astype(np.float32)
    else:
        colour = safe_colour(rng, reference) if rng.random() < 0.5 else rng.uniform(0, 255, 3).astype(np.float32)
    if rng.random() < 0.6:
        pattern = luminance(np.ascontiguousarray(random_background(rng, image.shape[:2]))) * (1.0 / 255.0)
        strength = rng.uniform(0.2, 0.6)
        factor *= (1.0 - strength) + (2.0 * strength) * pattern
    new = np.clip(factor[..., None] * colour.astype(np.float32), 0, 255).astype(np.uint8)
    return np.where(table[..., None], new, image)


def recolour_objects(image: np.ndarray, instances: np.ndarray, ids: list[int], rng: np.random.Generator,
                     reference: tuple[float, float] | None, colours: dict[int, np.ndarray] | None = None) -> np.ndarray:
    """Each object of `ids` in view in its own new colour (shading kept), none near the target's hue. colours:
    object id -> colour already drawn (a sample's cameras show one object in one colour); filled in here."""
    colours = {} if colours is None else colours
    out, lum = image, None
    for oid in ids:
        where = instances == oid
        if not where.any():
            continue
        if out is image:
            out, lum = image.copy(), luminance(image)
        shade = lum[where]
        shade = np.clip(shade * (1.0 / max(float(shade.mean()), 1.0)), 0.0, 2.0)
        if oid not in colours:
            colours[oid] = safe_colour(rng, reference)
        out[where] = np.clip(colours[oid][None, :] * shade[:, None], 0, 255).astype(np.uint8)
    return out


def draw_blobs(image: np.ndarray, free: np.ndarray, rng: np.random.Generator, count: int,
               reference: tuple[float, float] | None) -> np.ndarray:
    """Up to `count` filled ellipses / rectangles of safe colours, drawn only over `free` pixels (the table)."""
    n = int(rng.integers(0, count + 1))
    if n == 0 or not free.any():
        return image
    h, w = free.shape
    out = image.copy()
    for _ in range(n):
        layer = np.zeros((h, w), np.uint8)
        centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        axes = (int(rng.integers(2, max(3, w // 10))), int(rng.integers(2, max(3, h // 10))))
        if rng.random() < 0.5:
            cv2.ellipse(layer, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
        else:
            cv2.rectangle(layer, (centre[0] - axes[0], centre[1] - axes[1]), (centre[0] + axes[0], centre[1] + axes[1]),
                          1, -1)
        where = layer.astype(bool) & free
        if where.any():
            # A lit top and a darker lower half: a solid, not a flat sticker.
            rows = np.nonzero(where)[0]
            light = 1.0 - 0.35 * (rows - rows.min()) / max(1, rows.max() - rows.min())
            out[where] = np.clip(safe_colour(rng, reference)[None, :] * light[:, None], 0, 255).astype(np.uint8)
    return out


# ------------------------------------------------------------------------------------------------- photometric
@dataclass
class Light:
    """One sample's photometric draw, shared by its cameras: gain, contrast, per-channel tint, gradient."""

    gain: float
    contrast: float
    tint: np.ndarray  # (3,)
    shading: float
    angle: float


def draw_light(cfg: SampleAugmentConfig, rng: np.random.Generator) -> Light:
    lo, hi = (math.log(g) for g in cfg.brightness)
    warm = rng.uniform(-cfg.temperature, cfg.temperature)
    white = np.exp(np.array([warm, 0.0, -warm]))
    return Light(
        gain=float(math.exp(rng.uniform(lo, hi))),
        contrast=float(rng.uniform(1 - cfg.contrast, 1 + cfg.contrast)),
        tint=(white * rng.uniform(1 - cfg.tint, 1 + cfg.tint, 3)).astype(np.float32),
        shading=float(rng.uniform(0, cfg.shading)),
        angle=float(rng.uniform(0, 2 * np.pi)),
    )


_GRIDS: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _grid(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) coordinates in [-0.5, 0.5], (1, W) and (H, 1) float32, cached per size."""
    if (h, w) not in _GRIDS:
        _GRIDS[(h, w)] = (np.linspace(-0.5, 0.5, w, dtype=np.float32)[None, :],
                          np.linspace(-0.5, 0.5, h, dtype=np.float32)[:, None])
    return _GRIDS[(h, w)]


def apply_light(image: np.ndarray, light: Light) -> np.ndarray:
    """(H, W, 3) uint8 under `light`: x' = clip(((x * gain * tint * gradient) - m) * contrast + m), m the frame mean."""
    h, w = image.shape[:2]
    x = image.astype(np.float32) * (light.gain * light.tint)
    if light.shading > 0:
        xs, ys = _grid(h, w)
        gradient = 1.0 + 2.0 * light.shading * (math.cos(light.angle) * xs + math.sin(light.angle) * ys)
        x *= gradient[..., None]
    mean = float(x.mean())
    x = (x - mean) * light.contrast + mean
    return np.clip(x + 0.5, 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------------------------------- geometric
def draw_homography(cfg: SampleAugmentConfig, rng: np.random.Generator, hw: tuple[int, int]) -> np.ndarray:
    """(3, 3) float64 homography of a small random camera re-mount for an (H, W) image (pixel coordinates)."""
    h, w = hw
    angle = math.radians(rng.uniform(-cfg.rotate_deg, cfg.rotate_deg))
    zoom = rng.uniform(1 - cfg.scale, 1 + cfg.scale)
    shift = rng.uniform(-cfg.translate, cfg.translate, 2) * np.array([w, h])
    centre = np.array([(w - 1) / 2, (h - 1) / 2])
    corners = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], np.float64)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    moved = (corners - centre) @ rot.T * zoom + centre + shift
    moved += rng.uniform(-cfg.perspective, cfg.perspective, (4, 2)) * np.array([w, h])
    return cv2.getPerspectiveTransform(corners.astype(np.float32), moved.astype(np.float32)).astype(np.float64)


def warp(image: np.ndarray, homography: np.ndarray, nearest: bool = False) -> np.ndarray:
    """(H, W, C) or (H, W) array through `homography`; images replicate their edge, masks (nearest) fill with 0."""
    h, w = image.shape[:2]
    if nearest:
        return cv2.warpPerspective(image, homography, (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                                   borderValue=0)
    return cv2.warpPerspective(image, homography, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


# ----------------------------------------------------------------------------------------------- one sample
class SampleAugmenter:
    """Applies `cfg` to one training sample's cameras. Call `begin(rng)` once per sample (it draws which operations
    run and the sample's light), then `objects` per camera on its full frame, then `camera` per camera on its
    final view with its focus masks. Frames are (H, W, 3) uint8 here (OpenCV's layout: the training set converts
    a camera's frame once, not per operation)."""

    def __init__(self, cfg: SampleAugmentConfig):
        validate_sample_augment(cfg)
        self.cfg = cfg
        self._on: set[str] = set()
        self._light: Light | None = None
        self._rng: np.random.Generator | None = None

    def begin(self, rng: np.random.Generator, target_views: list[tuple[np.ndarray, np.ndarray]] = ()) -> None:
        """target_views: per camera (frame (3, H, W) uint8, target mask (H, W) bool); the first that shows the target
        gives the hue new colours keep away from, in every camera (the wrist camera often does not see it)."""
        self._rng = rng
        self._on = {op for op in self.cfg.ops if rng.random() < self.cfg.prob}
        self._light = draw_light(self.cfg, rng) if "photometric" in self._on else None
        self._colours: dict[int, np.ndarray] = {}
        self._reference = None
        self._target_rgb: np.ndarray | None = None
        if self._on & set(OBJECT_OPS):
            for frame, target in target_views:
                if target.any():
                    self._reference = target_hue(frame.transpose(1, 2, 0), target)
                    if "lookalikes" in self._on:
                        self._target_rgb = target_colour(frame.transpose(1, 2, 0), target)
                    break

    @property
    def active(self) -> set[str]:
        """The operations drawn for the current sample."""
        return set(self._on)

    def objects(
        self, hwc: np.ndarray, instances: np.ndarray, relevant_ids: list[int], lookalike_ids: list[int] = ()
    ) -> np.ndarray:
        """hwc (H, W, 3) uint8 full view, instances (H, W) ids -> the frame after the object-level operations.
        lookalike_ids: the objects `lookalikes` may paint in the target's colour (SubtaskTargets.lookalikes)."""
        on, rng, reference = self._on, self._rng, self._reference
        if not on & set(OBJECT_OPS):
            return hwc
        lookalikes = list(lookalike_ids) if "lookalikes" in on and self._target_rgb is not None else []
        keep = keep_mask(instances, [*relevant_ids, *lookalikes])
        if lookalikes:
            # Painted first: `background` then keeps them and `distractors` leaves them alone.
            colours = {oid: self._target_rgb for oid in lookalikes}
            hwc = recolour_objects(hwc, instances, lookalikes, rng, reference, colours)
        if "background" in on:
            hwc = replace_background(hwc, keep, rng)
        else:
            if "table" in on:
                robot_colour = self._robot_colour(hwc, instances)
                hwc = recolour_table(hwc, instances == 0, rng, reference, robot_colour=robot_colour)
            if "distractors" in on:
                present = np.flatnonzero(np.bincount(instances.ravel(), minlength=ROBOT_INSTANCE + 1))
                skip = {*relevant_ids, *lookalikes}
                others = [int(i) for i in present if 0 < i < ROBOT_INSTANCE and i not in skip]
                hwc = recolour_objects(hwc, instances, others, rng, reference, self._colours)
                hwc = draw_blobs(hwc, instances == 0, rng, self.cfg.blobs, reference)
        return hwc

    def _robot_colour(self, hwc: np.ndarray, instances: np.ndarray) -> np.ndarray | None:
        """The robot's mean colour in this frame for a camouflage draw (probability `robot_table`), else None. The
        draw is skipped at 0, so configs without it draw the same looks as before."""
        if self.cfg.robot_table <= 0 or self._rng.random() >= self.cfg.robot_table:
            return None
        robot = instances == ROBOT_INSTANCE
        return hwc[robot].astype(np.float32).mean(0) if robot.any() else None

    def camera(self, hwc: np.ndarray, focus: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
        """hwc (H, W, 3) uint8 (any view), focus (K, H, W) or None -> both after photometric and geometric."""
        on = self._on
        if not on & {"photometric", "geometric"}:
            return hwc, focus
        if self._light is not None:
            hwc = apply_light(hwc, self._light)
        if "geometric" in on:
            homography = draw_homography(self.cfg, self._rng, hwc.shape[:2])
            hwc = warp(hwc, homography)
            if focus is not None:  # every slot's mask in one call (OpenCV warps up to 4 channels at once)
                moved = warp(np.ascontiguousarray(focus.transpose(1, 2, 0)), homography, nearest=True)
                focus = np.ascontiguousarray(moved.reshape(*moved.shape[:2], -1).transpose(2, 0, 1))
        return hwc, focus


__all__ = [
    "AUGMENT_OPS",
    "OBJECT_OPS",
    "SampleAugmentConfig",
    "SampleAugmenter",
    "apply_light",
    "draw_homography",
    "keep_mask",
    "recolour_table",
    "replace_background",
    "safe_colour",
    "validate_sample_augment",
    "warp",
]
