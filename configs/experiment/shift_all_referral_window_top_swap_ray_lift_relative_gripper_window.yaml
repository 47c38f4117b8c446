# @package _global_
# The shift table (issue 25): the lift read against the gripper (shift_all_referral_window_top_swap_ray_lift_relative
# .yaml) with the gripper slot's keypoint the soft-argmax of a 13-cell window around its peak on every camera
# (policy.vision.robot_window=13) instead of the top camera's 5-cell one. Why: the relative lift reads the gripper's
# keypoint, and in the jittered both-lifts cell that keypoint was 1.4 / 3.4 / 5.2 px off on `clean` with the gripper
# within 5 / 5-15 / beyond 15 cm of the target (`table` 2.4 / 5.2 / 10.9): seen from above, a raised gripper is
# taller (up to ~37 px) than the 5-cell (20 px) window, which cuts it. The same export with the gripper's window
# changed at inference only (20 episodes each; its heat maps are trained whole-map, the window is read-out only):
# 13 cells 0.4-0.6 px on `clean`, 0.4-0.5 on `camera`, 0.8 / 1.7 / 3.8 on `table`; the whole map 0.3-0.6 on `clean`
# but 41 px at 5-15 cm on `table`, where the dark table holds gripper-like mass; 9 cells 0.5 / 0.8 / 2.6 on `clean`.
# Its lifts were trained on the windowed keypoint, so this cell trains with the window. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    robot_window: 13
results:
  cell:
    window: top 5 gripper 13  # the objects' window on the top camera, the gripper slot's on every camera
