# @package _global_
# Shared by table 0's ladder rungs (ladder_*.yaml; not a cell itself). The ladder (issue 17): the same ACT,
# loop, export, wrapper and evaluation on every rung; only what the policy is given changes. A failure on the
# oracle rung is in the data, actions, chunking or evaluation; a failure above it and not below is perception.
#   ladder_oracle:     the sub-task's true object positions, no pixels (policy.vision.backbone=oracle)
#   ladder_pixels_loc: the focus backbone with localisation supervision from stage=segment's masks and the
#                      positions in ground_truth.object_positions (the CPU default; nothing privileged at run time)
#   ladder_pixels:     the focus backbone alone (policy.localization.enabled=false)
# The data stages are shared by the rungs with the same data settings (built once, then reused).
# Measured before the main job took the object-centric levers (configs/object_centric/act.yaml): pinned without
# them, so that the cells' commands keep reproducing them.
defaults:
  - override /object_centric: none
stage: all
seed: 0
data_workdir: runs/ladder/data/${collect.task}_d${collect.episodes}_x${env.n_distractors}_s${seed}
workdir: runs/ladder/${results.cell.rung}_d${collect.episodes}_s${fit.steps}_x${env.n_distractors}_${fit.data.views}_sh${fit.data.shift_pad}_t${policy.vision.position_teacher}_lr${fit.lr}_st${policy.vision.position_state}
name: ${policy.name}
export:
  checkpoints_dir: ${workdir}/checkpoints
collect:
  task: pick_place
fit:
  logger: none
  rollout_every: 1000
eval:
  # Measured with align execution (offset 2), the default until the execution table (issue 26) made it ensemble:
  # pinned, so that the cells' commands keep reproducing them.
  execution: align
  episodes: 50
  presets: [clean]
results:
  table: ladder
  cell:
    backbone: ${policy.vision.backbone}
    localisation: ${policy.localization.enabled}
    demos: ${collect.episodes}
    steps: ${fit.steps}
    distractors: ${env.n_distractors}
    views: ${fit.data.views}  # the training views: full, or sample (full / masked / crop drawn per sample)
    shift: ${fit.data.shift_pad}  # random shift of the training images, pixels
    teacher: ${policy.vision.position_teacher}  # share of training samples with true-position tokens
    lr: ${fit.lr}
    state: ${policy.vision.position_state}  # the position head reads the robot state (it places the wrist camera)
    euler: none  # a π policy's Euler steps at evaluation (ladder_pi.yaml); ACT has none
