# @package _global_
# The shift table (issue 25): the top camera's table lift (shift_all_referral_window_top_swap_ray_lift.yaml) read
# relative to the gripper: each slot's top keypoint minus the gripper's (the focus backbone's robot slot), plus the
# gripper's position from the state (policy.vision.table_lift_relative; models.common.focus.TableLift). Why: the lift
# cell's `camera` failures were keypoints right and the 3-D estimate off (the lift 4.1 cm off beyond 15 cm, its gate
# still 0.66); a re-mounted top camera moves the target's and the gripper's keypoints alike, so their difference
# keeps what the lift needs and drops most of the camera's move. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_raylift_relative_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    robot_slot: true
    table_lift_relative: true
