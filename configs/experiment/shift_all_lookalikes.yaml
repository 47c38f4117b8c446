# @package _global_
# The shift table (issue 25): every augmentation plus `lookalikes` (other objects of another shape and colour painted
# in the target's colour on half the samples). Why: the failed episodes' first estimate lands on an object of the
# target's colour and another shape (scripts/diagnose_failures.py; README table 1's notes), and `background` and
# `distractors`, which the best cells use, remove such look-alikes from the samples they touch: the policy can
# pass its training by colour alone. See _shift.yaml.
defaults:
  - _shift
fit:
  data:
    views: full
    augment:
      ops: [background, table, distractors, lookalikes, photometric, geometric]
results:
  cell:
    views: full
    augment: object+lookalikes+photo+geo
