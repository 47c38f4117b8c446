"""Settings of the fit training set (`fit.data.*`) and their check, apart from the data they are used on."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from data.errors import ConfigError
from data.training.sample_views import check_shift_pad
from data.triplets.sample_augment import SampleAugmentConfig, validate_sample_augment

VIEW_MODES = ("full", "sample", "all")
PAD_AT = ("subtask", "episode")
# Config errors name settings under this prefix, as a user overrides them.
KEY = "fit.data"


@dataclass
class TrainingSetConfig:
    # Camera names; empty = every camera of the dataset that is not the _masked/_crop view of another one.
    cameras: list[str] = field(default_factory=list)
    # full: full views only | sample: one view per sample drawn with view_probs | all: every view is a sample.
    views: str = "sample"
    # full, masked, crop. Views no camera of the dataset has are dropped and the rest renormalised.
    view_probs: list[float] = field(default_factory=lambda: [0.5, 0.25, 0.25])
    chunk_size: int = 20  # k actions per sample
    val_fraction: float = 0.1  # of the episodes, held out whole
    # Decode every episode's frames once into RAM (uint8). False decodes one frame per sample and camera
    # (for datasets larger than RAM; far slower).
    cache: bool = True
    # Where an action chunk ends, i.e. what the mask head's "invalid" steps mean. "subtask": past the end of the
    # frame's sub-task (paper 003 samples windows from each sub-task's demonstration, so "invalid" = "this sub-task
    # is done" and the completion checker can switch to the next instruction); "episode": past the episode end (a
    # multi-sub-task episode then never teaches the head when a grasp is over). Data without sub-task labels (no
    # segment output, no `subtask_index`) has one sub-task per episode, so both agree there.
    pad_at: str = "subtask"
    # Random shift (DrQ): every camera image of a training sample, and its focus masks, moved by up to `shift_pad`
    # pixels along each axis (edges replicated), drawn per camera and sample; 0 = off. Never on validation samples,
    # never at inference.
    shift_pad: int = 4
    # With segment output: localisation targets per sample (focus masks per camera, object positions when the
    # dataset has ground_truth.object_positions) for policies that learn where the sub-task's objects are.
    focus: bool = True
    # Per-sample appearance and geometry augmentation of training samples (data/triplets/sample_augment.py; issue
    # 25): the operations in `augment.ops` (background, table, distractors need stage=segment's masks). Empty = off.
    augment: SampleAugmentConfig = field(default_factory=SampleAugmentConfig)
    # Beyond both papers (issue 25): the share of full-view training samples that also carry a referral, the
    # sub-task's instruction naming another movable object of the scene instead of its target, with that object's
    # masks (keys.FOCUS_REFERRAL_TASK, focus_referral_key). A focus policy's backbone then also learns to find the
    # object a referral names (policy.localization.referral_weight), on the same pixels: a demonstration shows one
    # target per layout, from which the backbone learned to follow the named colour and the gripper, not the shape
    # (scripts/diagnose_failures.py). 0 = off. Needs stage=segment's masks and named objects.
    referral: float = 0.0
    # Issue 25: the strong recipe's failures on `clean` were every one a look-alike's: 0 of 4 layouts with a
    # same-colour receptacle beside the named one succeeded and 7 of 12 with a same-colour object (34 of 35 without
    # either), and a referral only ever named another object in place of the target. `referral_related`: referrals
    # also name another object of the related one's kind in place of it (a place's other receptacles), the target
    # kept. `referral_lookalikes`: the share of referrals drawn among the stand-ins that look alike (the colour of
    # the object they replace, another shape) where the sub-task has one; the rest are drawn uniformly. Hard
    # negatives, as in referring-expression training: a uniform draw names a same-colour stand-in in under a tenth
    # of the referrals, and colour alone passes the rest.
    referral_related: bool = False
    referral_lookalikes: float = 0.0
    # The frames of sub-tasks whose scene holds a look-alike of an object their instruction names (as above) are
    # drawn this many times per epoch, the others once: those layouts are about a third of the tabletop's and all of
    # its failures. The layout is a training target's kind of knowledge (the segment's names), never an input.
    lookalike_repeat: int = 1


def validate_training_set(cfg: TrainingSetConfig) -> None:
    """Raises ConfigError naming the first `fit.data.*` setting that has a value the training set cannot use."""
    if cfg.views not in VIEW_MODES:
        raise ConfigError(f"{KEY}.views='{cfg.views}' is not a view mode; allowed: {', '.join(VIEW_MODES)}")
    probs = list(cfg.view_probs)
    if (
        len(probs) != 3
        or not all(isinstance(p, int | float) and math.isfinite(p) and p >= 0 for p in probs)
        or sum(probs) <= 0
    ):
        raise ConfigError(
            f"{KEY}.view_probs={probs} must be 3 non-negative numbers (full, masked, crop) with a sum > 0"
        )
    if not isinstance(cfg.chunk_size, int) or cfg.chunk_size < 1:
        raise ConfigError(f"{KEY}.chunk_size={cfg.chunk_size} must be an integer >= 1")
    check_val_fraction(cfg.val_fraction)
    if cfg.pad_at not in PAD_AT:
        raise ConfigError(f"{KEY}.pad_at='{cfg.pad_at}' is not valid; allowed: {', '.join(PAD_AT)}")
    check_shift_pad_setting(cfg.shift_pad)
    r = cfg.referral
    if isinstance(r, bool) or not isinstance(r, int | float) or not 0 <= r <= 1:
        raise ConfigError(f"{KEY}.referral={r!r} is out of range; allowed: a number in [0, 1] (0 = off)")
    h = cfg.referral_lookalikes
    if isinstance(h, bool) or not isinstance(h, int | float) or not 0 <= h <= 1:
        raise ConfigError(f"{KEY}.referral_lookalikes={h!r} is out of range; allowed: a number in [0, 1] (0 = off)")
    if not isinstance(cfg.referral_related, bool):
        raise ConfigError(f"{KEY}.referral_related={cfg.referral_related!r} is not valid; allowed: true, false")
    n = cfg.lookalike_repeat
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10:
        raise ConfigError(f"{KEY}.lookalike_repeat={n!r} is out of range; allowed: an integer in [1, 10] (1 = off)")
    if (h > 0 or cfg.referral_related) and not r:
        raise ConfigError(
            f"{KEY}.referral_lookalikes={h} / referral_related={cfg.referral_related} shape the referrals, and "
            f"{KEY}.referral=0 draws none; allowed: a referral share in (0, 1]"
        )
    validate_sample_augment(cfg.augment)


def check_val_fraction(val_fraction: float) -> None:
    if not 0 <= val_fraction < 1:
        raise ConfigError(f"{KEY}.val_fraction={val_fraction} must be in [0, 1)")


def check_shift_pad_setting(pad: int, image_hw: tuple[int, int] | None = None) -> None:
    """`fit.data.shift_pad` against the image size (H, W), if known, as a ConfigError: data.training.sample_views' check
    is about a number (a plain ValueError); here that number is a setting."""
    try:
        check_shift_pad(pad, image_hw, f"{KEY}.shift_pad")
    except ValueError as err:
        raise ConfigError(str(err)) from None
