# @package _global_
# The shift table (issue 25): the main job's policy and data (shift_full.yaml: full views, no augmentation) with the
# wrist camera's position-head input taken from another sample in 30 % of the training samples (policy.vision.
# position_swap). Why: the swap lifted every single preset of the recipe at 2000 demonstrations
# (recipe_referral_window_top_swap.yaml); here it is measured where the main job's default would change. See _shift.yaml.
defaults:
  - shift_full
workdir: runs/shift/full_none_swapw0.3_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    position_swap: [0.0, 0.3]
results:
  cell:
    swap: wrist 0.3  # the label of a per-camera share: the wrist camera's (the top camera's is 0)
