# @package _global_
# The shift table (issue 25): both top-camera table lifts in the wrist ray's gate, the plain one (its own keypoint,
# shift_all_referral_window_top_swap_ray_lift.yaml) and the one read against the gripper
# (shift_all_referral_window_top_swap_ray_lift_relative.yaml), with their disagreement as a gate input
# (policy.vision.table_lift_both; models.common.focus.WristRayHead). Why: each lift is right where the other is
# wrong: the plain one beyond 15 cm from the target under a fixed camera (1.3 cm on `clean` against 3.0), the
# relative one within 5 cm (0.9 cm against 2.5) and under a moved camera (3.6 cm against 4.1 on `camera`); a moved
# camera moves the plain one and not the relative one, a misread gripper keypoint the reverse. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray_lift_relative
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_raylift_both_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    table_lift_both: true
