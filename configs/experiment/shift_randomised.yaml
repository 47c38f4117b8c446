# @package _global_
# The shift table (issue 25), the comparison row: classical domain randomisation in collect (collect.shift=randomised:
# table colours, light directions and colours, small camera jitter from ranges apart from every evaluation preset's;
# data/sim/shifts.py), full views, no per-sample augmentation. Paper 002 argues object-centric supervision beats
# appearance randomisation; this cell is the randomisation. See _shift.yaml.
defaults:
  - _shift
collect:
  shift: randomised
fit:
  data:
    views: full
results:
  cell:
    views: full
    augment: none
    collect: randomised
