# @package _global_
# The shift table (issue 25): the relative lift with the gripper's 13-cell window
# (shift_all_referral_window_top_swap_ray_lift_relative_gripper_window.yaml) and half of the `table` recolours in
# the robot's own colour (fit.data.augment.robot_table=0.5; data/triplets/sample_augment.py), so about one training
# frame in eight shows the gripper on a table of its own tone. Why: in the gripper-window cell's failed `table`
# episodes the gripper slot's top keypoint was 21.5 px off at the median with the gripper beyond 15 cm from the
# target (successful episodes 1.4 px; the target's 0.6-0.8 px in both), and the whole-map read-out had found
# gripper-like mass on that table (41 px off): the slot had only seen the grey gripper on a light wood table or a
# random colour. The colour comes from the training frame's own robot mask, never from a preset. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative_gripper_window
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_d${collect.episodes}_s${fit.steps}
fit:
  data:
    augment:
      robot_table: 0.5
results:
  cell:
    augment: object+robot table+photo+geo
