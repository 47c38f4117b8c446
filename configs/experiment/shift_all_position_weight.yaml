# @package _global_
# The shift table (issue 25): every augmentation, and the 3-D position head's loss weighted 5x (table 1c: the oracle
# rung keeps 50/50 with its positions 1 cm off, 46/50 at 2 cm, 17/50 at 3 cm; the focus policies' estimates are 1-2 cm
# off on clean and 4-8 cm on `all`, so their precision is the lever). See _shift.yaml.
defaults:
  - _shift
workdir: runs/shift/full_object+photo+geo_posw${policy.localization.position_weight}_d${collect.episodes}_s${fit.steps}
policy:
  localization:
    position_weight: 5.0
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
