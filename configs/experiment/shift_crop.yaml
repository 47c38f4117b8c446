# @package _global_
# The shift table (issue 25): Full and crop views (paper 002's object-only view), half each. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: sample
    view_probs: [0.5, 0.0, 0.5]
results:
  cell:
    views: +crop
    augment: none
