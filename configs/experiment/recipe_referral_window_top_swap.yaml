# @package _global_
# The top-only-window recipe (recipe_referral_window_top.yaml) with the wrist camera's position-head input taken from
# another sample in 30 % of the training samples (policy.vision.position_swap, one share per camera in `cameras`
# order; the target stays the truth). Why (issue 25, diagnosed on that recipe's evaluation): 6 of its 12 clean
# failures, 7 of 14 on `lighting` and 10 of 22 on `all` start with the top camera's target keypoint under 1 px off and
# the wrist camera's 25-60 px off, on another thing in its view; the head trusts the wrist and its 3-D estimate lands
# 3-8 cm away, beyond the 2 cm the decoder tolerates (table 1c). 30 %: the head must still learn to use a right wrist
# view (it is what places the target once the top camera's view of it is under the gripper). A cell of table 1.
defaults:
  - recipe_referral_window_top
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    position_swap: [0.0, 0.3]
results:
  cell:
    swap: wrist 0.3  # the label of a per-camera share: the wrist camera's (the top camera's is 0)
