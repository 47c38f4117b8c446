# @package _global_
# The recipe under shift (recipe_referral_window_top_swap.yaml: 2000 demonstrations, every per-sample augmentation,
# referrals, the top-only window, the wrist swap, 8000 steps) on demonstrations collected with classical domain
# randomisation (collect.shift=randomised: table colours, lights and small camera jitter from ranges apart from every
# evaluation preset's; data/sim/shifts.py). Why (issue 25): that recipe's `camera` and `all` failures are now mostly
# 3-D estimates off with both keypoints right: the position head maps a moved top camera's keypoints to the old place.
# A 2-D warp of the image (`geometric`) moves the keypoints without moving the camera, so it cannot teach the head how
# a re-mounted camera's view relates to the table; rendered camera jitter (half the `camera` preset's range) can, with
# the true positions as the head's targets. The per-sample augmentation stays: it is what moved `table` and
# `lighting`. A cell of table 1.
defaults:
  - recipe_referral_window_top_swap
collect:
  shift: randomised
workdir: runs/shift/full_object+photo+geo_randomised_referral${fit.data.referral}_window_top5_swapw0.3_d${collect.episodes}_s${fit.steps}
results:
  cell:
    collect: randomised
