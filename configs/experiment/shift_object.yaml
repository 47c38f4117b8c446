# @package _global_
# The shift table (issue 25): Full views with the object-level augmentation: background replaced, table recoloured, distractors recoloured (each on half the samples). See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors]
results:
  cell:
    views: full
    augment: object
