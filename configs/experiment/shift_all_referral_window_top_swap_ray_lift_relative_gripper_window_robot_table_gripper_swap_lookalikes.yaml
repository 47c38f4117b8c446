# @package _global_
# The shift table (issue 25): the main job's levers (the gripper-swap cell,
# shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap.yaml) with referrals
# that name the look-alikes, as the 2000-demonstration cell
# recipe_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_lookalikes.yaml does (its comment
# says why). At 600 demonstrations too every `clean` failure of the gripper-swap cell was a look-alike's: 4 grasps
# of a same-colour object of another shape, 5 places on a same-colour receptacle of another shape; 32 of the 35
# layouts without a look-alike succeed. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table_gripper_swap
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_related_alike${fit.data.referral_lookalikes}_x${fit.data.lookalike_repeat}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_gripswap${policy.vision.gripper_swap}_d${collect.episodes}_s${fit.steps}
fit:
  data:
    referral_related: true
    referral_lookalikes: 1.0
    lookalike_repeat: 3
