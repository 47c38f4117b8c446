# @package _global_
# The shift table (issue 25): every augmentation plus referrals (fit.data.referral): on half the full-view samples
# the focus backbone also learns, in one more pass, to find another movable object of the scene named in the
# sub-task's instruction instead of its target. Why: named another object of the scene, the backbone trained on
# demonstrations alone goes to it 76 % of the time when its colour differs from the target's and 12 % when only its
# shape does (first frames of validation episodes, the 6000-step every-augmentation cell): each layout shows one
# target, so colour and the gripper's approach were enough to pass training. See _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_referral${fit.data.referral}_d${collect.episodes}_s${fit.steps}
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
