# @package _global_
# The shift table (issue 25): shift_all_referral_window_top_swap.yaml with the focus backbone's gripper slot
# (policy.vision.robot_slot: a heat map trained on the gripper's mask pixels). Why: with the wrist swap, the `camera`
# and `all` failures of the second scale are mostly 3-D estimates off with both keypoints right: a moved top camera
# moves every keypoint, and the head maps them to the old place. The gripper's keypoint, with the robot state that
# says where the gripper is, is a landmark that moves with them. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_r${policy.vision.robot_slot}_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    robot_slot: true
