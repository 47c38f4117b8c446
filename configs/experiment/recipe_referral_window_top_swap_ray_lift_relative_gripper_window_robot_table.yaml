# @package _global_
# The swap recipe (recipe_referral_window_top_swap.yaml: 2000 demonstrations, 8000 steps, every per-sample
# augmentation, referrals, the top camera's windowed keypoint, the wrist swap, EMA, ensemble execution) with the best
# 600-demonstration cell's levers (shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
# .yaml): the gated wrist ray, the top camera's table lift read against the gripper (robot_slot, table_lift_relative),
# the gripper slot's 13-cell window, and half of the `table` recolours in the robot's own colour. Why (issue 25,
# table 1): at 600 demonstrations that cell scored 37/35/36/35/39/27, its 39/50 on `camera` above every
# 2000-demonstration recipe (28-32), and at 2000 the plain lift was no longer used by the gate (0.08) with `camera`
# left: the relative lift is the estimate a re-mounted top camera moves least. A cell of table 1.
defaults:
  - recipe_referral_window_top_swap_ray_lift
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    robot_slot: true
    table_lift_relative: true
    robot_window: 13
fit:
  data:
    augment:
      robot_table: 0.5
results:
  cell:
    window: top 5 gripper 13  # the objects' window on the top camera, the gripper slot's on every camera
    augment: object+robot table+photo+geo
