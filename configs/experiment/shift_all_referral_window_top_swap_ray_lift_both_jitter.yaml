# @package _global_
# The shift table (issue 25): both table lifts in one gate (shift_all_referral_window_top_swap_ray_lift_both.yaml)
# with the gripper's keypoint that the relative lift reads moved in 30 % of the training samples, by up to ~10 px
# (policy.vision.gripper_jitter; models.common.focus.jitter_gripper_keypoint). Why: with both lifts the gate learnt
# to switch by distance to the target and kept the relative lift under a new table, where the gripper's keypoint was
# off and that lift 9 cm off (the plain one 1.2 cm): in training the lifts never disagreed because the gripper's
# keypoint was wrong, so the gate could not learn what that disagreement means. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_both
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_raylift_both_jitter${policy.vision.gripper_jitter}_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    gripper_jitter: 0.3
