# @package _global_
# The shift table (issue 25): the best 600-demonstration cell
# (shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table.yaml) with the relative lift
# reading another as-rendered sample's gripper in half of the as-rendered training samples (policy.vision.gripper_swap;
# models.common.focus.gripper_swap_rows). Why: in that cell's failed episodes 24-42 % of the approach's grasp calls
# (gripper over 5 cm from the target) have the 3-D estimate off by about the gripper's own distance from the target,
# against 0-2 % in the successful ones (clean 0.28, all 0.41; the plain lift at 2000
# demonstrations alike, 0.31-0.35): the estimate sits at the gripper. A demonstration's gripper descends only onto its
# object, so the lift, which reads the state, never saw a low gripper away from the object. Half the samples are as
# rendered (the geometric warp runs on the other half), so 0.5 gives about one in four another gripper. Measured
# (table 1, `with gripper swap 0.5`): 41/41/38/36/38/29 of 50 against 37/35/36/35/39/27, within the intervals; the
# failed approaches' estimates no longer sit at the gripper (9-12 cm from it, against 2.5-2.9), but those calls all
# come after a missed grasp (the gripper closed away from the target), and the miss itself (the estimate 2-4 cm off
# before the close) is unchanged. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative_gripper_window_robot_table
workdir: runs/shift/full_object+robottable${fit.data.augment.robot_table}+photo+geo_referral${fit.data.referral}_window_top5_gripper${policy.vision.robot_window}_swapw0.3_raylift_relative_gripswap${policy.vision.gripper_swap}_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    gripper_swap: 0.5
