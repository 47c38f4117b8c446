# @package _global_
# Table 0, the ladder's second rung: pixels, with localisation supervision in training only (the CPU default
# policy). See _ladder.yaml.
defaults:
  - _ladder
results:
  cell:
    rung: pixels+loc
