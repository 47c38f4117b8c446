# @package _global_
# The shift table (issue 25): The triplets with every augmentation. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: sample
    view_probs: [0.5, 0.25, 0.25]
    augment:
      ops: [background, table, distractors, photometric, geometric]
results:
  cell:
    views: triplets
    augment: object+photo+geo
