# @package _global_
# The strong recipe with referrals and the windowed keypoint on the top camera only (issue 25's second data scale for
# shift_all_referral_window_top.yaml). Why: recipe_referral_window.yaml's failures start right and are lost later,
# and its wrist camera's target keypoint sits 13.7-16.5 px from the mask centroid on every preset (table 1b): the
# 5-cell window cuts the large wrist view of the target. At 600 demonstrations the top-only window put the wrist
# keypoint back at 1.5-3.2 px. A cell of table 1; see _shift.yaml.
defaults:
  - recipe_referral_window
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    peak_window: [5, 0]
results:
  cell:
    window: top 5  # the label of a per-camera window: the top camera's (the wrist camera's is 0)
