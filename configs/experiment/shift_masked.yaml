# @package _global_
# The shift table (issue 25): Full and masked views (paper 002's segmentation view), half each. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: sample
    view_probs: [0.5, 0.5, 0.0]
results:
  cell:
    views: +masked
    augment: none
