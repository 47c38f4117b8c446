# @package _global_
# The shift table (issue 25): Full views with the identity-keeping photometric and the geometric augmentation. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: full
    augment:
      ops: [photometric, geometric]
results:
  cell:
    views: full
    augment: photo+geo
