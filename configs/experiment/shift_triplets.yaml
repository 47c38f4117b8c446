# @package _global_
# The shift table (issue 25): Paper 002's triplets: full / masked / crop drawn per sample. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: sample
    view_probs: [0.5, 0.25, 0.25]
results:
  cell:
    views: triplets
    augment: none
