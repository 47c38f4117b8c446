# @package _global_
# Shared by the cells of the shift table (issue 25: paper 002's Table 2 re-made on the focus ACT; not a cell itself).
# The main job's policy, data and budget (stage=all's defaults: 600 demonstrations, 3000 steps, batch 32, lr 1e-3);
# what changes per cell is what the training samples look like: the views (full, + masked, + crop, triplets) and the
# per-sample augmentation (fit.data.augment, data/triplets/sample_augment.py), or the collection's appearance randomisation.
# Every cell is evaluated on every preset, with the focus backbone's localisation error (eval.localisation), and
# watched on clean and `all` every 1000 steps. Training never renders or reads a preset's values.
# The data stages are shared by the cells with the same data settings (built once, then reused).
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: all
seed: 0
data_workdir: runs/shift/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_${results.cell.collect}_s${seed}
workdir: runs/shift/${results.cell.views}_${results.cell.augment}_${results.cell.collect}_r${policy.vision.robot_slot}_d${collect.episodes}_s${fit.steps}
name: ${policy.name}
export:
  checkpoints_dir: ${workdir}/checkpoints
collect:
  task: pick_place
fit:
  logger: none
  rollout_every: 1000
  rollout_presets: [clean, all]
eval:
  # Measured with align execution (offset 2), the default until the execution table (issue 26) made it ensemble:
  # pinned, so that the cells' commands keep reproducing them.
  execution: align
  episodes: 50
  presets: [clean, distractors, table, lighting, camera, all]
  localisation: true
results:
  table: shift
  cell:
    demos: ${collect.episodes}
    steps: ${fit.steps}
    collect: clean  # the collection's look: clean (the training range) or randomised (collect.shift=randomised)
    robot: ${policy.vision.robot_slot}  # the focus backbone's gripper slot (vision.robot_slot)
    # what the decoder reads from the cameras / what the position head reads (vision.tokens / vision.position_from)
    reads: ${policy.vision.tokens}/${policy.vision.position_from}
    position_weight: ${policy.localization.position_weight}  # the 3-D position head's loss weight
    object_embedding: ${policy.localization.object_embedding_weight}  # paper 002's object embedding loss weight
    text: ${policy.text.mode}  # the instruction's encoder: frozen MiniLM features or DoRA-adapted
    image: ${env.height}x${env.width}  # the cameras' resolution in collect, fit and evaluation alike
    # the share of samples that also learn to find an object named instead (fit.data.referral), with the referral
    # draw's other settings where they are set (train.config.referral_label)
    referral: ${referral_label:${fit.data.referral},${fit.data.referral_related},${fit.data.referral_lookalikes},${fit.data.lookalike_repeat}}
    window: ${policy.vision.peak_window}  # the keypoints' soft-argmax window around the peak (0 = the whole map)
    swap: ${policy.vision.position_swap}  # the share of a camera's position-head inputs taken from another sample
    # vision.wrist_ray's camera, its vision.wrist_mix where that is not the gate, its vision.table_lift camera (and
    # `from the gripper` with vision.table_lift_relative, `plain and from the gripper` with vision.table_lift_both; its vision.gripper_jitter and vision.gripper_swap shares where not 0)
    ray: ${only_if:${policy.vision.wrist_ray},null,none,${only_if:${policy.vision.wrist_mix},gate,${policy.vision.wrist_ray},${policy.vision.wrist_ray} ${policy.vision.wrist_mix}}${only_if:${policy.vision.table_lift},null,'',' + ${policy.vision.table_lift} lift${only_if:${policy.vision.table_lift_both},true," plain and from the gripper",${only_if:${policy.vision.table_lift_relative},true," from the gripper",""}}'}${only_if:${policy.vision.gripper_jitter},0.0,'',' with gripper jitter ${policy.vision.gripper_jitter}'}${only_if:${policy.vision.gripper_swap},0.0,'',' with gripper swap ${policy.vision.gripper_swap}'}}
