# @package _global_
# Table 0, the ladder's first rung: ACT fed the sub-task's true object positions (no pixels). See _ladder.yaml.
defaults:
  - _ladder
policy:
  vision:
    backbone: oracle
    position_teacher: 0.0  # the positions are given: nothing to teach
  localization:
    enabled: false  # nothing to localise: the positions are given
results:
  cell:
    rung: oracle
    # It reads no pixels: the training views, their shift, the position teacher and head do not apply.
    views: none
    shift: none
    teacher: none
    state: none
