# @package _global_
# The shift table (issue 25): Full views with every augmentation. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: full
    augment: object+photo+geo
