# @package _global_
# The shift table (issue 25): the swap cell (shift_all_referral_window_top_swap.yaml) with the wrist camera's 3-D
# estimate in the form its geometry has (policy.vision.wrist_ray=wrist; models.common.focus.WristRayHead): the
# gripper's position (the state's end-effector dims) + its height x a learnt function of the wrist keypoints, mixed
# with the position head's estimate by a learnt gate; both estimates also learn the positions on their own.
# Why: the swap cells' `camera` failures are 3-D estimates off with both keypoints right (the head maps a moved top
# camera's keypoints to the old place), and a head that had to learn the wrist camera + state mapping as a ReLU MLP
# stopped 3-4 cm off (`swap both`). The gripper keeps its orientation, so the wrist ray meets the table at an
# offset from the gripper proportional to its height: no calibration, and a moved top camera does not move it.
# See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_ray_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    wrist_ray: wrist
