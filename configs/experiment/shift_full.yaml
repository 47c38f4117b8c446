# @package _global_
# The shift table (issue 25): Full views only, no augmentation: the main job's policy (the baseline). See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: full
results:
  cell:
    views: full
    augment: none
