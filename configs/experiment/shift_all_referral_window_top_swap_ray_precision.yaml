# @package _global_
# The shift table (issue 25): the wrist ray (shift_all_referral_window_top_swap_ray.yaml) mixed with the position
# head's estimate by each estimate's predicted precision (policy.vision.wrist_mix=precision) instead of a gate
# learnt through the mixed estimate's loss. Why: with the gate, the ray was the better estimate 5-15 cm from the
# target on every preset (clean 1.3 cm against the head's 2.6) and got a quarter of the weight there; in training
# the mix reads the swapped wrist input, so the gate learns to doubt a ray that is wrong on the swapped 30 %. The
# precision weights learn from each estimate's own error (the ray's as seen, never swapped), which is what
# evaluation sees. See _shift.yaml and models.common.focus.WristRayHead.
defaults:
  - shift_all_referral_window_top_swap_ray
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_rayp_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    wrist_mix: precision
