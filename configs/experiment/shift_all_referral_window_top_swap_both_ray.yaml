# @package _global_
# The shift table (issue 25): the wrist ray (shift_all_referral_window_top_swap_ray.yaml) with the top camera's
# position-head input swapped as well, in 30 % of the training samples per camera (policy.vision.position_swap=
# [0.3, 0.3], as shift_all_referral_window_top_swap_both.yaml). Why: without the ray, a head that had to do without
# the top camera learnt the wrist + state mapping only to 3-4 cm; with the ray the wrist estimate has its geometry's
# form, and a gate that sees the top camera disagree in training may learn to follow the wrist when a moved top
# camera disagrees at run time. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_both
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapb0.3_ray_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    wrist_ray: wrist
