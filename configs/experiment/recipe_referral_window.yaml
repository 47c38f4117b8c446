# @package _global_
# The stronger recipe (recipe.yaml: 2000 demonstrations, every per-sample augmentation, EMA export) with the two levers
# that stopped the shape confusion at 600 demonstrations (table 1): referrals (fit.data.referral: half the samples
# also learn to find another object named instead) and keypoints from the 5 x 5 heat-map cells around each map's
# peak (policy.vision.peak_window), in training as at run time. 8000 steps, not the recipe's 14000: a referral step
# costs ~1.3x, and the issue's budget is 90 minutes of training on 2 cores; the recipe's own rollouts had flattened by
# then (15/20 clean, 11/20 `all` at step 8000, 16/20 and 11/20 at 12000). A cell of table 1; see _shift.yaml.
defaults:
  - recipe
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window${policy.vision.peak_window}_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    peak_window: 5
fit:
  steps: 8000
  data:
    referral: 0.5
