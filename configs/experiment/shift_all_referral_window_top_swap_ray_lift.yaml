# @package _global_
# The shift table (issue 25): the gated wrist ray (shift_all_referral_window_top_swap_ray.yaml) with a third 3-D
# estimate, the top camera's keypoint of each slot alone mapped to the table (policy.vision.table_lift=top;
# models.common.focus.TableLift), mixed in by the same gate. Why: in the ray cells' grasp calls the top camera's
# target keypoint was 0.5-0.8 px off while the position head's estimate was 3-3.5 cm off at the median beyond 5 cm
# from the target (up to 12 cm in failed episodes); a point on the table seen by a fixed camera is a homography of
# its keypoint (~0.5 cm per top-camera pixel), which a function of that one keypoint has the form of. See _shift.yaml.
defaults:
  - shift_all_referral_window_top_swap_ray
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_raylift_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    table_lift: top
