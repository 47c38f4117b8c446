# @package _global_
# The shift table (issue 25): referrals (shift_all_referral.yaml) with the keypoints taken from the 5 x 5 heat-map
# cells around each map's peak (policy.vision.peak_window), in training as at run time. Why: trained on referrals,
# the backbone's target map peaks on the object its instruction names in 0.74 of the layouts where another object
# has the target's colour, but the whole-map soft-argmax the position head reads lies on it in 0.10 (the map keeps
# mass on the look-alike and the average lands between them; scripts/diagnose_referral.py); windowing at inference
# alone did not help, as the position head had learned from the blended keypoints. See _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_window${policy.vision.peak_window}_d${collect.episodes}_s${fit.steps}
policy:
  vision:
    peak_window: 5
fit:
  data:
    views: full
    referral: 0.5
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
