# @package _global_
# The shift table (issue 25): the swap cell (shift_all_referral_window_top_swap.yaml) with the top camera's
# position-head input taken from another sample as well, in 30 % of the training samples per camera (policy.vision.
# position_swap=[0.3, 0.3]; the target stays the truth, the decoder's tokens are never swapped, nothing is at run time).
# Why: the swap cells' `camera` failures are 3-D estimates off with both keypoints right: the head maps a moved top
# camera's keypoints to the old place, and with the wrist swap alone it learnt to lean on the top camera (4.6 cm on
# `camera` at 600 demonstrations). What a re-mounted top camera does not change is the wrist camera with the robot
# state; a head that must do without the top camera in 30 % of its samples has to learn that mapping. Both cameras at
# the same share, so that neither becomes the one to trust by default (9 % of the samples keep neither: the head
# then learns the state's mean answer). Measured (table 1): 26/26/21/24/16/13 of 50 against the wrist swap's
# 35/33/26/28/16/15, the grasp's 3-D estimate 3.4 cm off on `clean` (1.4) and 4.3 on `camera` (4.6). See _shift.yaml.
defaults:
  - shift_all_referral_window_top
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapb0.3_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    position_swap: [0.3, 0.3]
results:
  cell:
    swap: both 0.3  # the label of a per-camera share: the top and wrist cameras' alike
