# @package _global_
# Table 0, the ladder's third rung: pixels alone, the focus backbone without localisation supervision.
# See _ladder.yaml.
defaults:
  - _ladder
policy:
  vision:
    position_teacher: 0.0  # privileged help in training: not on this rung
  localization:
    enabled: false
results:
  cell:
    rung: pixels
