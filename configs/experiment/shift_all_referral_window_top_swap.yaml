# @package _global_
# The shift table (issue 25): referrals with the top-only window (shift_all_referral_window_top.yaml) and the wrist
# camera's position-head input taken from another sample in 30 % of the training samples (policy.vision.
# position_swap, one share per camera in `cameras` order; the target stays the truth). Why: at the second scale the
# top-only window's failures mostly start with the top keypoint right and the wrist keypoint on another thing, the
# head trusting the wrist (recipe_referral_window_top_swap.yaml says more). See _shift.yaml.
defaults:
  - shift_all_referral_window_top
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_swapw0.3_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    position_swap: [0.0, 0.3]
results:
  cell:
    swap: wrist 0.3  # the label of a per-camera share: the wrist camera's (the top camera's is 0)
