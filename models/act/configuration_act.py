"""ActConfig: every knob of the ACT policy with an action-validity mask head (paper 003 §4.2–4.3, A.4).

Plain dataclasses, so `dataclasses.asdict(cfg)` is the JSON stored in a checkpoint and
`ActConfig(**that_json)` rebuilds the same model (nested dicts are turned back into their dataclasses).
The fields every policy has (cameras, dims, image size, chunk) and their checks are `models.base.PolicyConfig`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from models.base import PolicyConfig
from models.common.focus import (
    ENCODER_TOKENS,
    POSITION_INPUTS,
    check_position_estimates,
    valid_peak_window,
    valid_position_swap,
)
from models.common.localization import LocalizationConfig
from models.common.mask_head import MaskHeadConfig
from models.common.text import TEXT_MODES, TextEncoderConfig
from models.common.vision import NORMS
from models.tiny import FROM_DATASET

# `vision.backbone`: "resnet18" (ACT's / paper 003's trunk) or "focus" (models/common/focus.py: a small GroupNorm
# conv net with instruction-conditioned object heat maps, keypoints and a visibility bit per object slot).
# "oracle" is the first rung of issue 17's ladder, not a vision backbone: it reads the true 3-D positions of the
# sub-task's objects (`focus.positions`, privileged simulator state) instead of pixels, so a policy that fails with it
# fails for reasons in the data, the actions, the chunking or the evaluation, never in perception.
BACKBONES = ("resnet18", "focus", "oracle")


@dataclass
class VisionConfig:
    """The shared image trunk (`backbone`) and its Temperature-Scaled Spatial Attention (paper 003 §4.2.2).

    backbone: "resnet18" or "focus" (see BACKBONES). Checkpoints written before the field existed read as "resnet18".
    channels, map_pool: the focus trunk's width and the average pooling of its coarse map tokens (stride 4 cells
    pooled by 8: a 3 x 4 map per camera at 96 x 128); unused by resnet18. Checkpoints written before
    position_tokens existed read as True only where they are focus checkpoints, which were never written without it.

    weights: passed to `VisionBackbone` as is: None = random init, "imagenet" = torchvision's cached ImageNet file,
    or a path to a resnet18 state dict (.pth / .safetensors). Nothing is downloaded.
    feature_layer: the resnet18 stage the tokens come from: 4 (stride 32, ACT's choice) or 3 (stride 16, 4x the
    tokens; see `VisionBackbone`). Checkpoints written before the field existed read as 4.
    norm: "frozen_bn" (ACT's, for a pretrained trunk) or "group" (GroupNorm, for a trunk trained from scratch; see
    `VisionBackbone`). Checkpoints written before the field existed read as "frozen_bn".
    """

    weights: str | None = None
    use_tsa: bool = True
    tsa_temperature: float = 1.0
    tsa_kernel_size: int = 7
    feature_layer: int = 4
    norm: str = "frozen_bn"
    backbone: str = "resnet18"
    channels: int = 32
    map_pool: int = 8
    # Focus only: one more token per object slot, made like the oracle's (an MLP of a 3-D position and a presence
    # bit) from the position head's estimate and the slots' visibility, so the policy reads where the objects are
    # in the world frame the actions live in (the heads that make it are trained by `localization`).
    position_tokens: bool = True
    # Focus only: the keypoint is the soft-argmax of the peak_window x peak_window heat-map cells around the peak
    # (0 = of the whole map; see models.common.focus.soft_argmax); a list: one per camera, in `cameras` order.
    peak_window: int | list[int] = 0
    # Focus with position tokens only, training only: the probability that a sample's position tokens are made
    # from the sub-task's true object positions (focus.positions) instead of the position head's estimate, so the
    # decoder learns early what the oracle rung learns (positions -> actions) while the head learns to estimate
    # them; at run time the tokens always come from the estimate. 0 = off (checkpoints before the field: off).
    position_teacher: float = 0.0
    # Focus only: the position head also reads the (normalised) robot state, which places the wrist camera; without
    # it the wrist camera's keypoints cannot say where an object is in the world. False for checkpoints before the
    # field existed (their heads have no state inputs).
    position_state: bool = False
    # Focus only: a third heat map and slot for the gripper, trained on the masks' robot pixels (data.keys.
    # ROBOT_INSTANCE): the robot state says where the gripper is, so its keypoint tells the position head where a
    # camera looks, and a moved camera moves it and the objects' keypoints alike. False for checkpoints before it.
    robot_slot: bool = False
    # Focus only: what the ACT encoder reads from the cameras (issue 25). "all": every camera's keypoint slot tokens
    # and coarse map tokens, then the position tokens. "positions": the position tokens only, the oracle rung's
    # input made from the estimate: the decoder then never reads appearance, so a new table or light can cost
    # success only through where the heads say the objects are (the oracle rung is 50/50 on every preset).
    tokens: str = "all"
    # Focus only: what the position head reads. "slots": every camera's slot tokens (keypoint, visibility and the
    # features pooled under the heat map: appearance). "keypoints": each slot's keypoint and visibility only (and the
    # state with position_state), so a position moves only when a keypoint moves.
    position_from: str = "slots"
    # Focus only, training only: the share of samples (a number for every camera, or a list in `cameras` order) whose
    # camera input to the position head comes from another sample of the batch, the target staying the truth, so the
    # head learns to doubt a camera that disagrees with the others and the state (issue 25: the recipe's failures
    # start with a wrist keypoint on the wrong thing; models.common.focus.swap_camera_inputs). 0 = off (checkpoints
    # before the field: off). The tokens the decoder reads are never swapped; at run time nothing is.
    position_swap: float | list[float] = 0.0
    # Focus only: the camera (one of `cameras`) that rides on the gripper, whose keypoints give a second 3-D estimate
    # in the form its geometry has (the gripper's position plus its height times a learnt function of the keypoint,
    # no calibration), mixed with the position head's by a learnt gate (issue 25; models.common.focus.WristRayHead).
    # Needs position_state and `end_effector_dims`, the state dims of the gripper's xyz. None = off (checkpoints
    # before the field: off).
    wrist_ray: str | None = None
    end_effector_dims: list[int] = field(default_factory=lambda: [0, 1, 2])
    # How the wrist ray and the position head's estimate mix: "gate" (a learnt gate, trained through the mixed
    # estimate's loss) or "precision" (each estimate's predicted error scale, trained on its own error; the ray's
    # weight is its share of the precisions). Checkpoints before the field: "gate".
    wrist_mix: str = "gate"
    # Focus only, with wrist_ray and wrist_mix=gate: a camera that stays fixed (one of `cameras`, not the wrist ray's)
    # whose keypoint of each slot alone gives a third 3-D estimate, as a point on the table seen by a fixed camera
    # has, mixed in by the same gate (issue 25; models.common.focus.TableLift). None = off (checkpoints before the
    # field: off).
    table_lift: str | None = None
    # With table_lift: the lift reads each slot's keypoint minus the gripper's (needs robot_slot) and adds the
    # gripper's position from the state, so that a moved camera, which moves both keypoints alike, cancels to first
    # order (issue 25; TableLift's docstring). False for checkpoints before the field.
    table_lift_relative: bool = False
    # With table_lift_relative: keep the plain lift beside the relative one, both in the gate with their disagreement
    # as a gate input (issue 25; WristRayHead's docstring). False for checkpoints before the field.
    table_lift_both: bool = False
    # With table_lift_relative, training only: the share of samples whose gripper keypoint, as the relative lift
    # reads it into the gate's mix, is moved as a new table moved it (models.common.focus.jitter_gripper_keypoint),
    # so the gate learns to doubt that lift when the lifts disagree (issue 25). 0 for checkpoints before the field.
    gripper_jitter: float = 0.0
    # With robot_slot: the gripper slot's soft-argmax window in heat-map cells on every camera, whatever peak_window
    # says for the objects' slots (0 = the whole map; None = the camera's peak_window, as checkpoints before the
    # field). Why: peak_window is for a map split between look-alike objects, the gripper has none, and seen from
    # above a raised gripper is taller than a 5-cell window (issue 25; models.common.focus.FocusEncoder).
    robot_window: int | None = None
    # With table_lift_relative, training only: the share of as-rendered samples (no geometric warp, no random shift)
    # whose relative lift reads another as-rendered sample's gripper (keypoint, visibility, state) beside its own
    # target's keypoint, the truth staying its target, so the lift sees grippers away from the object, which
    # demonstrations never show (issue 25; measured in models.common.focus.WristRayHead's docstring). 0 for
    # checkpoints before the field.
    gripper_swap: float = 0.0


def _default_text() -> TextEncoderConfig:
    # Offline-safe default: no text. GPU configs name the SigLIP2 text tower and mode="dora".
    return TextEncoderConfig(name_or_path=None, mode="none")


@dataclass
class ActConfig(PolicyConfig):
    """ACT + mask head. Defaults are the paper's GPU setting (dim 512, chunk 100, A.6); the CPU demo shrinks them.

    Shapes the model expects (keys from data/keys.py):
      observation.images.<cam>: (B, 3, image_size[0], image_size[1]) uint8, for every cam in `cameras`
      observation.state: (B, state_dim) float32
      action: (B, chunk_size, action_dim) float32 (training), action_is_pad: (B, chunk_size) bool
      task: list[str] of length B (only read when text.mode != "none")
    """

    # cameras, state_dim, action_dim, image_size, chunk_size (k = 100), n_action_steps (100): PolicyConfig's.

    dim_model: int = 512
    n_heads: int = 8
    dim_feedforward: int = 3200
    n_encoder_layers: int = 4
    # LeRobot's ACT uses 1: the original code built 7 but (by a bug) only the first one's output was used.
    n_decoder_layers: int = 1
    n_vae_encoder_layers: int = 4
    dropout: float = 0.1
    pre_norm: bool = False

    use_vae: bool = True
    latent_dim: int = 32
    kl_weight: float = 10.0

    vision: VisionConfig = field(default_factory=VisionConfig)
    text: TextEncoderConfig = field(default_factory=_default_text)
    use_bca: bool = False  # bidirectional cross-attention between visual and text tokens; needs text
    mask: MaskHeadConfig = field(default_factory=MaskHeadConfig)
    localization: LocalizationConfig = field(default_factory=LocalizationConfig)

    NESTED: ClassVar[dict[str, type]] = {
        "vision": VisionConfig,
        "text": TextEncoderConfig,
        "mask": MaskHeadConfig,
        "localization": LocalizationConfig,
    }

    def errors(self) -> list[str]:
        errors = super().errors()

        def need(ok: bool, msg: str) -> None:
            if not ok:
                errors.append(msg)

        need(self.state_dim >= 1, f"state_dim must be >= 1, got {self.state_dim}")
        need(self.action_dim >= 1, f"action_dim must be >= 1, got {self.action_dim}")
        need(self.dim_model >= 1, f"dim_model must be >= 1, got {self.dim_model}")
        need(
            self.n_heads >= 1 and self.dim_model % self.n_heads == 0,
            f"dim_model={self.dim_model} must be divisible by n_heads={self.n_heads}",
        )
        # The 2-D sinusoidal image positions split dim_model into sin/cos pairs of a y half and an x half.
        need(self.dim_model % 4 == 0, f"dim_model must be divisible by 4, got {self.dim_model}")
        need(self.dim_feedforward >= 1, f"dim_feedforward must be >= 1, got {self.dim_feedforward}")
        need(self.n_encoder_layers >= 1, f"n_encoder_layers must be >= 1, got {self.n_encoder_layers}")
        need(self.n_decoder_layers >= 1, f"n_decoder_layers must be >= 1, got {self.n_decoder_layers}")
        need(
            not self.use_vae or self.n_vae_encoder_layers >= 1,
            f"n_vae_encoder_layers must be >= 1 when use_vae, got {self.n_vae_encoder_layers}",
        )
        need(0.0 <= self.dropout < 1.0, f"dropout must be in [0, 1), got {self.dropout}")
        need(self.latent_dim >= 1, f"latent_dim must be >= 1, got {self.latent_dim}")
        need(self.kl_weight >= 0, f"kl_weight must be >= 0, got {self.kl_weight}")
        need(self.vision.tsa_temperature > 0, f"vision.tsa_temperature must be > 0, got {self.vision.tsa_temperature}")
        need(
            self.vision.tsa_kernel_size >= 1 and self.vision.tsa_kernel_size % 2 == 1,
            f"vision.tsa_kernel_size must be odd and >= 1, got {self.vision.tsa_kernel_size}",
        )
        layer = self.vision.feature_layer
        need(layer in (3, 4), f"vision.feature_layer must be 3 or 4, got {layer}")
        need(self.vision.norm in NORMS, f"vision.norm must be one of {list(NORMS)}, got {self.vision.norm!r}")
        need(
            self.vision.backbone in BACKBONES,
            f"vision.backbone must be one of {list(BACKBONES)}, got {self.vision.backbone!r}",
        )
        need(
            self.vision.channels >= 8 and self.vision.channels % 8 == 0,
            f"vision.channels must be a positive multiple of 8, got {self.vision.channels}",
        )
        need(self.vision.map_pool >= 1, f"vision.map_pool must be >= 1, got {self.vision.map_pool}")
        n_cameras = len(self.cameras) or None
        need(
            valid_peak_window(self.vision.peak_window, n_cameras),
            f"vision.peak_window must be an integer >= 0 or a list of one per camera ({n_cameras or 'any number'}), "
            f"got {self.vision.peak_window!r}",
        )
        need(
            not self.vision.robot_slot or self.vision.backbone == "focus",
            f"vision.robot_slot=true is a slot of the focus backbone, not of '{self.vision.backbone}'",
        )
        need(
            self.vision.tokens in ENCODER_TOKENS,
            f"vision.tokens must be one of {list(ENCODER_TOKENS)}, got {self.vision.tokens!r}",
        )
        need(
            self.vision.position_from in POSITION_INPUTS,
            f"vision.position_from must be one of {list(POSITION_INPUTS)}, got {self.vision.position_from!r}",
        )
        need(
            self.vision.tokens == "all" or (self.vision.backbone == "focus" and self.vision.position_tokens),
            f"vision.tokens='positions' reads the focus backbone's position tokens; it needs vision.backbone=focus and "
            f"vision.position_tokens=true, got backbone={self.vision.backbone!r}, "
            f"position_tokens={self.vision.position_tokens}",
        )
        need(
            valid_position_swap(self.vision.position_swap, n_cameras),
            f"vision.position_swap must be a share in [0, 1] or a list of one per camera "
            f"({n_cameras or 'any number'}), got {self.vision.position_swap!r}",
        )
        need(
            self.vision.position_swap in (0, 0.0) or self.vision.backbone == "focus",
            f"vision.position_swap is the focus backbone's position head, not '{self.vision.backbone}'",
        )
        check_position_estimates(self.vision, self.cameras, self.state_dim, need)
        need(
            0.0 <= self.vision.position_teacher <= 1.0,
            f"vision.position_teacher must be in [0, 1], got {self.vision.position_teacher}",
        )
        need(
            not (self.localization.enabled and self.vision.backbone == "resnet18"),
            f"localization.enabled needs vision.backbone='focus' or 'oracle' (the heads it trains), got "
            f"{self.vision.backbone!r}",
        )
        need(self.text.mode in TEXT_MODES, f"text.mode must be one of {TEXT_MODES}, got {self.text.mode!r}")
        need(
            self.text.mode == "none" or bool(self.text.name_or_path),
            f"text.name_or_path must name a model or folder when text.mode={self.text.mode!r}, "
            f"got {self.text.name_or_path!r}",
        )
        # Strict on purpose: silently dropping BCA would make an ablation table lie.
        need(
            not (self.use_bca and self.text.mode == "none"),
            "use_bca=True needs text (text.mode != 'none'); set use_bca=False for a text-free policy",
        )
        return errors

    @property
    def use_text(self) -> bool:
        return self.text.mode != "none"

    @property
    def privileged(self) -> bool:
        """The policy reads simulator state (`focus.positions`, `focus.present`) at inference: the oracle rung."""
        return self.vision.backbone == "oracle"


__all__ = ["BACKBONES", "FROM_DATASET", "ActConfig", "MaskHeadConfig", "VisionConfig"]
