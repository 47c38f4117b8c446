"""Dataset key constants shared by every module (the simulator, collect, segment, fit, inference).

Names follow LeRobot's conventions where LeRobot has one (``observation.images.<cam>``,
``observation.state``, ``action``, ``task``); the rest are ours and documented in the README's
"Dataset layout" section.
"""

OBS_PREFIX = "observation"
OBS_IMAGES = "observation.images"
OBS_STATE = "observation.state"
ACTION = "action"
TASK = "task"

# Per-frame sub-task labels written by collect (and by segment for external datasets).
SUBTASK_INDEX = "subtask_index"
# (2,) int64: instance ids of the sub-task's target object and of the object it is about
# (the receptacle / base during a place), 0 where there is none.
SUBTASK_OBJECTS = "subtask_objects"

# Training-batch key: (k,) bool, True where the action chunk runs past the episode end (LeRobot's name).
ACTION_IS_PAD = "action_is_pad"

# The three views of a triplet (paper 002): the full frame, the frame with all but the sub-task's objects masked
# out, and a crop around the target object.
VIEWS = ("full", "masked", "crop")

# Ground truth from the simulator; never an input to a policy.
GT_PREFIX = "ground_truth"
# (N_max, 3) float32: world position of each object instance (row i is instance id i + 1).
GT_OBJECT_POSITIONS = "ground_truth.object_positions"
# (1,) int64, written by collect only with `collect.retry` > 0: 1 on the frames of the expert's recorded miss (its
# descent beside the object and its close on nothing; data/sim/expert.py). The training set samples no action chunk
# that holds one of them (data/training/chunk_columns.py): the frames after the miss teach the recovery, the miss
# itself is never a label. Never a policy input.
EXPERT_MISS = "expert.miss"


def image_key(camera: str) -> str:
    """``observation.images.<camera>``: (H, W, 3) uint8 RGB."""
    return f"{OBS_IMAGES}.{camera}"


def view_key(camera: str, view: str) -> str:
    """The image key of one of a triplet's VIEWS: the camera's own key for `full`, `<camera>_<view>` otherwise."""
    return image_key(camera if view == "full" else f"{camera}_{view}")


def mask_key(camera: str) -> str:
    """``ground_truth.masks.<camera>``: (H, W) uint8 instance ids, 0 = no object (table, sky), ROBOT_INSTANCE = the
    gripper (datasets collected before it existed have 0 there too)."""
    return f"{GT_PREFIX}.masks.{camera}"


# Id of the robot's own pixels in instance masks: never an object (objects are 1..MAX_OBJECTS), so no sub-task names
# it; object-level augmentation keeps these pixels with the sub-task's objects (data/triplets/sample_augment.py).
ROBOT_INSTANCE = 255


def object_ids(ids) -> list[int]:
    """The object instance ids among `ids` (0 = no object and ROBOT_INSTANCE left out), as ints."""
    return [int(i) for i in ids if 0 < int(i) < ROBOT_INSTANCE]


# Localisation targets a training set adds where it knows the sub-task's objects (issue 17; never a policy input):
# per camera the relevant-object masks of the two focus slots (target, related object), and their 3-D positions.
FOCUS_PREFIX = "focus"
# (K, 3) float32: world position of each slot's object (zeros where the slot is empty); K = 2 (target, related).
FOCUS_POSITIONS = "focus.positions"
# (K,) bool: the slot has an object in this sub-task (a grasp has no related object).
FOCUS_PRESENT = "focus.present"
# (3, S, S) uint8: a square crop of the sub-task's target object alone (the first camera that shows it), and () bool
# whether one exists: the object embedding's input (paper 002 §3.2; training only).
FOCUS_OBJECT_CROP = "focus.object_crop"
FOCUS_OBJECT_CROP_VALID = "focus.object_crop_valid"
# () int64: which object the target is, by name (index into the training set's names; -1 unknown): crops of the same
# object are not one another's negatives in the embedding's contrastive loss.
FOCUS_OBJECT_NAME = "focus.object_name"
# str: a referral of a training sample (fit.data.referral; training only): its sub-task's instruction with the target's
# name replaced by another movable object's of the scene ("" where the sample has none), whose masks are in
# `focus.referral.<camera>`.
FOCUS_REFERRAL_TASK = "focus.referral_task"
# () bool, training samples only: every camera frame of the sample is as rendered (the full view, no geometric warp,
# no random shift), so two such samples share one image frame per camera (policy.vision.gripper_swap pairs them).
FRAME_AS_RENDERED = "augment.as_rendered"


def focus_mask_key(camera: str) -> str:
    """``focus.masks.<camera>``: (K, H, W) uint8 {0, 1}, pixels of slot k's object in that camera's frame."""
    return f"{FOCUS_PREFIX}.masks.{camera}"


def focus_referral_key(camera: str) -> str:
    """``focus.referral.<camera>``: (K, H, W) uint8 {0, 1}, like ``focus.masks.<camera>`` for the sample's referral
    (slot 0: the object it names instead of the target; slot 1: the sub-task's related object); zeros without one."""
    return f"{FOCUS_PREFIX}.referral.{camera}"


def focus_robot_key(camera: str) -> str:
    """``focus.robot.<camera>``: (1, H, W) uint8 {0, 1}, the gripper's pixels (ROBOT_INSTANCE) in that camera's frame,
    moved with the image like the focus masks; the target of a focus backbone's robot slot."""
    return f"{FOCUS_PREFIX}.robot.{camera}"
