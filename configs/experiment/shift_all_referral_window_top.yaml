# @package _global_
# The shift table (issue 25): referrals with windowed keypoints on the top camera only (policy.vision.peak_window, one
# window per camera in `cameras` order: top 5, wrist 0 = the whole map). Why: with the window on both cameras
# (shift_all_referral_window.yaml, recipe_referral_window.yaml) the wrist camera's target keypoint sits 12.7-16.5 px
# from the target's mask centroid on every preset, clean included (1.2 px without the window): the wrist camera
# sees the target large, and a 5-cell window around the peak cuts it. The top camera, where objects are ~8 px and
# the window keeps a map split between look-alikes on the likelier one, keeps it. See _shift.yaml.
defaults:
  - shift_all_referral_window
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window_top5_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    peak_window: [5, 0]
results:
  cell:
    window: top 5  # the label of a per-camera window: the top camera's (the wrist camera's is 0)
