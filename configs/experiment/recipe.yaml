# @package _global_
# The stronger one-command recipe (issue 25 asks for >= 95 % clean, >= 85 % on each shift preset and >= 70 % on `all`
# within 90 minutes of training on 2 CPU cores): the main job's policy on 2000 demonstrations and every per-sample
# augmentation (data/triplets/sample_augment.py), trained longer than the plain recipe (table 0's
# ladder_recipe: 8000 steps, 48/50 clean but 4/50 on `all`) because augmented samples are harder to fit (table 1:
# every lever cost clean success at 3000 steps), with an EMA of the weights (decay 0.999, the exported weights).
# A cell of table 1 (its second data scale); see _shift.yaml.
defaults:
  - _shift
collect:
  episodes: 2000
# Not the gripper slot (vision.robot_slot): at 3000 steps it cost clean success (23/50 against 30/50; table 1)
# without lowering the camera preset's 3-D error.
fit:
  steps: 14000
  ema_decay: 0.999
  rollout_every: 2000
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
export:
  use_ema: true
eval:
  execution: ensemble  # the execution table's default (issue 26), unlike table 1's other cells
results:
  cell:
    views: full
    augment: object+photo+geo
